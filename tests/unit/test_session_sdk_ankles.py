"""RobotSession's ankles for an SDK robot: motor-space targets go out as pitch/roll, and back.

The fake robot and its helpers are test_session_sdk's; commands are read with
the maker's RobotCommand.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as vendor_command
from hypothesis import given, settings
from hypothesis import strategies as st
from test_session_sdk import (
    ANKLE_INDICES,
    MOVE,
    TRAJECTORY,
    f32,
    feed,
    pose,
    received,
    sdk_robot,
    settle,
    trajectory,
)

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    DEFAULT_LIMITS,
    JOINT_NAMES,
    JointLimitError,
    ankle_motors,
    motor_space,
)
from asimov_cli.session import sdk
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire.codec import CommandError


# ------------------------------------------------------------------ the ankles
def _joint_floats(name: str) -> st.SearchStrategy[float]:
    limit = DEFAULT_LIMITS[name]
    assert limit is not None
    # As float32 (what the wire carries), which rounds within the limit checks' slack.
    return st.floats(limit.low, limit.high).map(f32)


@st.composite
def poses(draw: st.DrawFn) -> tuple[list[float], list[tuple[float, float]]]:
    """A motor-space pose inside every limit, and each ankle's (pitch, roll)."""
    positions = [
        0.0 if i in ANKLE_INDICES else draw(_joint_floats(name))
        for i, name in enumerate(JOINT_NAMES)
    ]
    angles = []
    for a, b in ANKLE_PAIRS:
        pitch = draw(st.floats(-0.35, 0.35))
        roll = draw(st.floats(-0.1, 0.1))
        positions[a], positions[b] = (f32(m) for m in ankle_motors(pitch, roll))
        angles.append((pitch, roll))
    return positions, angles


GAINS = st.one_of(
    st.just(None), st.lists(st.floats(0.0, 500.0, width=32), min_size=25, max_size=25)
)


async def _send_target(
    positions: list[float], kp: list[float] | None
) -> vendor_command.RobotCommand:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await session.send(trajectory(positions, kp=kp))
        [command] = await received(robot, 1)
    return command


@settings(max_examples=40)
@given(poses(), GAINS)
def test_a_motor_space_target_arrives_as_pitch_and_roll_and_converts_back(
    drawn: tuple[list[float], list[tuple[float, float]]], kp: list[float] | None
) -> None:
    positions, angles = drawn
    command = asyncio.run(_send_target(positions, kp))
    assert (command.mode, command.command_control) == (MOVE, TRAJECTORY)
    assert command.WhichOneof("command_data") == "all_trajectory"
    sent = list(command.all_trajectory.positions)
    for (a, b), (pitch, roll) in zip(ANKLE_PAIRS, angles, strict=True):
        motor_a, motor_b = positions[a], positions[b]
        assert math.isclose(sent[a], (motor_a - motor_b) / 4.04, abs_tol=1e-6)
        assert math.isclose(sent[b], -(motor_a + motor_b) / 1.6, abs_tol=1e-6)
        assert math.isclose(sent[a], pitch, abs_tol=1e-6)
        assert math.isclose(sent[b], roll, abs_tol=1e-6)
    for i in set(range(25)) - ANKLE_INDICES:
        assert sent[i] == positions[i]  # every other joint bit for bit
    back = motor_space(sent)
    assert all(math.isclose(x, y, abs_tol=2e-6) for x, y in zip(back, positions, strict=True))
    assert list(command.all_trajectory.kp) == (kp or [])  # gains pass through unchanged


@given(st.lists(st.floats(-0.35, 0.35), min_size=2, max_size=2))
def test_the_conversion_is_its_own_inverse(pitches: list[float]) -> None:
    firmware = [0.0] * 25
    for (a, b), pitch in zip(ANKLE_PAIRS, pitches, strict=True):
        firmware[a], firmware[b] = pitch, -pitch / 4
    again = sdk.to_firmware_positions(motor_space(firmware))
    assert all(math.isclose(x, y, abs_tol=1e-12) for x, y in zip(again, firmware, strict=True))


OUTSIDE = [
    ("L_Ankle", 4, 0.36, 0.0, "pitch"),
    ("L_Ankle", 4, -0.36, 0.0, "pitch"),
    ("R_Ankle", 10, 0.0, 0.11, "roll"),
    ("R_Ankle", 10, 0.0, -0.11, "roll"),
]


@pytest.mark.parametrize(("ankle", "index", "pitch", "roll", "axis"), OUTSIDE)
async def test_an_ankle_outside_its_pitch_or_roll_limit_is_refused_and_nothing_sent(
    ankle: str, index: int, pitch: float, roll: float, axis: str
) -> None:
    positions = [0.0] * 25
    positions[index], positions[index + 1] = ankle_motors(pitch, roll)
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        with pytest.raises(JointLimitError, match=rf"{ankle} {axis}="):
            await session.send(trajectory(positions))
        await settle()
        assert robot.payloads == []
    with pytest.raises(JointLimitError, match=rf"{ankle} {axis}="):
        sdk.to_firmware_positions(positions)


REFUSED: list[tuple[str, Callable[[], pb.TrajectoryRequest], str]] = [
    ("stored", lambda: codec.stored_trajectory("wave"), "no stored trajectories"),
    (
        "two segments",
        lambda: codec.full_trajectory([codec.joint_segment(pose())] * 2),
        "one PD target per message",
    ),
    ("upper only", lambda: codec.full_trajectory([codec.joint_segment(pose())], True), "upper"),
]


@pytest.mark.parametrize(("make", "match"), [r[1:] for r in REFUSED], ids=[r[0] for r in REFUSED])
@pytest.mark.parametrize("with_state", [True, False])
async def test_what_the_sdk_protocol_cannot_carry_is_refused_and_nothing_sent(
    make: Callable[[], pb.TrajectoryRequest], match: str, with_state: bool
) -> None:
    async with sdk_robot() as (session, robot, _):
        if with_state:
            await feed(session, robot)
        # Refused at once, before any wait for a state.
        with pytest.raises(CommandError, match=match):
            await session.send(make())
        await settle()
        assert robot.payloads == []
        assert len(session.sent) == 0
