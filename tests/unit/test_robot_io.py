"""The SDK protocol's pure codec: RobotCommand shapes, sequence numbers, RobotState decoding.

Every command is read back with the maker's own `asimov.io.RobotCommand`, so
these tests check what a robot would see, not what our classes believe.
"""

from __future__ import annotations

import itertools
import struct
from collections.abc import Callable
from typing import Any

import pytest
import strategies
from asimov_protocol.v1 import asimov_command_pb2 as vendor_command
from asimov_protocol.v1 import asimov_common_pb2 as vendor_common
from google.protobuf.unknown_fields import UnknownFieldSet
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.codec import CommandError

T0_US = 1_700_000_000_000_000
EPOCH = 0xDEAD_BEEF_0000_0001
UINT32_MAX = 2**32 - 1


def encoder(first_sequence: int = 1, clock_us: int = T0_US) -> robot_io.RobotCommandEncoder:
    return robot_io.RobotCommandEncoder(lambda: clock_us, first_sequence)


def as_robot_sees_it(command: io.RobotCommand) -> vendor_command.RobotCommand:
    return vendor_command.RobotCommand.FromString(command.SerializeToString())


def f32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def top_level_field_numbers(payload: bytes) -> list[int]:
    """The field numbers of a serialised message, read off the wire format itself."""

    def varint(at: int) -> tuple[int, int]:
        value = shift = 0
        while True:
            byte = payload[at]
            value |= (byte & 0x7F) << shift
            at += 1
            if byte < 0x80:
                return value, at
            shift += 7

    numbers, at = [], 0
    while at < len(payload):
        key, at = varint(at)
        number, wire_type = key >> 3, key & 7
        numbers.append(number)
        if wire_type == 0:
            _, at = varint(at)
        elif wire_type == 1:
            at += 8
        elif wire_type == 2:
            length, at = varint(at)
            at += length
        elif wire_type == 5:
            at += 4
        else:
            raise AssertionError(f"unexpected wire type {wire_type}")
    assert at == len(payload)
    return numbers


POSE = [0.1 * (i % 5) for i in range(25)]
KP = [40.0] * 25
KD = [1.5] * 25


# ------------------------------------------------------------------ shapes
def test_velocity_is_move_policy_with_the_velocity() -> None:
    cmd = encoder().command(codec.velocity(0.3, -0.2, 0.5), EPOCH)
    seen = as_robot_sees_it(cmd)
    assert seen.mode == vendor_common.CONTROL_MODE_MOVE
    assert seen.command_control == vendor_common.COMMAND_CONTROL_POLICY
    assert seen.WhichOneof("command_data") == "policy"
    assert (seen.policy.vx, seen.policy.vy, seen.policy.vyaw) == (f32(0.3), f32(-0.2), f32(0.5))


def test_a_zero_velocity_still_carries_move_policy_and_the_arm() -> None:
    seen = as_robot_sees_it(encoder().command(codec.zero_velocity(), EPOCH))
    assert seen.mode == vendor_common.CONTROL_MODE_MOVE
    assert seen.WhichOneof("command_data") == "policy"


@pytest.mark.parametrize(
    ("name", "mode"),
    [("STAND", vendor_common.CONTROL_MODE_STAND), ("DAMP", vendor_common.CONTROL_MODE_DAMP)],
)
def test_stand_and_damp_are_the_mode_alone(name: codec.ModeName, mode: int) -> None:
    cmd = encoder().command(codec.mode(name), EPOCH)
    seen = as_robot_sees_it(cmd)
    assert seen.mode == mode
    assert seen.command_control == 0
    assert seen.WhichOneof("command_data") is None
    assert sorted(top_level_field_numbers(cmd.SerializeToString())) == sorted(
        # DAMP is 0, which proto3 leaves off the wire: an omitted mode *is* DAMP.
        ([1] if mode else []) + [6, 7, 8, 11]
    )


