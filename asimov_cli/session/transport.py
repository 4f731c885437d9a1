"""The link interfaces: what a session needs from a transport, and a robot from its side.

A transport carries three flows: lossy telemetry frames in, reliable system
events in, reliable commands out. Payloads are raw protobuf bytes; decoding
belongs to the session (client side) and to the robot (robot side), so every
transport is tested by the same bytes.
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING, Protocol

from asimov_cli.wire.protocols import WireProtocol

if TYPE_CHECKING:
    from asimov_cli.session.media import MediaLink, RobotMedia


class TransportSink(Protocol):
    """Where a transport delivers what it receives. Called on the event loop thread."""

    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        """One telemetry frame arrived (lossy: frames may be missing)."""

    def on_event(self, payload: bytes, received_us: int) -> None:
        """One system event arrived (reliable, in order)."""

    def on_link_lost(self, error: Exception) -> None:
        """The link is gone for good (e.g. the robot left and did not return)."""

    def on_link_interrupted(self, reason: str) -> None:
        """The link dropped and is being re-made (e.g. the SDK reconnecting): motion must end."""

    def on_notice(self, topic: str, payload: bytes, sender: str) -> None:
        """A room-wide notice from another client (not the robot), e.g. a stop request."""

    def on_source_ended(self) -> None:
        """A finite source (a recording) has delivered everything: the streams end cleanly."""

    def backlog(self) -> int:
        """Items delivered that the slowest reader has not taken yet (a fast replay waits)."""

    def readers(self) -> int:
        """How many telemetry and event streams are open (a replay waits for its first)."""


class Transport(abc.ABC):
    """The client side of a link to one robot."""

    @abc.abstractmethod
    async def open(self, sink: TransportSink) -> None:
        """Connect and start delivering to `sink`; raise a LinkError if that fails."""

    @abc.abstractmethod
    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        """Send one encoded command (CloudCommand or RobotCommand) to the robot.

        Reliably, unless `lossy` and the link has a lossy commands track
        (`commands_track`): then as one frame on it, which may be dropped.
        """

    @abc.abstractmethod
    async def close(self) -> None:
        """Disconnect; safe to call twice and after a failed open."""

    async def send_notice(self, topic: str, payload: bytes) -> bool:
        """Send a reliable notice to every other client in the room; False when there are none.

        The robot ignores notices: they are for asimov's own clients (`asimov stop`).
        A link that joins only this client to the robot (the in-process one) has no
        one else to tell.
        """
        return False

    @property
    @abc.abstractmethod
    def description(self) -> str:
        """Where this transport goes, for messages (e.g. "sim", "room robot-1 at ws://…")."""

    @property
    def is_recording(self) -> bool:
        """True for a recording (--replay): it takes no commands; its times are as recorded."""
        return False

    def metadata(self) -> dict[str, str]:
        """Who is on the other end, as text (robot identity, room...): kept in recordings."""
        return {"source": self.description}

    @property
    def watch_only(self) -> bool:
        """True when this link may only watch (an observe credential): commands are refused."""
        return False

    @property
    def protocol(self) -> WireProtocol:
        """Which protocol the robot speaks; known once `open` has returned."""
        return WireProtocol.CLOUD

    @property
    def commands_track(self) -> bool:
        """True when the robot takes streamed setpoints on the lossy `commands` data track."""
        return False

    @property
    def receives_state(self) -> bool:
        """False for a link that only sends (a UDP `asimov stop` beside a running receiver).

        Without state an SDK command carries `firmware_epoch_id` 0, which the
        robot accepts, and no state is waited for.
        """
        return True

    @property
    def media(self) -> MediaLink | None:
        """The robot's camera, microphone and speaker; None when this link carries no media.

        Known once `open` has returned (asimov_cli/session/media.py).
        """
        return None

    async def system_info(self) -> str | None:
        """The robot's answer to the RPC `edge.getSystemInfo` (raw text), None without RPC.

        Raises LinkError when the robot has RPC but the call fails or times out.
        """
        return None


class CommandHandler(Protocol):
    """Called on the robot side with (payload, received_us) for each command packet."""

    def __call__(
        self, payload: bytes, received_us: int, *, lossy: bool = False, sender: str = ""
    ) -> None:
        """`lossy`: it came as a frame of the lossy `commands` data track, not a packet.

        `sender`: a UDP datagram's source address (`ip:port`); empty on other links.
        """


class RobotEndpoint(abc.ABC):
    """The robot's side of a link: what the simulated robot speaks through."""

    @abc.abstractmethod
    async def open(self, on_command: CommandHandler) -> None:
        """Join the link and start delivering command packets to `on_command`."""

    @abc.abstractmethod
    def push_telemetry(self, payload: bytes) -> bool:
        """Offer one telemetry (or RobotState) frame (lossy, never blocks); False when dropped."""

    @abc.abstractmethod
    async def send_event(self, payload: bytes) -> None:
        """Send one system event reliably."""

    @abc.abstractmethod
    async def close(self) -> None:
        """Leave the link; safe to call twice."""

    @property
    def media(self) -> RobotMedia | None:
        """Where the robot publishes its camera and microphone; None on a link without media."""
        return None
