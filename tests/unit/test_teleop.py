"""Teleop over the in-process link: what held keys put on the wire, and every way motion ends."""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import pytest

from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.limits import TELEOP_FIRST_REPEAT_S
from asimov_cli.motion.teleop import Teleop
from asimov_cli.session.notices import STOP_TOPIC, stop_notice
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

BOUND_S = 10.0
REPEAT_S = 0.033  # a terminal's auto-repeat interval


@asynccontextmanager
async def teleop_on_sim(
    **settings: object,
) -> AsyncIterator[tuple[Teleop, SimRobot, SimRunner]]:
    link = InProcessLink()
    robot = SimRobot(SimConfig(telemetry_hz=50.0, **settings))  # type: ignore[arg-type]
    async with SimRunner(robot, link.robot) as runner, RobotSession(link.client) as session:
        await session.wait_for_telemetry(BOUND_S)
        teleop = Teleop(session)
        task = asyncio.create_task(teleop.run())
        try:
            yield teleop, robot, runner
        finally:
            task.cancel()
            await teleop.close()


async def hold_key(teleop: Teleop, key: str, seconds: float) -> float:
    """Press `key`, then repeat it as a terminal does; the monotonic time of the last repeat."""
    teleop.press(key)
    await asyncio.sleep(0.5)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        teleop.press(key)
        await asyncio.sleep(REPEAT_S)
    teleop.press(key)
    return time.monotonic()


def velocities(commands: list[ReceivedCommand]) -> list[tuple[float, float, float]]:
    out = []
    for received in commands:
        assert received.kind == "velocity", received
        v = received.command.velocity
        out.append((round(v.vx, 4), round(v.vy, 4), round(v.vyaw, 4)))
    return out


async def quiet_for(robot: SimRobot, seconds: float) -> int:
    count = len(robot.commands)
    await asyncio.sleep(seconds)
    return len(robot.commands) - count


async def test_a_held_key_sends_10_hz_then_one_zero_within_the_deadman() -> None:
    async with teleop_on_sim() as (teleop, robot, _):
        await hold_key(teleop, "w", 1.0)
        last_us = codec.now_us()
        await asyncio.sleep(0.6)
        sent = list(robot.commands)
        assert await quiet_for(robot, 0.5) == 0  # after the zero: nothing
    vs = velocities(sent)
    assert vs[-1] == (0.0, 0.0, 0.0)
    assert all(v == (0.2, 0.0, 0.0) for v in vs[:-1])  # half the 0.4 m/s soft limit
    moving = sent[:-1]
    span_s = (moving[-1].received_us - moving[0].received_us) / 1e6
    rate_hz = (len(moving) - 1) / span_s
    assert 6.0 <= rate_hz <= 10.5, rate_hz  # re-sent at 10 Hz (a loaded machine may lag)
    # The deadman: the zero follows the last repeat by 0.3 s (bench/teleop_timing.py
    # measures it; the bounds here only tell the deadman from an early or missing zero).
    after_s = (sent[-1].received_us - last_us) / 1e6
    assert 0.2 <= after_s <= 1.0, after_s


async def test_space_stops_at_once_and_the_held_key_does_not_resume() -> None:
    async with teleop_on_sim() as (teleop, robot, _):
        teleop.press("d")
        await asyncio.sleep(0.2)
        teleop.stop_now()
        await asyncio.sleep(0.05)
        assert velocities(robot.commands)[-1] == (0.0, 0.0, 0.0)
        assert teleop.status.banner is not None and "STOPPED" in teleop.status.banner
        count = len(robot.commands)
        for _ in range(20):  # the key is still held, repeating
            teleop.press("d")
            await asyncio.sleep(REPEAT_S)
        assert len(robot.commands) == count
        await asyncio.sleep(TELEOP_FIRST_REPEAT_S + 0.1)  # let go ...
        teleop.press("d")  # ... and pressed again: it moves
        await asyncio.sleep(0.05)
        assert velocities(robot.commands)[-1] == (0.0, -0.2, 0.0)


