"""RobotSession over the in-process link against the simulated robot (real bytes both ways)."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import EventFrame, LinkHealth, TelemetryFrame
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec

TIMEOUT = 10.0


@asynccontextmanager
async def simulated(
    config: SimConfig | None = None, stale_after: float = 0.5, lost_after: float = 2.0
) -> AsyncIterator[tuple[RobotSession, SimRobot, SimRunner]]:
    link = InProcessLink()
    robot = SimRobot(config or SimConfig(telemetry_hz=20.0))
    session = RobotSession(link.client, stale_after=stale_after, lost_after=lost_after)
    async with SimRunner(robot, link.robot) as runner, session:
        yield session, robot, runner


async def take(stream: AsyncIterator[TelemetryFrame], count: int) -> list[TelemetryFrame]:
    frames = []
    async for frame in stream:
        frames.append(frame)
        if len(frames) == count:
            break
    return frames


async def healths_until_lost(session: RobotSession) -> set[LinkHealth]:
    """Poll the session's link health until LOST; the states seen on the way."""
    seen: set[LinkHealth] = set()
    async with asyncio.timeout(TIMEOUT):
        while True:
            health = session.health
            if health is LinkHealth.LOST:
                return seen
            seen.add(health)
            await asyncio.sleep(0.02)


async def test_telemetry_arrives_in_sequence_with_25_joints() -> None:
    async with simulated() as (session, _, _):
        frames = await asyncio.wait_for(take(session.telemetry(), 5), TIMEOUT)
    sequences = [f.sequence for f in frames]
    assert sequences == sorted(sequences) and len(set(sequences)) == 5
    assert all(len(f.message.joint_pos) == 25 for f in frames)
    assert all(f.mode is RobotMode.STAND for f in frames)


async def test_velocity_crosses_byte_exact_and_the_robot_walks() -> None:
    async with simulated() as (session, robot, _):
        command = await session.send(codec.velocity(vx=0.3))
        frame = await session.wait_for_mode(RobotMode.MOVE, timeout=TIMEOUT)
        assert frame.mode is RobotMode.MOVE
        (received,) = robot.commands
        assert received.payload == command.SerializeToString()
        assert received.command == command and received.applied
        frame = await session.wait_for(
            lambda f: f.message.applied_cmd.seq == command.sequence, TIMEOUT, "applied command"
        )
        assert frame.message.applied_cmd.recv_us == received.received_us


async def test_damp_is_reported_after_the_command() -> None:
    async with simulated() as (session, robot, _):
        await session.send(codec.mode("DAMP"))
        await session.wait_for_mode(RobotMode.DAMP, timeout=TIMEOUT)
        assert robot.mode is RobotMode.DAMP
        await session.send(codec.mode("STAND"))
        await session.wait_for_mode(RobotMode.STAND, timeout=TIMEOUT)  # after the ramp


async def test_link_health_goes_stale_then_lost_when_telemetry_stops() -> None:
    async with simulated(stale_after=0.3, lost_after=0.8) as (session, _, runner):
        await session.wait_for_telemetry(timeout=TIMEOUT)
        assert session.health is LinkHealth.FRESH
        runner.pause_telemetry()
        assert LinkHealth.STALE in await healths_until_lost(session)
        runner.resume_telemetry()
        await session.wait_for_telemetry(timeout=TIMEOUT)
        assert session.health is LinkHealth.FRESH


async def test_stop_telemetry_after_s_loses_the_link() -> None:
    config = SimConfig(telemetry_hz=20.0, stop_telemetry_after_s=0.3)
    async with simulated(config, stale_after=0.2, lost_after=0.5) as (session, _, runner):
        await session.wait_for_telemetry(timeout=TIMEOUT)
        assert LinkHealth.STALE in await healths_until_lost(session)
        assert runner.telemetry_paused


async def test_events_yield_diagnostics_and_the_controller_change() -> None:
    config = SimConfig(telemetry_hz=20.0, diagnostics_every_s=0.2)
    async with simulated(config) as (session, _, _):
        seen: list[EventFrame] = []
        async with asyncio.timeout(TIMEOUT):
            async for event in session.events():
                seen.append(event)
                if len(seen) == 1:
                    await session.send(codec.mode("STAND"))
                if event.kind == "controller":
                    break
        diagnostics = [e for e in seen if e.kind == "diagnostics"]
        assert diagnostics and len(diagnostics[0].message.diagnostics.can_health) == 4
        assert diagnostics[0].message.diagnostics.controller == ""
        assert seen[-1].message.controller.current == "cloud"


async def test_runner_stops_cleanly_and_closes_the_endpoint() -> None:
    link = InProcessLink()
    runner = SimRunner(SimRobot(SimConfig(telemetry_hz=50.0)), link.robot)
    await runner.start()
    assert link.on_command is not None
    await asyncio.sleep(0.1)
    await runner.stop()
    assert link.on_command is None
    pushed = runner.frames_pushed
    await asyncio.sleep(0.1)
    assert runner.frames_pushed == pushed > 0
