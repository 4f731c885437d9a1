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
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections import deque
from collections.abc import AsyncIterator, Callable, Mapping, Sequence
from types import TracebackType
from typing import TypeVar

from asimov_cli.model.joints import DEFAULT_LIMITS, JointLimit, check_positions
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import (
    LOST_AFTER_S,
    STALE_AFTER_S,
    EventFrame,
    LinkHealth,
    TelemetryFrame,
    link_health,
)
from asimov_cli.session import sdk
from asimov_cli.session.errors import AsimovError, LinkError, NotReached, ReadOnlySource
from asimov_cli.session.fanout import Fanout
from asimov_cli.session.notices import STOP_TOPIC, StopRequest, read_stop_notice, stop_notice
from asimov_cli.session.tap import SessionTap
from asimov_cli.session.transport import Transport
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol

T = TypeVar("T")
_CLOSED = object()


class RobotSession:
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
                self._telemetry.publish(_CLOSED)
                self._events.publish(_CLOSED)
                self._wake()

    @property
    def protocol(self) -> WireProtocol:
        """The protocol the robot speaks (the transport's finding, once open)."""
        return self.transport.protocol

    # --------------------------------------------------- TransportSink side
    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        """Decode and fan out one frame; bad bytes are only counted."""
        if self.protocol is WireProtocol.SDK:
            self._on_state(payload, received_us)
            return
        message = codec.decode_telemetry(payload, self.telemetry_stats)
        if message is None:
            return
        frame = TelemetryFrame(message, received_us, self._monotonic(), len(payload))
        self._deliver(frame, payload, message)

    def _on_state(self, payload: bytes, received_us: int) -> None:
        state = robot_io.decode_state(payload, self.telemetry_stats)
        if state is None:
            return
        restarts = self.state_watch.restarts
        if not self.state_watch.admit(state):
            # A duplicate or reordered frame: not for the views, but it crossed the link.
            for tap in self._working_taps():
                self._call_tap(tap.on_telemetry, payload, received_us, state)
            return
        telemetry = robot_io.state_as_telemetry(state)
        frame = TelemetryFrame(telemetry, received_us, self._monotonic(), len(payload), state)
        self._deliver(frame, payload, state)
        if self.state_watch.restarts > restarts:
            self._raise_alarm()

    def _deliver(
        self, frame: TelemetryFrame, payload: bytes, message: pb.EdgeTelemetry | io.RobotState
    ) -> None:
        self.latest = frame
        for tap in self._working_taps():
            self._call_tap(tap.on_telemetry, payload, frame.received_us, message)
        self._telemetry.publish(frame)
        self._wake()

    def on_event(self, payload: bytes, received_us: int) -> None:
        """Decode and fan out one system event; bad bytes are only counted."""
        message = codec.decode_event(payload, self.event_stats)
        if message is not None:
            for tap in self._working_taps():
                self._call_tap(tap.on_event, payload, received_us, message)
            self._events.publish(EventFrame(message, received_us))

    def on_link_lost(self, error: Exception) -> None:
        """Remember why the link ended; every reader and waiter raises it."""
        self._error = error
        self._telemetry.publish(error)
        self._events.publish(error)
        self._wake()
        self._raise_alarm()

    def on_link_interrupted(self, reason: str) -> None:
        """The link dropped and is being re-made: count it, so a running motion ends."""
        self.interruption_count += 1
        self.last_interruption = reason
        self._raise_alarm()

    def on_notice(self, topic: str, payload: bytes, sender: str) -> None:
        """A notice from another client in the room; a stop request ends running motions."""
        if topic == STOP_TOPIC:
            self.last_stop = read_stop_notice(payload, sender, self._monotonic())
            self.stop_count += 1
            self._raise_alarm()

    def on_source_ended(self) -> None:
        """The recording being replayed is over: every stream ends, as at close."""
        self.source_ended = True
        self._telemetry.publish(_CLOSED)
        self._events.publish(_CLOSED)
        self._wake()

    def backlog(self) -> int:
        """The most telemetry frames or events any reader has yet to take."""
        return max(self._telemetry.backlog(), self._events.backlog())

    def readers(self) -> int:
        """How many telemetry and event streams are open now."""
        return len(self._telemetry) + len(self._events)

    # ----------------------------------------------------------------- taps
    def _working_taps(self) -> list[SessionTap]:
        return self.taps if self.fault is None else []

    def _call_tap(self, method: Callable[[bytes, int, T], None], *args: object) -> None:
        try:
            method(*args)  # type: ignore[arg-type]
        except AsimovError as error:
            self.report_fault(error)

    def report_fault(self, error: AsimovError) -> None:
        """A tap gave up: end every stream with its error and raise the motion alarm.

        Unlike a lost link, commands still go out, so a motion's final zero
        velocity does; the taps are not called again.
        """
        if self.fault is not None:
            return
        self.fault = error
        self._telemetry.publish(error)
        self._events.publish(error)
        self._wake()
        self._raise_alarm()

    def _wake(self) -> None:
        self._state_changed.set()
        self._state_changed = asyncio.Event()

    def _raise_alarm(self) -> None:
        self._alarm.set()
        self._alarm = asyncio.Event()

    async def wait_for_alarm(self, timeout: float) -> bool:
        """Sleep up to `timeout` s; True as soon as a stop, interruption or link loss arrives."""
        alarm = self._alarm
        try:
            await asyncio.wait_for(alarm.wait(), max(0.0, timeout))
        except TimeoutError:
            return False
        return True

    # ------------------------------------------------------------- commands
    async def send(self, body: codec.CommandBody) -> pb.CloudCommand:
        """Check `body`, wrap it in the next CloudCommand envelope and send it reliably.

        Nothing is sent for a body that fails the checks: codec.CommandError for
        a value outside the wire's ranges, JointLimitError for a trajectory
        target outside a known joint limit (the session's `joint_limits`).
        """
        self._raise_if_lost()
        if self.transport.is_recording:
            raise ReadOnlySource(f"{self.transport.description} cannot take commands")
        wire_body = self._checked(body)
        if wire_body is not None:
            return await self._send_robot_command(body, wire_body)
        command = self._encoder.envelope(body)
        payload = command.SerializeToString()
        await self.transport.send_command(payload)
        self._sent(command, payload, command)
        return command

    def check_sendable(self, body: codec.CommandBody) -> None:
        """Every check `send` makes of `body` itself, without sending it.

        codec.CommandError for a value outside the wire's ranges or a shape the
        robot's protocol cannot carry (the SDK protocol: one PD target, no
        stored or upper-body-only trajectories), JointLimitError for a target
        outside a known joint limit. A motion checks its first command so,
        before anything is sent.
        """
        self._checked(body)

    def _checked(self, body: codec.CommandBody) -> robot_io.Body | None:
        """`check_sendable`'s checks; for an SDK robot, what its RobotCommand will carry."""
        codec.check_command(body)
        if isinstance(body, pb.TrajectoryRequest) and body.HasField("full"):
            for segment in body.full.segments:
                check_positions(segment.positions, self.joint_limits)
        if self.protocol is WireProtocol.SDK:
            return sdk.firmware_body(body)
        return None

    def check_commandable(self) -> None:
        """VersionSkew (exit 3) when the robot's latest state says commands must not go to it.

        A motion checks this before it starts, so a skewed robot gets nothing at all
        (not even the zero a started motion ends with). Only an SDK robot reports
        its protocol version; before its first state there is nothing to check.
        """
        state = self.state_watch.latest
        if self.protocol is WireProtocol.SDK and state is not None:
            sdk.check_version(state, self.allow_version_skew)

    async def _send_robot_command(
        self, body: codec.CommandBody, wire_body: robot_io.Body
    ) -> pb.CloudCommand:
        """Send `body` as a RobotCommand; the CloudCommand returned names it and its sequence.

        The command copies `firmware_epoch_id` from the latest RobotState, so it
        waits for the first (up to `lost_after`) when none has come yet; it is
        refused (VersionSkew, exit 3) while the robot reports a protocol version
        other than ours, unless the session allows skew.
        """
        state = self.state_watch.latest
        if state is None:
            await self.wait_for_telemetry(self.lost_after)
            state = self.state_watch.latest
            assert state is not None
        sdk.check_version(state, self.allow_version_skew)
        command = self._robot_encoder.command(wire_body, state.firmware_epoch_id)
        payload = command.SerializeToString()
        if self.transport.commands_track and sdk.streamed(body):
            await self.transport.send_command(payload, lossy=True)
        else:
            await self.transport.send_command(payload)
        named = sdk.named_command(body, command)
        self._sent(named, payload, command)
        return named

    def _sent(
        self, named: pb.CloudCommand, payload: bytes, wire: pb.CloudCommand | io.RobotCommand
    ) -> None:
        self.sent.append(named)
        for tap in self._working_taps():
            self._call_tap(tap.on_command, payload, self._clock_us(), wire)

    async def stop(self) -> pb.CloudCommand:
        """Send a zero velocity."""
        return await self.send(codec.zero_velocity())

    async def broadcast_stop(self, sequence: int) -> bool:
        """Tell every other asimov client in the room to stop its motion (see notices.py).

        `sequence` is that of the zero velocity this client sent; False when the
        link has no other clients to tell (the in-process simulator).
        """
        self._raise_if_lost()
        return await self.transport.send_notice(STOP_TOPIC, stop_notice(sequence, self._clock_us()))

    async def system_info(self) -> dict[str, str] | None:
        """The robot's model and OS version from its `edge.getSystemInfo` RPC (SDK protocol).

        None when the link has no such RPC (a cloud robot, a recording). Raises
        LinkError when the call fails or the answer is not a JSON object; the
        values (untrusted) are kept as text, unknown keys too.
        """
        self._raise_if_lost()
        answer = await self.transport.system_info()
        return None if answer is None else sdk.parse_system_info(answer)

    # -------------------------------------------------------------- streams
    async def _stream(self, fanout: Fanout[T]) -> AsyncIterator[T]:
        self._raise_if_lost()
        if self.fault is not None:
            raise self.fault
        if self.source_ended:
            return
        queue = fanout.subscribe()
        try:
            while True:
                item = await queue.get()
                if item is _CLOSED:
                    return
                if isinstance(item, Exception):
                    raise item
                yield item  # type: ignore[misc]
        finally:
            fanout.unsubscribe(queue)

    def telemetry(self) -> AsyncIterator[TelemetryFrame]:
        """Telemetry frames from now on; ends when the session closes or the recording ends."""
        return self._stream(self._telemetry)

    def events(self) -> AsyncIterator[EventFrame]:
        """System events from now on; ends when the session closes or the recording ends."""
        return self._stream(self._events)

    # ---------------------------------------------------------------- state
    @property
    def health(self) -> LinkHealth:
        """Freshness of the latest telemetry: waiting, fresh, stale or lost."""
        last = self.latest.received_mono if self.latest is not None else None
        return link_health(last, self._monotonic(), self.stale_after, self.lost_after)

    @property
    def age_s(self) -> float | None:
        """Seconds since the latest telemetry frame, None before the first."""
        if self.latest is None:
            return None
        return self._monotonic() - self.latest.received_mono

    @property
    def is_lost(self) -> bool:
        """True once the link is gone for good or the session closed: nothing can be sent."""
        return self._error is not None or self._closed

    def raise_if_lost(self) -> None:
        """Raise the link's error if it was lost, or LinkError if the session is closed."""
        self._raise_if_lost()

    def _raise_if_lost(self) -> None:
        if self._error is not None:
            raise self._error
        if self._closed:
            raise LinkError("the session to the robot is closed")

    async def wait_for(
        self, predicate: Callable[[TelemetryFrame], bool], timeout: float, what: str
    ) -> TelemetryFrame:
        """The first fresh frame (the latest included) for which `predicate` holds.

        Raises NotReached after `timeout` seconds, or the link's error if it is lost.
        """
        deadline = self._monotonic() + timeout
        while True:
            self._raise_if_lost()
            frame = self.latest
            if frame is not None and self.health is LinkHealth.FRESH and predicate(frame):
                return frame
            remaining = deadline - self._monotonic()
            if remaining <= 0:
                seen = f"last seen {frame.mode}" if frame is not None else "no telemetry"
                raise NotReached(f"{what} not reported within {timeout:g} s ({seen})")
            if not self._open:
                raise LinkError("session is closed")
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._state_changed.wait(), min(remaining, 0.1))

    async def wait_for_mode(self, mode: RobotMode, timeout: float = 5.0) -> TelemetryFrame:
        """Wait until telemetry reports `mode` (compared by name)."""
        return await self.wait_for(lambda f: f.mode is mode, timeout, f"mode {mode}")

    async def wait_for_telemetry(self, timeout: float = 5.0) -> TelemetryFrame:
        """Wait for the first (or a fresh) telemetry frame."""
        return await self.wait_for(lambda f: True, timeout, "telemetry")
