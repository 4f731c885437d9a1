"""DAMP from this client, held against every other asimov motion in the room.

A trajectory packet starts a session even from DAMP (facts §3), and a stream
from another terminal sends its next packet within 20 ms, long before 10 Hz
telemetry can report the DAMP to it: a DAMP alone is undone at once, and that
trajectory drives the robot on for seconds (seen over a real server).
So a DAMP goes out as `asimov stop` does:

1. DAMP to the robot, at once;
2. the stop notice marked DAMP to the room (session/notices.py): every asimov
   motion ends now, and none sends a STAND after it;
3. after `SECOND_DAMP_AFTER_S`, a second DAMP, so that the last command the
   robot took from anyone is a DAMP even when a packet that was in flight as the
   notice arrived reached it after the first. Skipped when nobody was told.

A second DAMP on a limp robot changes nothing (any mode to DAMP is always
allowed). A DAMP that no asimov client sent (a fall, a fault, a foreign tool)
cannot be announced: docs/safety.md says what that means for a trajectory.
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass

from asimov_cli.session.session import RobotSession
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

SECOND_DAMP_AFTER_S = 0.3
"""Longer than a trajectory period (at most 50 ms) and a packet's way through the server."""


@dataclass
class DampSent:
    """The DAMP commands sent, and whether other clients were told."""

    first: pb.CloudCommand
    told: bool
    second: pb.CloudCommand | None = None

    @property
    def sequences(self) -> list[int]:
        """The sequence of every DAMP sent, in order."""
        sent = [self.first] if self.second is None else [self.first, self.second]
        return [command.sequence for command in sent]


async def send_damp(session: RobotSession) -> DampSent:
    """Steps 1 and 2: DAMP, then the notice to the room."""
    first = await session.send(codec.mode("DAMP"))
    return DampSent(first, await session.broadcast_stop(first.sequence, damp=True))


async def hold_damp(session: RobotSession, sent: DampSent) -> None:
    """Step 3: the second DAMP, when other clients were told."""
    if sent.told:
        await asyncio.sleep(SECOND_DAMP_AFTER_S)
        sent.second = await session.send(codec.mode("DAMP"))