def test_a_trajectory_target_is_move_trajectory_with_all_trajectory() -> None:
    target = robot_io.trajectory_target(POSE, KP, KD)
    seen = as_robot_sees_it(encoder().command(target, EPOCH))
    assert seen.mode == vendor_common.CONTROL_MODE_MOVE
    assert seen.command_control == vendor_common.COMMAND_CONTROL_TRAJECTORY
    assert seen.WhichOneof("command_data") == "all_trajectory"
    assert list(seen.all_trajectory.positions) == [f32(p) for p in POSE]
    assert list(seen.all_trajectory.kp) == KP
    assert list(seen.all_trajectory.kd) == KD


def test_a_trajectory_target_without_gains_leaves_them_to_the_robot() -> None:
    seen = as_robot_sees_it(encoder().command(robot_io.trajectory_target(POSE), EPOCH))
    assert len(seen.all_trajectory.positions) == 25
    assert list(seen.all_trajectory.kp) == [] and list(seen.all_trajectory.kd) == []


@pytest.mark.parametrize(
    ("positions", "kp", "kd", "match"),
    [
        (POSE[:24], (), (), "exactly 25 positions"),
        ([*POSE[:24], float("nan")], (), (), r"positions\[24\] must be a finite"),
        (POSE, [600.0] * 25, (), r"kp\[0\]=600 is outside"),
        (POSE, (), [1.0] * 3, "kd needs 25 values or none"),
    ],
)
def test_a_trajectory_target_is_checked_like_a_joint_segment(
    positions: list[float], kp: list[float], kd: list[float], match: str
) -> None:
    with pytest.raises(CommandError, match=match):
        robot_io.trajectory_target(positions, kp, kd)


def test_a_bad_body_is_refused_and_uses_no_sequence_number() -> None:
    enc = encoder(first_sequence=41)
    bad: list[Any] = [
        pb.VelocityCommand(vx=3.0),
        pb.ModeCommand(mode=7),  # type: ignore[arg-type]
        io.AllTrajectory(positions=[0.0] * 3),
        codec.stored_trajectory("wave"),
        vendor_command.EolCommand(action=vendor_common.EOL_ZERO_ENCODER),
        vendor_command.VelocityCommand(vx=0.1),  # the maker's class is not a body either
    ]
    for body in bad:
        with pytest.raises(CommandError):
            enc.command(body, EPOCH)
    assert enc.next_sequence == 41
    assert enc.command(codec.mode("STAND"), EPOCH).sequence == 41


# ---------------------------------------------------- version, epoch, sequence
@pytest.mark.parametrize("epoch", [0, 1, EPOCH, 2**64 - 1])
def test_every_command_carries_protocol_version_1_and_the_given_epoch(epoch: int) -> None:
    enc = encoder()
    bodies: list[robot_io.Body] = [
        codec.velocity(0.2),
        codec.zero_velocity(),
        codec.mode("STAND"),
        codec.mode("DAMP"),
        robot_io.trajectory_target(POSE),
    ]
    for body in bodies:
        seen = as_robot_sees_it(enc.command(body, epoch))
        assert seen.protocol_version == robot_io.PROTOCOL_VERSION == 1
        assert seen.firmware_epoch_id == epoch
        assert seen.timestamp_us == T0_US


def test_sequence_counts_up_from_the_first() -> None:
    enc = encoder(first_sequence=7)
    assert [enc.command(codec.mode("STAND"), EPOCH).sequence for _ in range(3)] == [7, 8, 9]


def test_sequence_skips_zero_on_wrap() -> None:
    enc = encoder(first_sequence=UINT32_MAX)
    sequences = [enc.command(codec.velocity(0.1), EPOCH).sequence for _ in range(3)]
    assert sequences == [UINT32_MAX, 1, 2]
    assert [as_robot_sees_it(enc.command(codec.mode("DAMP"), EPOCH)).sequence] == [3]


@pytest.mark.parametrize("first", [0, 2**32])
def test_a_first_sequence_of_zero_mod_2_32_becomes_1(first: int) -> None:
    assert encoder(first_sequence=first).command(codec.mode("STAND"), EPOCH).sequence == 1


