"""Which participant is the robot, and which protocol it speaks, from its data tracks.

A pure decision, kept apart from the LiveKit client so that the rule that
matters most here, that one protocol's bytes never go to the other's robot,
is tested without a server. The client asks `RobotTracks.judge` about every
data track announced in the room and does what the verdict says:

- `IGNORE`: not a robot's track, another participant's, or (with a protocol
  asked for) the other protocol's track of a robot already taken;
- `TAKE`: this is the robot's track: read it, and speak its protocol;
- `REFUSE_SOON`: the protocol asked for is not this track's. Announcement
  order is arbitrary, so the robot has a moment (`OTHER_TRACK_GRACE_S`) to
  announce the wanted track too before the client refuses it;
- `CONFLICT`: with no protocol asked for, the robot already taken now also
  publishes the other protocol's track: this session's bytes may be the
  wrong ones, so the link ends.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from asimov_cli.wire.protocols import TRACK_PROTOCOL, WireProtocol

OTHER_TRACK_GRACE_S = 0.5
"""How long a robot found on the other protocol's track has to announce the wanted one too."""


class Verdict(Enum):
    """What to do about one announced data track."""

    IGNORE = "ignore"
    TAKE = "take"
    REFUSE_SOON = "refuse soon"
    CONFLICT = "conflict"


@dataclass(frozen=True)
class Judgement:
    """A verdict, the track's protocol (when it names one) and the line to show, if any."""

    verdict: Verdict
    protocol: WireProtocol | None = None
    message: str = ""


@dataclass
class RobotTracks:
    """What is known so far: the robot (asked for, or taken) and the protocol it speaks."""

    wanted: WireProtocol | None = None
    robot: str | None = None
    protocol: WireProtocol | None = None

    def judge(self, name: str, publisher: str) -> Judgement:
        """The verdict on the data track `name` that `publisher` announced.

        A TAKE records the robot and its protocol here.
        """
        protocol = TRACK_PROTOCOL.get(name)
        if protocol is None:
            return Judgement(Verdict.IGNORE)
        if self.robot is not None and publisher != self.robot:
            return Judgement(Verdict.IGNORE, protocol, f"the robot is {self.robot}")
        wanted = self.wanted
        if wanted is not None and protocol is not wanted:
            if self.protocol is not None:
                return Judgement(Verdict.IGNORE, protocol, f"speaking {wanted}")
            return Judgement(
                Verdict.REFUSE_SOON,
                protocol,
                f"robot {publisher} speaks the {protocol} protocol (it publishes {name!r}), "
                f"not {wanted} as --protocol says; nothing was sent",
            )
        if self.protocol is not None and protocol is not self.protocol:
            return Judgement(
                Verdict.CONFLICT,
                protocol,
                f"robot {publisher} now also publishes {name!r} (the {protocol} protocol) "
                f"besides the {self.protocol} protocol's track: nothing more is sent; "
                "pass --protocol to choose",
            )
        self.robot, self.protocol = publisher, protocol
        return Judgement(Verdict.TAKE, protocol)

    def not_found(self, room: str, seen: list[str], timeout: float) -> str:
        """Why discovery gave up: the robot asked for, or the data tracks nobody published."""
        if self.robot is not None:
            what = f"robot {self.robot} not in room {room}"
        else:
            tracks = [t for t, p in TRACK_PROTOCOL.items() if self.wanted in (None, p)]
            what = (
                f"no robot in room {room} (no participant publishes "
                f"a {' or '.join(repr(t) for t in tracks)} data track)"
            )
        return f"{what} within {timeout:g} s; participants seen: {', '.join(seen) or 'none'}"
