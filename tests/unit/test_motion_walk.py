"""The walk loop over the in-process link: every way out ends in a zero at the robot."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import pytest

from asimov_cli.motion.ending import MotionResult, Sent, ZeroNotDelivered, send_final
from asimov_cli.motion.walk import walk
from asimov_cli.session.errors import LinkError, LinkInterrupted, RobotWentLimp, StoppedByPeer
from asimov_cli.session.notices import STOP_TOPIC, stop_notice
from asimov_cli.session.session import RobotSession
from asimov_cli.session.transport import TransportSink
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec

BOUND_S = 10.0


class BreakableLink(InProcessLink):
    """An in-process link whose client end can be made to fail, or be slow, on every send."""

    def __init__(self) -> None:
        super().__init__()
        self.broken = False
        self.delay_s = 0.0
        self.lose_next = 0  # packets to lose without an error, as a resuming SDK can
        real = self.client.send_command

        async def send_command(payload: bytes) -> None:
            if self.broken:
                raise LinkError("the link is down")
            await asyncio.sleep(self.delay_s)
            if self.lose_next:
                self.lose_next -= 1
                return
            await real(payload)

        self.client.send_command = send_command  # type: ignore[method-assign]


@asynccontextmanager
async def simulated(
    link: InProcessLink | None = None,
) -> AsyncIterator[tuple[RobotSession, SimRobot]]:
    link = link or InProcessLink()
    robot = SimRobot(SimConfig(telemetry_hz=50.0))
    async with SimRunner(robot, link.robot), RobotSession(link.client) as session:
        yield session, robot


def start_walk(session: RobotSession, result: MotionResult, sent: list[Sent]) -> asyncio.Task[None]:
    return asyncio.create_task(
        walk(
            session,
            codec.velocity(vx=0.3),
            rate_hz=20.0,
            duration_s=None,
            wait_s=BOUND_S,
            on_send=sent.append,
            result=result,
        )
    )


async def until_sent(sent: list[Sent], count: int) -> None:
    async with asyncio.timeout(BOUND_S):
        while len(sent) < count:
            await asyncio.sleep(0.01)


async def settle(robot: SimRobot, count: int) -> None:
    async with asyncio.timeout(BOUND_S):
        while len(robot.commands) < count:
            await asyncio.sleep(0.01)


def last_velocity(robot: SimRobot) -> tuple[float, float, float]:
    v = robot.commands[-1].command.velocity
    assert robot.commands[-1].kind == "velocity"
    return (v.vx, v.vy, v.vyaw)


async def test_a_stop_notice_ends_the_walk_with_a_zero_naming_the_sender() -> None:
    async with simulated() as (session, robot):
        result, sent = MotionResult(), []
        task = start_walk(session, result, sent)
        await until_sent(sent, 3)
        session.on_notice(STOP_TOPIC, stop_notice(7, 1), "asimov-ops@bench-1a2b3c")
        with pytest.raises(StoppedByPeer, match=r"^stopped by asimov-ops@bench-1a2b3c$"):
            await asyncio.wait_for(task, BOUND_S)
        await settle(robot, len(sent))
    assert sent[-1].final and result.final_sequence == sent[-1].command.sequence
    assert last_velocity(robot) == (0.0, 0.0, 0.0)
    assert StoppedByPeer.exit_code == 4


async def test_a_stop_notice_from_before_the_walk_does_not_stop_it() -> None:
    async with simulated() as (session, robot):
        session.on_notice(STOP_TOPIC, b"not json at all", "someone")
        result, sent = MotionResult(), []
        task = start_walk(session, result, sent)
        await until_sent(sent, 3)
        assert not task.done()
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
        await settle(robot, len(sent))
    assert result.reason == "interrupted"
    assert last_velocity(robot) == (0.0, 0.0, 0.0)


async def test_an_interrupted_link_ends_the_walk_and_it_never_resumes() -> None:
    async with simulated() as (session, robot):
        result, sent = MotionResult(), []
        task = start_walk(session, result, sent)
        await until_sent(sent, 2)
        session.on_link_interrupted("reconnecting to the LiveKit server")
        with pytest.raises(LinkInterrupted, match=r"interrupted \(reconnecting"):
            await asyncio.wait_for(task, BOUND_S)
        count = len(robot.commands)
        await asyncio.sleep(0.3)  # telemetry is fresh again, and nothing more is sent
        assert len(robot.commands) == count
    assert last_velocity(robot) == (0.0, 0.0, 0.0)


async def test_a_zero_that_cannot_be_delivered_is_reported(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr("asimov_cli.motion.ending.FINAL_DEADLINE_S", 0.6)
    link = BreakableLink()
    async with simulated(link) as (session, _robot):
        result, sent = MotionResult(), []
        task = start_walk(session, result, sent)
        await until_sent(sent, 2)
        link.broken = True
        with pytest.raises(
            ZeroNotDelivered, match=r"zero velocity could not be delivered within 0\.6 s"
        ):
            await asyncio.wait_for(task, BOUND_S)
    assert result.final_sequence is None and result.final_error == "the link is down"


def test_the_session_is_the_sink_the_transports_call() -> None:
    sink: TransportSink = RobotSession(InProcessLink().client)
    assert callable(sink.on_notice) and callable(sink.on_link_interrupted)


async def test_a_cancellation_during_the_final_zero_does_not_cut_it_short() -> None:
    link = BreakableLink()
    async with simulated(link) as (session, robot):
        await session.wait_for_telemetry(BOUND_S)
        link.delay_s = 0.3  # the zero is on its way when Ctrl-C comes
        result = MotionResult(reason="done")
        final = asyncio.create_task(
            send_final(session, codec.zero_velocity(), result, lambda c, f: None, cause=None)
        )
        await asyncio.sleep(0.1)
        final.cancel()
        with pytest.raises(asyncio.CancelledError):
            await final
        await settle(robot, 1)
    assert result.final_sequence == robot.commands[-1].command.sequence
    assert last_velocity(robot) == (0.0, 0.0, 0.0)


async def test_a_final_zero_lost_on_the_way_is_sent_again_until_the_robot_applies_it() -> None:
    link = BreakableLink()
    async with simulated(link) as (session, robot):
        result, sent = MotionResult(), []
        task = start_walk(session, result, sent)
        await until_sent(sent, 3)
        # No await between these two: the next packet is the final zero, and it vanishes.
        link.lose_next = 1
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
        await settle(robot, 1)
    finals = [s for s in sent if s.final]
    assert len(finals) == result.final_sends == 2  # the lost one, then the one applied
    assert result.final_confirmed is True
    assert robot.commands[-1].command.sequence == finals[-1].command.sequence
    assert last_velocity(robot) == (0.0, 0.0, 0.0)


async def test_a_robot_that_goes_limp_mid_walk_ends_it() -> None:
    async with simulated() as (session, robot):
        result, sent = MotionResult(), []
        task = start_walk(session, result, sent)
        await until_sent(sent, 3)
        # Someone else's DAMP (or a fault) reaches the robot; telemetry reports it.
        damp = codec.CommandEncoder().envelope(codec.mode("DAMP")).SerializeToString()
        robot.handle_command(damp, codec.now_us())
        with pytest.raises(RobotWentLimp, match="went to DAMP during the motion"):
            await asyncio.wait_for(task, BOUND_S)
        await settle(robot, len(sent) + 1)
    assert sent[-1].final and last_velocity(robot) == (0.0, 0.0, 0.0)
    assert RobotWentLimp.exit_code == 1


async def test_a_final_zero_lost_while_telemetry_paused_is_sent_again_once_it_is_back() -> None:
    link = BreakableLink()
    robot = SimRobot(SimConfig(telemetry_hz=50.0))
    async with SimRunner(robot, link.robot) as runner, RobotSession(link.client) as session:
        result, sent = MotionResult(), []
        task = start_walk(session, result, sent)
        await until_sent(sent, 3)
        link.lose_next = 1  # no await before the cancel: the final zero is the one lost
        runner.pause_telemetry()  # and the link goes quiet, as during an SDK resume
        task.cancel()
        await asyncio.sleep(1.0)  # past the 0.5 s confirmation window, telemetry stale
        runner.resume_telemetry()
        with pytest.raises(asyncio.CancelledError):
            await asyncio.wait_for(task, BOUND_S)
        await settle(robot, 1)
    assert result.final_sends == 2 and result.final_confirmed is True
    assert last_velocity(robot) == (0.0, 0.0, 0.0)
