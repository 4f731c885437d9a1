"""RobotSession's reading of an SDK robot's states: restarts, drops, frames, skew before a motion.

The fake robot and its helpers are test_session_sdk's: states built with the
maker's classes, commands read back with the maker's RobotCommand.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable
from typing import Any

import pytest
from asimov_protocol.v1 import asimov_common_pb2 as vendor_common
from test_session_sdk import (
    EPOCH,
    FIRST_STATE_SEQUENCE,
    MOVE,
    POLICY,
    STAND,
    TIMEOUT,
    FakeSdkRobot,
    f32,
    feed,
    received,
    sdk_robot,
    settle,
    until,
)

from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.ending import MotionResult, Sent
from asimov_cli.motion.guard import MotionGuard
from asimov_cli.motion.teleop import Teleop
from asimov_cli.motion.walk import walk
from asimov_cli.session.errors import RobotWentLimp
from asimov_cli.session.sdk import RobotRestarted, VersionSkew
from asimov_cli.wire import codec
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol


# ------------------------------------------------------------ restart detection
def _new_epoch(robot: FakeSdkRobot) -> dict[str, Any]:
    robot.epoch += 1
    return {}


def _sequence_back_1001(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence - 1001}


def _clock_back_over_1s(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"timestamp_us": robot.clock_us - 1_000_001}


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        (_new_epoch, "firmware_epoch_id"),
        (_sequence_back_1001, "state sequence fell back"),
        (_clock_back_over_1s, "firmware clock went back"),
    ],
    ids=["new epoch", "sequence back 1001", "clock back 1.000001 s"],
)
async def test_a_firmware_restart_is_counted_and_releases_motion(
    change: Callable[[FakeSdkRobot], dict[str, Any]], reason: str
) -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await feed(session, robot)
        guard = MotionGuard(session)
        guard.check()  # nothing yet
        await feed(session, robot, **change(robot))
        assert session.state_watch.restarts == 1
        assert reason in session.state_watch.last_restart
        # The restarted robot's frame is delivered: it is the state now.
        assert session.latest is not None and session.latest.state is not None
        assert session.latest.state.sequence == robot.sequence
        with pytest.raises(RobotRestarted, match="robot restarted") as raised:
            guard.check()
        assert raised.value.exit_code == 1
        # A motion started after the restart is not held up by it.
        MotionGuard(session).check()
        # Commands now carry the new boot's epoch.
        await session.send(codec.mode("STAND"))
        [command] = await received(robot, 1)
    assert command.firmware_epoch_id == robot.epoch


def _duplicate(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence, "timestamp_us": robot.clock_us}


def _one_back(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence - 1, "timestamp_us": robot.clock_us - 100_000}


def _1000_back(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence - 1000, "timestamp_us": robot.clock_us - 900_000}


@pytest.mark.parametrize(
    "stray", [_duplicate, _one_back, _1000_back], ids=["duplicate", "back 1", "back 1000"]
)
async def test_a_duplicate_or_reordered_state_is_dropped(
    stray: Callable[[FakeSdkRobot], dict[str, Any]],
) -> None:
    async with sdk_robot() as (session, robot, _):
        seen: list[int] = []

        async def read() -> None:
            async for frame in session.telemetry():
                seen.append(frame.sequence)

        reader = asyncio.create_task(read())
        await until(lambda: session.readers() == 1)
        await feed(session, robot)
        await feed(session, robot)
        last = robot.sequence, robot.clock_us
        guard = MotionGuard(session)
        await feed(session, robot, **stray(robot))
        assert session.state_watch.dropped == 1
        assert session.state_watch.restarts == 0
        guard.check()
        assert session.latest is not None and session.latest.sequence == last[0]
        robot.sequence, robot.clock_us = last
        await feed(session, robot)
        await until(lambda: len(seen) == 3)
        reader.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await reader
    first = FIRST_STATE_SEQUENCE
    assert seen == [first, first + 1, first + 2]


async def test_a_state_sequence_that_wraps_is_neither_a_restart_nor_dropped() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot, sequence=2**32 - 1)
        await feed(session, robot)  # 0
        await feed(session, robot)  # 1
        assert (session.state_watch.restarts, session.state_watch.dropped) == (0, 0)
        assert session.latest is not None and session.latest.sequence == 1


async def test_a_clock_back_by_exactly_1_s_is_not_a_restart() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await feed(session, robot, timestamp_us=robot.clock_us - 1_000_000)
        assert (session.state_watch.restarts, session.state_watch.dropped) == (0, 0)


# --------------------------------------------------------------------- frames
async def test_a_frame_carries_the_state_its_mode_and_protocol() -> None:
    async with sdk_robot() as (session, robot, _):
        pushed = robot.state(current_mode=vendor_common.CONTROL_MODE_FAULT_DAMP, error_flags=3)
        pushed.battery.soc_percent = 42.0
        pushed.active_alerts.add(id=2, severity=0, value=85)
        stats = session.telemetry_stats
        robot.link.robot.push_telemetry(pushed.SerializeToString())
        await until(lambda: stats.ok == 1)
        frame = session.latest
    assert frame is not None
    assert frame.mode is RobotMode.FAULT_DAMP and frame.mode.limp
    assert frame.protocol is WireProtocol.SDK
    assert isinstance(frame.state, io.RobotState)
    assert frame.state.SerializeToString(deterministic=True) == pushed.SerializeToString(
        deterministic=True
    )
    assert frame.state.battery.soc_percent == 42.0
    assert frame.message.fw_mode == 5
    assert frame.message.error_flags == 3 and frame.message.alert_count == 1
    assert frame.size == pushed.ByteSize()


async def test_fault_damp_during_a_motion_ends_it_as_limp() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot, current_mode=STAND)
        guard = MotionGuard(session)
        guard.check()
        await feed(session, robot, current_mode=vendor_common.CONTROL_MODE_FAULT_DAMP)
        with pytest.raises(RobotWentLimp):
            guard.check()


# ---------------------------------------------------------------------- a walk
async def test_a_restart_mid_walk_ends_it_with_robot_restarted_and_a_zero() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        feeding = asyncio.create_task(robot.keep_feeding())
        result, sends = MotionResult(), list[Sent]()
        task = asyncio.create_task(
            walk(
                session,
                codec.velocity(vx=0.3),
                rate_hz=20.0,
                duration_s=None,
                wait_s=TIMEOUT,
                on_send=sends.append,
                result=result,
            )
        )
        try:
            await until(lambda: len(sends) >= 3)
            robot.epoch = EPOCH + 1  # the feeder's next state is the new boot's
            with pytest.raises(RobotRestarted, match="robot restarted"):
                await asyncio.wait_for(task, TIMEOUT)
            assert result.final_sequence is not None
            await until(
                lambda: (
                    bool(robot.payloads) and robot.commands()[-1].sequence == result.final_sequence
                )
            )
        finally:
            feeding.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await feeding
    commands = robot.commands()
    last = commands[-1]
    assert (last.mode, last.command_control, last.WhichOneof("command_data")) == (
        MOVE,
        POLICY,
        "policy",
    )
    assert (last.policy.vx, last.policy.vy, last.policy.vyaw) == (0.0, 0.0, 0.0)
    assert "robot restarted" in result.reason
    assert sends[-1].final
    # No held velocity ever reached the new boot: only the zero carries its epoch.
    moving = [c for c in commands if c.policy.vx != 0.0]
    assert moving and all(c.firmware_epoch_id == EPOCH for c in moving)
    assert all(c.policy.vx == f32(0.3) for c in moving)


# ------------------------------------------------- version skew before a motion
async def test_a_walk_on_a_skewed_robot_sends_nothing_not_even_a_zero() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot, protocol_version=2)
        result = MotionResult()
        with pytest.raises(VersionSkew, match="protocol_version 2"):
            await walk(
                session,
                codec.velocity(vx=0.3),
                rate_hz=20.0,
                duration_s=1.0,
                wait_s=TIMEOUT,
                on_send=lambda sent: None,
                result=result,
            )
        await settle()
    assert robot.payloads == []
    assert result.final_sequence is None and result.commands == 0


async def test_a_skewed_robot_is_checked_before_a_motion_unless_allowed() -> None:
    async with sdk_robot() as (session, robot, _):
        session.check_commandable()  # no state yet: nothing to check
        await feed(session, robot, protocol_version=2)
        with pytest.raises(VersionSkew) as raised:
            session.check_commandable()
        assert raised.value.exit_code == 3
        session.allow_version_skew = True
        session.check_commandable()


async def test_teleop_on_a_skewed_robot_says_why_and_sends_nothing() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot, protocol_version=2)
        feeding = asyncio.create_task(robot.keep_feeding())
        teleop = Teleop(session)
        running = asyncio.create_task(teleop.run())
        try:
            teleop.press("w")
            await until(lambda: teleop.status.banner is not None)
        finally:
            running.cancel()
            feeding.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await running
            with contextlib.suppress(asyncio.CancelledError):
                await feeding
            await teleop.close()
        await settle()
    assert teleop.status.banner == "no motion: the robot speaks protocol_version 2, not 1"
    assert robot.payloads == []


class _Taps:
    """A session tap that keeps the sequence of every RobotState it was given."""

    def __init__(self) -> None:
        self.sequences: list[int] = []

    def on_telemetry(self, payload: bytes, received_us: int, message: object) -> None:
        assert isinstance(message, io.RobotState)
        self.sequences.append(message.sequence)

    def on_event(self, payload: bytes, received_us: int, message: object) -> None:
        raise AssertionError("the SDK protocol has no events")

    def on_command(self, payload: bytes, sent_us: int, message: object) -> None:
        pass


async def test_a_dropped_state_is_still_tapped_as_it_crossed_the_link() -> None:
    taps = _Taps()
    async with sdk_robot(taps=[taps]) as (session, robot, _):
        await feed(session, robot)
        await feed(session, robot, **_duplicate(robot))
        await feed(session, robot)
        assert session.state_watch.dropped == 1
    first = FIRST_STATE_SEQUENCE
    assert taps.sequences == [first, first, first + 1]  # a recording keeps the duplicate


# ------------------------------------------------------------- joint counts
@pytest.mark.parametrize(
    ("fields", "error"),
    [
        ({"joint_pos": [0.0] * 24}, "RobotState with 24 joint positions, expected 25"),
        ({"joint_pos": []}, "RobotState with 0 joint positions, expected 25"),
        ({"joint_pos": [0.0] * 26}, "RobotState with 26 joint positions, expected 25"),
        ({"joint_temp": [40.0] * 12}, "RobotState with 12 values in joint_temp, expected 25"),
        ({"joint_vel": [0.0] * 24}, "RobotState with 24 values in joint_vel, expected 25"),
    ],
    ids=["24 joints", "no joints", "26 joints", "12 temperatures", "24 velocities"],
)
async def test_a_state_with_a_wrong_joint_count_is_dropped_as_undecodable(
    fields: dict[str, Any], error: str
) -> None:
    taps = _Taps()
    async with sdk_robot(taps=[taps]) as (session, robot, _):
        await feed(session, robot)
        await feed(session, robot, **fields)
        stats = session.telemetry_stats
        assert (stats.ok, stats.malformed, stats.last_error) == (1, 1, error)
        assert session.latest is not None and session.latest.sequence == FIRST_STATE_SEQUENCE
        await feed(session, robot, joint_temp=[40.0] * 25, joint_vel=[0.0] * 25)
        assert session.latest.sequence == FIRST_STATE_SEQUENCE + 2
    # Not for the views nor the recording: it is not a state of this robot.
    assert taps.sequences == [FIRST_STATE_SEQUENCE, FIRST_STATE_SEQUENCE + 2]
