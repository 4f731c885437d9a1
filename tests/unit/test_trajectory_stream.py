"""Streaming a plan over the in-process link: one segment per message, and how it ends."""

from __future__ import annotations

import asyncio
from asyncio import timeout
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

import pytest

from asimov_cli.model.modes import RobotMode
from asimov_cli.model.waits import wait_for
from asimov_cli.motion.ending import MotionResult, Sent
from asimov_cli.motion.trajectory_file import load_trajectory
from asimov_cli.motion.trajectory_speed import Interp
from asimov_cli.motion.trajectory_stream import PlayOptions, plan_from_robot, play
from asimov_cli.session.errors import NotReached, RobotWentLimp, StoppedByPeer, UsageError
from asimov_cli.session.notices import STOP_TOPIC, stop_notice
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

BOUND_S = 20.0
OPTIONS = PlayOptions(50.0, Interp.MINJERK, 0.5)


@asynccontextmanager
async def simulated(**config: object) -> AsyncIterator[tuple[RobotSession, SimRobot]]:
    link = InProcessLink()
    robot = SimRobot(SimConfig(telemetry_hz=50.0, **config))  # type: ignore[arg-type]
    async with SimRunner(robot, link.robot), RobotSession(link.client) as session:
        yield session, robot


def nod(tmp_path: Path, seconds: float = 2.0) -> Path:
    path = tmp_path / "nod.csv"
    path.write_text(f"t,Neck_Pitch\n0,0\n{seconds / 2},0.2\n{seconds},0\n")
    return path


async def test_the_plan_streams_then_stand(tmp_path: Path) -> None:
    async with simulated() as (session, robot):
        plan = await plan_from_robot(session, load_trajectory(nod(tmp_path, 0.5)), OPTIONS, 5)
        sent: list[Sent] = []
        await play(session, plan, hold=False, on_send=sent.append, result=MotionResult())
        await asyncio.sleep(0.1)
    kinds = [c.kind for c in robot.commands]
    assert kinds == ["trajectory"] * plan.segment_count + ["mode"]
    assert robot.commands[-1].command.mode.mode == pb.MODE_STAND
    assert [c.command.sequence for c in robot.commands] == [s.command.sequence for s in sent]


async def test_a_robot_that_goes_limp_mid_trajectory_gets_no_stand(tmp_path: Path) -> None:
    async with simulated() as (session, robot):
        plan = await plan_from_robot(session, load_trajectory(nod(tmp_path)), OPTIONS, 5)
        damp_after_packet(session, robot, 10)
        result, sent = MotionResult(), []
        with pytest.raises(RobotWentLimp):
            await wait_for(
                play(session, plan, hold=False, on_send=sent.append, result=result), BOUND_S
            )
    modes = [c.command.mode.mode for c in robot.commands if c.kind == "mode"]
    assert modes == [pb.MODE_DAMP]  # the outside DAMP, and no STAND after it
    assert [c.kind for c in robot.commands] == ["trajectory"] * 10 + ["mode"]
    assert result.final_sequence is None
    assert result.final_skipped == "the robot went to DAMP during the trajectory"


def damp_after_packet(session: RobotSession, robot: SimRobot, count: int) -> None:
    """The robot goes to DAMP after `count` packets, and telemetry says so before the next one.

    The order matters: a trajectory packet starts a session from DAMP (facts §3),
    so one that reaches the robot before telemetry has reported the DAMP takes
    the robot back to MOVE and the stream never learns of the DAMP. That race
    is the firmware's (docs/safety.md); this test holds the next packet back
    until the DAMP has been reported, the case the stream can act on.
    """
    send, sends = session.send, 0

    async def send_then_damp(body: codec.CommandBody) -> pb.CloudCommand:
        nonlocal sends
        command = await send(body)
        sends += 1
        if sends == count:
            async with timeout(BOUND_S):
                while len(robot.commands) < count:  # the packet is still on its way
                    await asyncio.sleep(0.001)
            damp = codec.CommandEncoder().envelope(codec.mode("DAMP")).SerializeToString()
            robot.handle_command(damp, codec.now_us())
            await session.wait_for_mode(RobotMode.DAMP, BOUND_S)
        return command

    session.send = send_then_damp  # type: ignore[method-assign]


async def notice_mid_trajectory(
    tmp_path: Path, notice: bytes
) -> tuple[SimRobot, MotionResult, int, StoppedByPeer]:
    """Play the nod, and after 10 packets a stop notice from asimov-bob@desk arrives.

    What the robot received, the result, the plan's length and what the play raised.
    """
    async with simulated() as (session, robot):
        plan = await plan_from_robot(session, load_trajectory(nod(tmp_path)), OPTIONS, 5)
        result, sent = MotionResult(), []
        task = asyncio.create_task(
            play(session, plan, hold=False, on_send=sent.append, result=result)
        )
        async with timeout(BOUND_S):
            while len(sent) < 10:
                await asyncio.sleep(0.01)
        session.on_notice(STOP_TOPIC, notice, "asimov-bob@desk")
        with pytest.raises(StoppedByPeer) as raised:
            await wait_for(task, BOUND_S)
        await asyncio.sleep(0.1)
    return robot, result, plan.segment_count, raised.value


async def test_a_damp_notice_ends_the_trajectory_without_stand(tmp_path: Path) -> None:
    # Another client's `asimov damp`: its DAMP may not be in telemetry yet (the
    # next packet would undo it), so the notice alone must stop the stream.
    notice = stop_notice(1, 1, damp=True)
    robot, result, planned, error = await notice_mid_trajectory(tmp_path, notice)
    assert str(error) == "stopped by asimov-bob@desk, who sent DAMP"
    assert {c.kind for c in robot.commands} == {"trajectory"}  # no STAND
    assert len(robot.commands) < planned
    assert result.final_skipped == "stopped by asimov-bob@desk, who sent DAMP during the trajectory"


async def test_a_plain_stop_notice_ends_the_trajectory_with_stand(tmp_path: Path) -> None:
    robot, result, _, error = await notice_mid_trajectory(tmp_path, stop_notice(1, 1))
    assert str(error) == "stopped by asimov-bob@desk"
    assert robot.commands[-1].command.mode.mode == pb.MODE_STAND
    assert result.final_skipped is None


async def test_a_robot_in_damp_or_move_is_refused_before_anything_is_sent(tmp_path: Path) -> None:
    keyframes = load_trajectory(nod(tmp_path))
    async with simulated(start_mode="DAMP") as (session, robot):
        with pytest.raises(NotReached, match="in DAMP"):
            await plan_from_robot(session, keyframes, OPTIONS, 5)
    assert robot.commands == []
    async with simulated() as (session, robot):
        await session.send(codec.velocity(vx=0.1))
        await session.wait_for(lambda f: f.mode.value == "MOVE", 5, "MOVE")
        with pytest.raises(NotReached, match="in MOVE"):
            await plan_from_robot(session, keyframes, OPTIONS, 5)
    assert [c.kind for c in robot.commands] == ["velocity"]


def test_the_rate_must_keep_the_session_fed_and_the_sequence_rule() -> None:
    for rate in (10.0, 150.0, float("nan")):
        with pytest.raises(UsageError, match=r"--rate must be within 20\.\.100 Hz"):
            PlayOptions(rate, Interp.LINEAR, 0.5)