@pytest.mark.parametrize(
    ("damp", "banner"),
    [(False, "stopped by asimov-bob@desk"), (True, "stopped by asimov-bob@desk, who sent DAMP")],
)
async def test_a_stop_from_another_client_ends_the_motion_and_names_it(
    damp: bool, banner: str
) -> None:
    async with teleop_on_sim() as (teleop, robot, _):
        teleop.press("q")
        await asyncio.sleep(0.2)
        teleop.session.on_notice(STOP_TOPIC, stop_notice(1, 1, damp=damp), "asimov-bob@desk")
        await asyncio.sleep(0.2)
        assert velocities(robot.commands)[-1] == (0.0, 0.0, 0.0)
        assert teleop.status.banner == banner
        assert not teleop.moving


async def test_a_stop_that_comes_as_the_key_is_let_go_is_still_named() -> None:
    async with teleop_on_sim() as (teleop, robot, _):
        teleop.press("q")
        await asyncio.sleep(0.2)
        # In one turn: the notice, and the key's release (a key-up, or the deadman).
        teleop.session.on_notice(STOP_TOPIC, stop_notice(1, 1), "asimov-bob@desk")
        teleop.release("q")
        await asyncio.sleep(0.2)
        assert velocities(robot.commands)[-1] == (0.0, 0.0, 0.0)
        assert teleop.status.banner == "stopped by asimov-bob@desk"
        assert not teleop.moving


async def test_damp_in_a_room_sends_its_second_damp_before_a_stand() -> None:
    async with teleop_on_sim() as (teleop, robot, _):

        async def someone_is_there(topic: str, payload: bytes) -> bool:
            return True

        teleop.session.transport.send_notice = someone_is_there  # type: ignore[method-assign]
        teleop.press("w")
        await asyncio.sleep(0.2)
        await teleop.halt()
        first = await teleop.damp()
        await teleop.settle()  # what the dashboard does before a STAND
        await teleop.session.send(codec.mode("STAND"))
        await asyncio.sleep(0.1)
    modes = [c.command for c in robot.commands if c.kind == "mode"]
    assert [c.mode.mode for c in modes] == [pb.MODE_DAMP, pb.MODE_DAMP, pb.MODE_STAND]
    assert modes[0].sequence == first.sequence


async def test_stale_telemetry_stops_motion_and_a_held_key_does_not_resume() -> None:
    async with teleop_on_sim() as (teleop, robot, runner):
        hold = asyncio.create_task(hold_key(teleop, "w", 2.5))
        await asyncio.sleep(0.7)
        runner.pause_telemetry()
        await asyncio.sleep(0.9)
        assert velocities(robot.commands)[-1] == (0.0, 0.0, 0.0)
        assert teleop.status.banner is not None and "stale" in teleop.status.banner.lower()
        count = len(robot.commands)
        runner.resume_telemetry()
        await hold  # the key was held all along: it must not move the robot again
        assert len(robot.commands) == count


async def test_nothing_moves_a_robot_in_damp() -> None:
    async with teleop_on_sim(start_mode=RobotMode.DAMP) as (teleop, robot, _):
        teleop.press("w")
        await asyncio.sleep(0.3)
        assert robot.commands == []
        assert teleop.status.banner is not None and "DAMP" in teleop.status.banner


async def test_halt_sends_the_zero_before_the_mode_command() -> None:
    async with teleop_on_sim() as (teleop, robot, _):
        teleop.press("w")
        await asyncio.sleep(0.2)
        await teleop.halt()
        await teleop.settle()
        await teleop.session.send(codec.mode("STAND"))
        await asyncio.sleep(0.1)
        kinds = [c.kind for c in robot.commands]
        assert kinds[-2:] == ["velocity", "mode"]
        assert velocities(robot.commands[-2:-1]) == [(0.0, 0.0, 0.0)]


async def test_leaving_while_a_key_is_held_sends_a_zero() -> None:
    async with teleop_on_sim() as (teleop, robot, _):
        teleop.press("w")
        await asyncio.sleep(0.15)
        assert teleop.moving
    assert velocities(robot.commands)[-1] == (0.0, 0.0, 0.0)


async def test_speed_steps_stay_within_the_soft_limits() -> None:
    async with teleop_on_sim() as (teleop, robot, _):
        for _ in range(6):
            teleop.faster()
        teleop.press("e")
        await asyncio.sleep(0.1)
        assert velocities(robot.commands)[-1] == (0.0, 0.0, -0.8)
        for _ in range(6):
            teleop.slower()
        teleop.press("e")
        await asyncio.sleep(0.1)
        assert velocities(robot.commands)[-1] == (0.0, 0.0, -0.2)
