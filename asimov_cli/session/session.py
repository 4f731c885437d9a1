"""`RobotSession`: the one connection every command opens.

    async with RobotSession(transport) as robot:
        await robot.send(codec.velocity(vx=0.3))
        async for frame in robot.telemetry():
            ...

The session owns decoding, the command envelope (timestamp and sequence), the
latest state, the link's freshness and fan-out of telemetry and events to any
number of readers. Transports only move bytes.

It speaks whichever protocol the transport found the robot speaking
(`transport.protocol`): the seed's CloudCommand/EdgeTelemetry, or the vendor
SDK's RobotCommand/RobotState (see sdk.py). Verbs and views see one model
either way: `TelemetryFrame` (with the RobotState kept on `frame.state`) and
the CloudCommand each `send` returns, which names what was sent and its
sequence; the bytes on the wire are the robot's protocol's, never the other's.

One class in three files: this one holds a session's state (all of it made in
`__init__`) and its life (open, close); inbound.py is what the robot sends
(decoding, fan-out, the alarm, the waits); outbound.py is what goes to it
(the checks and envelopes of `send`, stop notices, the system-info RPC).
"""

from __future__ import annotations

import asyncio
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from types import TracebackType

from asimov_cli.model.joints import DEFAULT_LIMITS, JointLimit
from asimov_cli.model.state import LOST_AFTER_S, STALE_AFTER_S, EventFrame, TelemetryFrame
from asimov_cli.session import sdk
from asimov_cli.session.errors import AsimovError
from asimov_cli.session.fanout import Fanout
from asimov_cli.session.notices import StopRequest
from asimov_cli.session.outbound import SessionOutbound
from asimov_cli.session.tap import SessionTap
from asimov_cli.session.transport import Transport
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb


class RobotSession(SessionOutbound):
    """An open link to one robot: send commands, read telemetry and events, wait for state."""

    def __init__(
        self,
        transport: Transport,
        *,
        stale_after: float = STALE_AFTER_S,
        lost_after: float = LOST_AFTER_S,
        monotonic: Callable[[], float] = time.monotonic,
        clock_us: Callable[[], int] = codec.now_us,
        joint_limits: Mapping[str, JointLimit | None] | None = None,
        taps: Sequence[SessionTap] = (),
        allow_version_skew: bool = False,
    ) -> None:
        self.transport = transport
        self.taps = list(taps)
        self.joint_limits = joint_limits if joint_limits is not None else DEFAULT_LIMITS
        self.stale_after = stale_after
        self.lost_after = lost_after
        self._monotonic = monotonic
        self._clock_us = clock_us
        # Sequence numbers follow the wall clock, so a later process's command is newer.
        self._encoder = codec.CommandEncoder(clock_us, clock_seeded=True)
        self._robot_encoder = robot_io.RobotCommandEncoder(clock_us, clock_seeded=True)
        self.allow_version_skew = allow_version_skew
        # The SDK protocol's state rules: restarts, duplicates (unused for the cloud protocol).
        self.state_watch = sdk.StateWatch()
        self.telemetry_stats = codec.DecodeStats()
        self.event_stats = codec.DecodeStats()
        self.latest: TelemetryFrame | None = None
        # The last commands this session sent, newest last (bounded: a walk sends 10/s).
        self.sent: deque[pb.CloudCommand] = deque(maxlen=256)
        self._telemetry = Fanout[TelemetryFrame](64)
        self._events = Fanout[EventFrame](256)
        self._error: Exception | None = None
        self._state_changed = asyncio.Event()
        # What ends a motion (see guard.MotionGuard): counted, newest kept.
        self.stop_count = 0
        self.last_stop: StopRequest | None = None
        self.interruption_count = 0
        self.last_interruption = ""
        self._alarm = asyncio.Event()
        # A tap that failed (a recording that cannot be written) ends streams and motions.
        self.fault: AsimovError | None = None
        # A finite source (a recording) delivered all it had: streams ended, not lost.
        self.source_ended = False
        self._open = False
        self._closed = False

    # ------------------------------------------------------------ lifecycle
    async def __aenter__(self) -> RobotSession:
        await self.transport.open(self)
        self._open = True
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.close()

    async def close(self) -> None:
        """Disconnect and end every reader's stream."""
        self._closed = True
        if self._open:
            self._open = False
            try:
                await self.transport.close()
            finally:
                self._end_streams()