@pytest.mark.parametrize(
    "clock_us",
    [
        0,  # the clock's sequence would be 0
        2**32 * codec.SEQUENCE_TICK_US,  # ... and again once it wraps
        UINT32_MAX * codec.SEQUENCE_TICK_US,  # the last number before the wrap
        T0_US,
    ],
)
def test_clock_seeded_sequences_are_never_zero(clock_us: int) -> None:
    enc = robot_io.RobotCommandEncoder(lambda: clock_us, clock_seeded=True)
    sequences = [enc.command(codec.mode("STAND"), EPOCH).sequence for _ in range(4)]
    assert 0 not in sequences
    assert sequences[0] == codec.clock_sequence(clock_us)
    for before, after in itertools.pairwise(sequences):
        assert codec.serial_ahead(after, before)


def test_clock_seeded_sequences_follow_the_clock_forward() -> None:
    now = [T0_US]
    enc = robot_io.RobotCommandEncoder(lambda: now[0], clock_seeded=True)
    first = enc.command(codec.mode("STAND"), EPOCH).sequence
    assert enc.command(codec.mode("STAND"), EPOCH).sequence == first + 1
    now[0] += 60 * 1_000_000  # a minute later: the clock is ahead of the counter
    assert enc.command(codec.mode("STAND"), EPOCH).sequence == codec.clock_sequence(now[0])
    now[0] -= 120 * 1_000_000  # the wall clock stepped back: never a lower number
    later = enc.command(codec.mode("STAND"), EPOCH).sequence
    assert later == codec.clock_sequence(T0_US + 60 * 1_000_000) + 1


# ------------------------------------------------ any body the builders can make
def _floats(limit: float) -> st.SearchStrategy[float]:
    return st.floats(-limit, limit, allow_nan=False)


VELOCITIES = st.builds(
    codec.velocity, _floats(codec.VX_LIMIT), _floats(codec.VY_LIMIT), _floats(codec.VYAW_LIMIT)
)
MODES = st.sampled_from(["STAND", "DAMP"]).map(codec.mode)


def _gains(high: float) -> st.SearchStrategy[list[float]]:
    return st.one_of(st.just([]), st.lists(st.floats(0.0, high), min_size=25, max_size=25))


TARGETS = st.builds(
    robot_io.trajectory_target,
    st.lists(strategies.FINITE_FLOAT32, min_size=25, max_size=25),
    _gains(codec.KP_MAX),
    _gains(codec.KD_MAX),
)
BODIES: st.SearchStrategy[robot_io.Body] = st.one_of(VELOCITIES, MODES, TARGETS)


@given(st.lists(BODIES, min_size=1, max_size=5), strategies.UINT64, strategies.UINT32)
def test_no_body_the_builders_can_make_reaches_the_robot_as_eol(
    bodies: list[robot_io.Body], epoch: int, first: int
) -> None:
    enc = encoder(first_sequence=first)
    for body in bodies:
        cmd = enc.command(body, epoch)
        payload = cmd.SerializeToString()
        seen = vendor_command.RobotCommand.FromString(payload)
        assert seen.WhichOneof("command_data") != "eol"
        assert not seen.HasField("eol")
        assert robot_io.EOL_FIELD_NUMBER not in top_level_field_numbers(payload)
        assert not UnknownFieldSet(seen) and not UnknownFieldSet(cmd)
        # Whatever the body, the robot reads a shape it accepts.
        assert seen.protocol_version == 1 and seen.sequence != 0
        assert seen.firmware_epoch_id == epoch
        arm = seen.WhichOneof("command_data")
        if isinstance(body, pb.VelocityCommand):
            assert (seen.mode, seen.command_control, arm) == (2, 0, "policy")
        elif isinstance(body, pb.ModeCommand):
            assert (seen.command_control, arm) == (0, None)
        else:
            assert (seen.mode, seen.command_control, arm) == (2, 1, "all_trajectory")
        robot_io.check_robot_command(cmd)


@given(BODIES, strategies.UINT64)
def test_the_makers_parse_reads_the_values_we_built(body: robot_io.Body, epoch: int) -> None:
    cmd = encoder().command(body, epoch)
    seen = as_robot_sees_it(cmd)
    assert strategies.values_of(seen) == {**strategies.values_of(cmd), "eol": None}


