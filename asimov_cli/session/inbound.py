"""What comes in from the robot: the receiving half of `RobotSession` (its base class).

The transport delivers here (the `TransportSink` methods): telemetry and
events are decoded in the robot's protocol (a RobotState whose joint arrays
are not 25 long counts as undecodable; `sdk.StateWatch` drops duplicate and
reordered RobotStates and spots firmware restarts), shown to the taps,
kept (`latest`) and fanned out to every reader of `telemetry()` and
`events()`. What must end a running motion (a stop notice, an interrupted or
lost link, a failed tap, a firmware restart) raises the alarm that
`wait_for_alarm` sleeps on (see guard.MotionGuard). The link's freshness and
the waits on the robot's state (`wait_for_mode`, ...) are answered from here.

The state these methods read is made in `RobotSession.__init__` (session.py).
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable
from typing import TypeVar

from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import EventFrame, LinkHealth, TelemetryFrame, link_health
from asimov_cli.model.waits import wait_for
from asimov_cli.session import sdk
from asimov_cli.session.errors import AsimovError, LinkError, NotReached
from asimov_cli.session.fanout import Fanout
from asimov_cli.session.notices import STOP_TOPIC, StopRequest, read_stop_notice
from asimov_cli.session.tap import SessionTap
from asimov_cli.session.transport import Transport
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol

T = TypeVar("T")
_CLOSED = object()


class SessionInbound:
    """Decode what the robot sends, fan it out, keep the latest, answer waits on it."""

    # Made in RobotSession.__init__ (see there for what each means).
    transport: Transport
    taps: list[SessionTap]
    stale_after: float
    lost_after: float
    state_watch: sdk.StateWatch
    telemetry_stats: codec.DecodeStats
    event_stats: codec.DecodeStats
    latest: TelemetryFrame | None
    stop_count: int
    last_stop: StopRequest | None
    interruption_count: int
    last_interruption: str
    fault: AsimovError | None
    source_ended: bool
    _monotonic: Callable[[], float]
    _telemetry: Fanout[TelemetryFrame]
    _events: Fanout[EventFrame]
    _error: Exception | None
    _state_changed: asyncio.Event
    _alarm: asyncio.Event
    _open: bool
    _closed: bool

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
        problem = sdk.joint_count_problem(state)
        if problem:
            self.telemetry_stats.reject(problem)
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
        self._end_streams()

    def _end_streams(self) -> None:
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
            await wait_for(alarm.wait(), max(0.0, timeout))
        except TimeoutError:
            return False
        return True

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
                await wait_for(self._state_changed.wait(), min(remaining, 0.1))

    async def wait_for_mode(self, mode: RobotMode, timeout: float = 5.0) -> TelemetryFrame:
        """Wait until telemetry reports `mode` (compared by name)."""
        return await self.wait_for(lambda f: f.mode is mode, timeout, f"mode {mode}")

    async def wait_for_telemetry(self, timeout: float = 5.0) -> TelemetryFrame:
        """Wait for the first (or a fresh) telemetry frame."""
        return await self.wait_for(lambda f: True, timeout, "telemetry")
