"""SimRunner over the in-process link, seen from a bare sink (no session in between)."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable

import pytest

from asimov_cli.model.alerts import FALL_DETECTED
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

TIMEOUT = 10.0


class Sink:
    """Collects what the robot sends, decoded with the project's classes."""

    def __init__(self) -> None:
        self.frames: list[pb.EdgeTelemetry] = []
        self.events: list[pb.EdgeEvent] = []
        self.changed = asyncio.Event()

    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        self.frames.append(pb.EdgeTelemetry.FromString(payload))
        self.changed.set()

    def on_event(self, payload: bytes, received_us: int) -> None:
        self.events.append(pb.EdgeEvent.FromString(payload))
        self.changed.set()

    def on_link_lost(self, error: Exception) -> None:
        raise AssertionError(f"link lost: {error}")

    def on_link_interrupted(self, reason: str) -> None:
        raise AssertionError(f"link interrupted: {reason}")

    def on_notice(self, topic: str, payload: bytes, sender: str) -> None:
        raise AssertionError(f"a notice on a link with no other client: {topic}")

    async def until(self, condition: Callable[[], object], what: str) -> None:
        try:
            async with asyncio.timeout(TIMEOUT):
                while not condition():
                    self.changed.clear()
                    await self.changed.wait()
        except TimeoutError:
            raise AssertionError(f"timed out waiting for {what}") from None


async def connected(config: SimConfig) -> tuple[InProcessLink, Sink, SimRunner]:
    link, sink = InProcessLink(), Sink()
    await link.client.open(sink)
    runner = SimRunner(SimRobot(config), link.robot)
    await runner.start()
    return link, sink, runner


async def test_time_scale_runs_physics_faster_than_real_time() -> None:
    _, sink, runner = await connected(SimConfig(time_scale=20.0, telemetry_hz=20.0))
    started = time.monotonic()
    await sink.until(lambda: len(sink.frames) >= 10, "ten frames")
    await runner.stop()
    assert runner.robot.sim_time > 5 * (time.monotonic() - started)


async def test_a_command_shows_in_the_next_frame_and_its_controller_event_at_once() -> None:
    link, sink, runner = await connected(SimConfig(telemetry_hz=5.0))
    try:
        await sink.until(lambda: sink.frames, "a frame")
        await link.client.send_command(
            codec.CommandEncoder().envelope(codec.velocity(vx=0.3)).SerializeToString()
        )
        await sink.until(lambda: any(e.HasField("controller") for e in sink.events), "event")
        # Any frame built before the command was delivered before its event.
        seen = len(sink.frames)
        await sink.until(lambda: len(sink.frames) > seen, "the next frame")
        assert sink.frames[seen].fw_mode == pb.FW_MODE_MOVE
    finally:
        await runner.stop()


async def stream_trajectory(link: InProcessLink, seconds: float) -> None:
    """Hold the stand pose at 50 Hz for `seconds`, as play-trajectory streams."""
    encoder = codec.CommandEncoder()
    request = codec.full_trajectory([codec.joint_segment(list(STAND_POSE))])
    for _ in range(round(seconds * 50)):
        await link.client.send_command(encoder.envelope(request).SerializeToString())
        await asyncio.sleep(0.02)


async def test_a_trajectory_session_auto_damps_200_ms_after_its_last_packet() -> None:
    link, sink, runner = await connected(SimConfig())  # telemetry at 10 Hz
    robot, loop = runner.robot, asyncio.get_running_loop()
    arrivals: list[float] = []
    runner.on_received = lambda record: arrivals.append(loop.time())
    try:
        await sink.until(lambda: sink.frames, "a frame")
        await stream_trajectory(link, 0.6)
        assert robot.in_trajectory_session and not robot.auto_damps
        async with asyncio.timeout(TIMEOUT):
            while robot.mode is RobotMode.MOVE:
                await asyncio.sleep(0.002)
        late = loop.time() - arrivals[-1]
        assert 0.199 <= late <= 0.3, f"auto-DAMP {late * 1000:.0f} ms after the last packet"
        assert [d.reason for d in robot.auto_damps] == ["trajectory session timeout"]
        seen = len(sink.frames)
        await sink.until(lambda: len(sink.frames) > seen, "the next frame")
        assert sink.frames[seen].fw_mode == pb.FW_MODE_DAMP
        assert any(f.fw_mode == pb.FW_MODE_MOVE for f in sink.frames[:seen])

        def fell() -> bool:
            return any(a.id == FALL_DETECTED for a in sink.frames[-1].active_alerts)

        await sink.until(fell, "FALL_DETECTED")  # it was standing
    finally:
        await runner.stop()


async def test_stand_ends_a_trajectory_session_under_the_runner_without_a_damp() -> None:
    link, sink, runner = await connected(SimConfig(telemetry_hz=20.0))
    try:
        await stream_trajectory(link, 0.3)
        encoder = codec.CommandEncoder(first_sequence=100)
        await link.client.send_command(encoder.envelope(codec.mode("STAND")).SerializeToString())
        await asyncio.sleep(0.5)
        assert runner.robot.mode is RobotMode.STAND and runner.robot.ramping
        assert not runner.robot.auto_damps
        assert sink.frames[-1].fw_mode == pb.FW_MODE_STAND
    finally:
        await runner.stop()


async def test_drop_fraction_drops_frames_before_the_link() -> None:
    _, sink, runner = await connected(SimConfig(telemetry_hz=100.0, drop_fraction=0.5))
    try:
        await sink.until(lambda: len(sink.frames) >= 20, "twenty frames")
    finally:
        await runner.stop()
    assert runner.frames_dropped > 0 and runner.frames_pushed == len(sink.frames)
    sequences = [f.sequence for f in sink.frames]
    assert sequences[-1] - sequences[0] + 1 > len(sequences)  # the gaps are visible


async def test_run_serves_until_cancelled_then_closes() -> None:
    link, sink = InProcessLink(), Sink()
    await link.client.open(sink)
    robot = SimRobot(SimConfig(telemetry_hz=50.0, start_mode=RobotMode.DAMP))
    task = asyncio.create_task(SimRunner(robot, link.robot).run())
    await sink.until(lambda: len(sink.frames) >= 3, "three frames")
    task.cancel()
    with pytest.raises(asyncio.CancelledError):
        await task
    assert link.on_command is None
    assert all(f.fw_mode == pb.FW_MODE_DAMP for f in sink.frames)


class BrokenRobot(SimRobot):
    """A robot whose physics fails on the first tick, as a bad setting once made it."""

    def step(self, dt_s: float) -> None:
        raise OverflowError("cannot convert float infinity to integer")


async def test_a_crashed_loop_stops_the_runner_and_still_closes_the_link(
    caplog: pytest.LogCaptureFixture,
) -> None:
    link = InProcessLink()
    runner = SimRunner(BrokenRobot(SimConfig(telemetry_hz=100.0)), link.robot)
    await runner.start()
    await asyncio.wait_for(runner.wait_stopped(), TIMEOUT)
    assert isinstance(runner.failure, OverflowError)
    assert "the simulated robot stopped: OverflowError" in caplog.text
    await runner.stop()  # does not raise the crash again
    assert link.on_command is None  # the endpoint was closed