# ------------------------------------------------------ check_robot_command
def _good_velocity() -> io.RobotCommand:
    return io.RobotCommand(
        mode=io.CONTROL_MODE_MOVE,
        command_control=io.COMMAND_CONTROL_POLICY,
        policy=io.VelocityCommand(vx=0.1),
        sequence=5,
        protocol_version=1,
    )


def _good_trajectory() -> io.RobotCommand:
    return io.RobotCommand(
        mode=io.CONTROL_MODE_MOVE,
        command_control=io.COMMAND_CONTROL_TRAJECTORY,
        all_trajectory=io.AllTrajectory(positions=POSE),
        sequence=5,
        protocol_version=1,
    )


def _good_mode(mode: int) -> io.RobotCommand:
    return io.RobotCommand(mode=mode, sequence=5, protocol_version=1)  # type: ignore[arg-type]


def _good_stand() -> io.RobotCommand:
    return _good_mode(io.CONTROL_MODE_STAND)


def _good_damp() -> io.RobotCommand:
    return _good_mode(io.CONTROL_MODE_DAMP)


@pytest.mark.parametrize(
    "good",
    [
        _good_velocity(),
        _good_trajectory(),
        _good_stand(),
        _good_damp(),
    ],
)
def test_check_robot_command_accepts_the_four_shapes(good: io.RobotCommand) -> None:
    robot_io.check_robot_command(good)


def _set(**fields: Any) -> Callable[[io.RobotCommand], None]:
    def apply(cmd: io.RobotCommand) -> None:
        for name, value in fields.items():
            setattr(cmd, name, value)

    return apply


def _copy_arm(name: str, value: Any) -> Callable[[io.RobotCommand], None]:
    def apply(cmd: io.RobotCommand) -> None:
        getattr(cmd, name).CopyFrom(value)

    return apply


def _clear_arm(cmd: io.RobotCommand) -> None:
    cmd.ClearField("policy")


def _oversize(cmd: io.RobotCommand) -> None:
    cmd.all_trajectory.positions.extend([0.5] * 4000)


WRONG: list[tuple[str, Callable[[], io.RobotCommand], Callable[[io.RobotCommand], None], str]] = [
    ("version 0", _good_velocity, _set(protocol_version=0), "protocol_version must be 1"),
    ("version 2", _good_stand, _set(protocol_version=2), "got 2"),
    ("sequence 0", _good_velocity, _set(sequence=0), "never be 0"),
    ("MOVE without an arm", _good_velocity, _clear_arm, "cannot carry nothing"),
    (
        "MOVE/POLICY with a trajectory",
        _good_velocity,
        _copy_arm("all_trajectory", io.AllTrajectory(positions=POSE)),
        "cannot carry all_trajectory",
    ),
    (
        "MOVE/TRAJECTORY with a velocity",
        _good_trajectory,
        _copy_arm("policy", io.VelocityCommand(vx=0.1)),
        "cannot carry policy",
    ),
    ("MOVE with control 7", _good_velocity, _set(command_control=7), "control 7"),
    (
        "STAND with a velocity",
        _good_stand,
        _copy_arm("policy", io.VelocityCommand()),
        "mode alone",
    ),
    (
        "DAMP with a trajectory",
        _good_damp,
        _copy_arm("all_trajectory", io.AllTrajectory()),
        "mode alone",
    ),
    ("STAND with control TRAJECTORY", _good_stand, _set(command_control=1), "mode alone"),
    ("FAULT_DAMP", _good_stand, _set(mode=io.CONTROL_MODE_FAULT_DAMP), "mode 5"),
    ("an unknown mode", _good_stand, _set(mode=3), "mode 3"),
    ("over the packet limit", _good_trajectory, _oversize, "packet limit"),
]


@pytest.mark.parametrize(
    ("base", "spoil", "match"), [w[1:] for w in WRONG], ids=[w[0] for w in WRONG]
)
def test_check_robot_command_refuses_each_wrong_shape(
    base: Callable[[], io.RobotCommand], spoil: Callable[[io.RobotCommand], None], match: str
) -> None:
    cmd = base()
    robot_io.check_robot_command(cmd)
    spoil(cmd)
    with pytest.raises(CommandError, match=match):
        robot_io.check_robot_command(cmd)
