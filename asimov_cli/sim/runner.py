"""`SimRunner`: runs a `SimRobot` in real time over a `RobotEndpoint`.

One task ticks at `telemetry_hz` of *real* time, so the link carries the load
a real robot puts on it whatever the `time_scale`, and publishes one frame per
tick. A second task sends system events as soon as they are due (a command's
controller event goes out at once, not at the next tick); a robot that speaks
the SDK protocol has none, and publishes RobotState frames on the same ticks.

The physics is advanced by the real time that passed times `time_scale`
whenever something happens: at each tick, before each command is handled (so
the robot's link clock stamps the packet when it really arrived), and at the
instant a trajectory session would time out, even between ticks. So a session
auto-DAMPs 200 ms after its last packet (plus the event loop's wake-up
latency), not at the next 10 Hz tick; the next frame reports it.

On an endpoint with media the runner also starts the robot's media loop
(`sim.media_pump`): its camera, its microphone and what its speaker hears.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from types import TracebackType
from typing import IO

from asimov_cli.session.transport import RobotEndpoint
from asimov_cli.sim.media_pump import MediaPump
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.sim.robot import SimRobot

log = logging.getLogger(__name__)


class SimRunner:
    """Drives `robot` through `endpoint`: commands in, telemetry and events out.

    `async with SimRunner(robot, endpoint):` starts and stops it; or call
    `start()` / `stop()`, or `run()` to serve until cancelled. `on_received` is
    called with each decoded command (e.g. to log what crossed the wire). Counters
    (`frames_pushed`, `frames_dropped`, `frames_refused`, `events_sent`) say what
    happened to each frame: dropped by `drop_fraction`, refused by a full link.
    `media` is the media loop while running on an endpoint with media (None
    otherwise); `speaker_sink` gets its speaker log's JSON lines.
    """

    def __init__(
        self,
        robot: SimRobot,
        endpoint: RobotEndpoint,
        *,
        on_received: Callable[[ReceivedCommand], None] | None = None,
        speaker_sink: IO[str] | None = None,
    ) -> None:
        self.robot = robot
        self.endpoint = endpoint
        self.on_received = on_received
        self.speaker_sink = speaker_sink
        self.media: MediaPump | None = None
        self.frames_pushed = 0
        self.frames_dropped = 0
        self.frames_refused = 0
        self.events_sent = 0
        self._paused = False
        self._tasks: list[asyncio.Task[None]] = []
        self._wake = asyncio.Event()
        self._started_at: float | None = None
        self._stepped_at = 0.0
        self._stopped = asyncio.Event()
        self.failure: BaseException | None = None

    # ------------------------------------------------------------ lifecycle
    async def start(self) -> None:
        """Open the endpoint and start the telemetry and event tasks."""
        if self._tasks:
            return
        await self.endpoint.open(self._on_command)
        self._stopped.clear()
        self._started_at = self._stepped_at = asyncio.get_running_loop().time()
        self._tasks = [
            asyncio.create_task(self._tick_loop(), name="sim-telemetry"),
            asyncio.create_task(self._event_loop(), name="sim-events"),
        ]
        for task in self._tasks:
            task.add_done_callback(self._task_ended)
        media = self.endpoint.media
        if media is not None:
            self.media = MediaPump(self.robot, media, speaker_sink=self.speaker_sink)
            await self.media.start()

    def _task_ended(self, task: asyncio.Task[None]) -> None:
        # A crashed loop must not leave a robot that silently stopped talking.
        if task.cancelled() or task.exception() is None:
            return
        self._fail(task.exception())

    def _fail(self, error: BaseException | None) -> None:
        self.failure = error
        log.error("the simulated robot stopped: %s: %s", type(error).__name__, error)
        self._stopped.set()

    async def stop(self) -> None:
        """Cancel the tasks, wait for them to end, and close the endpoint."""
        tasks, self._tasks = self._tasks, []
        media = self.media  # kept after the stop: its counters say what it sent
        for task in tasks:
            task.cancel()
        try:
            if media is not None:
                await media.stop()
            # A crash was logged by _task_ended; stopping must still close the link.
            await asyncio.gather(*tasks, return_exceptions=True)
        finally:
            self._stopped.set()
            await self.endpoint.close()

    async def run(self) -> None:
        """Start and serve until cancelled or stopped, then stop cleanly."""
        await self.start()
        try:
            await self._stopped.wait()
        finally:
            await self.stop()

    async def wait_stopped(self) -> None:
        """Return once the runner stopped, or one of its loops crashed (see `failure`)."""
        await self._stopped.wait()

    async def __aenter__(self) -> SimRunner:
        await self.start()
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.stop()

    # -------------------------------------------------------------- control
    def pause_telemetry(self) -> None:
        """Stop publishing telemetry (the robot keeps running); events keep flowing."""
        self._paused = True

    def resume_telemetry(self) -> None:
        """Publish telemetry again after `pause_telemetry`."""
        self._paused = False

    @property
    def telemetry_paused(self) -> bool:
        """True while telemetry is not published (paused or past `stop_telemetry_after_s`)."""
        if self._paused:
            return True
        limit = self.robot.config.stop_telemetry_after_s
        if limit is None or self._started_at is None:
            return False
        return asyncio.get_running_loop().time() - self._started_at >= limit

    # ---------------------------------------------------------------- tasks
    def _advance(self) -> None:
        """Bring the robot's clocks up to now."""
        now = asyncio.get_running_loop().time()
        self.robot.step((now - self._stepped_at) * self.robot.config.time_scale)
        self._stepped_at = now

    def _on_command(
        self, payload: bytes, received_us: int, *, lossy: bool = False, sender: str = ""
    ) -> None:
        if self.failure is not None:
            return
        try:
            self._advance()
        except Exception as exc:  # as a crashed tick would: stop, do not half-handle
            self._fail(exc)
            return
        record = self.robot.handle_command(payload, received_us, lossy=lossy, sender=sender)
        if record is not None and self.on_received is not None:
            self.on_received(record)
        self._wake.set()

    async def _tick_loop(self) -> None:
        loop = asyncio.get_running_loop()
        period = 1.0 / self.robot.config.telemetry_hz
        deadline = loop.time()
        while True:
            deadline += period
            now = loop.time()
            if deadline < now:  # fell behind (a busy machine): do not try to catch up
                deadline = now
            while now < deadline:
                # Wake early for a trajectory session's timeout, so the DAMP is on time.
                left = self.robot.session_time_left
                wake = deadline if left is None else min(deadline, self._stepped_at + left)
                await asyncio.sleep(max(0.0, wake - now))
                self._advance()
                now = loop.time()
            self._publish()

    def _publish(self) -> None:
        payload = self.robot.telemetry_frame()
        if self.telemetry_paused:
            pass
        elif payload is None:
            self.frames_dropped += 1
        elif self.endpoint.push_telemetry(payload):
            self.frames_pushed += 1
        else:
            self.frames_refused += 1
        if self.robot.events.pending:
            self._wake.set()

    async def _event_loop(self) -> None:
        while True:
            await self._wake.wait()
            self._wake.clear()
            for event in self.robot.pop_events():
                try:
                    await self.endpoint.send_event(event.SerializeToString())
                except Exception as exc:  # the link is the endpoint's business; keep serving
                    log.warning("simulated robot could not send an event: %s", exc)
                else:
                    self.events_sent += 1
