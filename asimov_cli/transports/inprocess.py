"""An in-process link: a client `Transport` and a `RobotEndpoint` joined by the event loop.

Used by `--sim` and the tests. It delivers on a later loop turn, never inline,
so the session and the robot see the same ordering and re-entrancy as over a
network, and it keeps the data track's bounded queue (frames pushed while 16
are waiting are dropped, as LiveKit's `try_push` does).
"""

from __future__ import annotations

import asyncio
import functools
from collections.abc import Callable

from asimov_cli.session.errors import LinkError
from asimov_cli.session.media import MediaLink, RobotMedia
from asimov_cli.session.transport import CommandHandler, RobotEndpoint, Transport, TransportSink
from asimov_cli.transports.inprocess_media import InProcessMedia
from asimov_cli.wire.codec import now_us
from asimov_cli.wire.protocols import WireProtocol

TELEMETRY_QUEUE_FRAMES = 16


class InProcessLink:
    """Both ends of one in-process link: `link.client` for the session, `link.robot` for the sim."""

    def __init__(
        self, protocol: WireProtocol = WireProtocol.CLOUD, *, commands_track: bool = False
    ) -> None:
        self.protocol = protocol
        # The SDK protocol's lossy commands track (in process, it loses nothing).
        self.commands_track = commands_track
        self.lossy_commands = 0
        # The robot's answer to the RPC edge.getSystemInfo (SDK protocol), set by its side.
        self.system_info: Callable[[], str] | None = None
        # The robot's camera, microphone and speaker (asimov_cli/transports/inprocess_media.py).
        self.media = InProcessMedia()
        self.client = _ClientEnd(self)
        self.robot = _RobotEnd(self)
        self.sink: TransportSink | None = None
        self.on_command: CommandHandler | None = None
        self.pending_telemetry = 0
        self.dropped_telemetry = 0


class _ClientEnd(Transport):
    def __init__(self, link: InProcessLink) -> None:
        self._link = link

    async def open(self, sink: TransportSink) -> None:
        self._link.sink = sink

    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        handler = self._link.on_command
        if handler is None:
            raise LinkError("the simulated robot is not running")
        track = lossy and self._link.commands_track
        if track:
            self._link.lossy_commands += 1
        deliver = functools.partial(handler, bytes(payload), now_us(), lossy=track)
        asyncio.get_running_loop().call_soon(deliver)

    async def close(self) -> None:
        self._link.sink = None

    @property
    def description(self) -> str:
        return "the built-in simulated robot"

    def metadata(self) -> dict[str, str]:
        return {"source": "sim", "robot_identity": "sim", "protocol": str(self._link.protocol)}

    @property
    def protocol(self) -> WireProtocol:
        return self._link.protocol

    @property
    def commands_track(self) -> bool:
        return self._link.commands_track

    @property
    def media(self) -> MediaLink:
        return self._link.media.client

    async def system_info(self) -> str | None:
        handler = self._link.system_info
        if handler is None:
            return None
        await asyncio.sleep(0)  # an answer comes on a later loop turn, as over a network
        return handler()


class _RobotEnd(RobotEndpoint):
    def __init__(self, link: InProcessLink) -> None:
        self._link = link

    async def open(self, on_command: CommandHandler) -> None:
        self._link.on_command = on_command

    def push_telemetry(self, payload: bytes) -> bool:
        link = self._link
        if link.pending_telemetry >= TELEMETRY_QUEUE_FRAMES:
            link.dropped_telemetry += 1
            return False
        link.pending_telemetry += 1
        asyncio.get_running_loop().call_soon(self._deliver_telemetry, bytes(payload))
        return True

    def _deliver_telemetry(self, payload: bytes) -> None:
        self._link.pending_telemetry -= 1
        if self._link.sink is not None:
            self._link.sink.on_telemetry(payload, now_us())

    async def send_event(self, payload: bytes) -> None:
        asyncio.get_running_loop().call_soon(self._deliver_event, bytes(payload))

    def _deliver_event(self, payload: bytes) -> None:
        if self._link.sink is not None:
            self._link.sink.on_event(payload, now_us())

    async def close(self) -> None:
        self._link.on_command = None

    @property
    def media(self) -> RobotMedia:
        return self._link.media.robot
