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
from asimov_protocol.v1 import asimov_state_pb2 as vendor_state
from google.protobuf.unknown_fields import UnknownFieldSet
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model.modes import RobotMode, mode_from_control, mode_from_telemetry
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.codec import CommandError
from asimov_cli.wire.protocols import WireProtocol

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
    assert robot_io.is_zero_velocity(encoder().command(codec.zero_velocity(), EPOCH))
    assert not robot_io.is_zero_velocity(encoder().command(codec.velocity(vyaw=0.1), EPOCH))
    assert not robot_io.is_zero_velocity(encoder().command(codec.mode("STAND"), EPOCH))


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


# --------------------------------------------------------------- decode_state
def test_decode_state_reads_the_makers_bytes() -> None:
    stats = codec.DecodeStats()
    theirs = vendor_state.RobotState(sequence=9, current_mode=2, firmware_epoch_id=EPOCH)
    theirs.battery.soc_percent = 55.5
    state = robot_io.decode_state(theirs.SerializeToString(), stats)
    assert state is not None
    assert (state.sequence, state.current_mode, state.firmware_epoch_id) == (9, 2, EPOCH)
    assert state.battery.soc_percent == 55.5
    assert (stats.ok, stats.bad) == (1, 0)


def test_decode_state_counts_empty_and_malformed_and_goes_on() -> None:
    stats = codec.DecodeStats()
    assert robot_io.decode_state(b"", stats) is None
    assert (stats.empty, stats.malformed) == (1, 0)
    assert stats.last_error == "empty RobotState payload"
    for junk in (b"\x08", b"\xff", b"\x0a\x05ab"):
        assert robot_io.decode_state(junk, stats) is None
    assert (stats.empty, stats.malformed, stats.bad, stats.ok) == (1, 3, 4, 0)
    assert stats.last_error.startswith("malformed RobotState (4 bytes)")
    good = vendor_state.RobotState(sequence=1).SerializeToString()
    assert robot_io.decode_state(good, stats) is not None
    assert stats.ok == 1


@given(strategies.serialized(vendor_state.RobotState))
def test_decode_state_never_raises_on_any_makers_frame(payload: bytes) -> None:
    stats = codec.DecodeStats()
    assert robot_io.decode_state(payload, stats) is not None
    assert (stats.ok, stats.bad) == (1, 0)


@given(st.binary(max_size=200))
def test_decode_state_never_raises_on_junk(payload: bytes) -> None:
    stats = codec.DecodeStats()
    state = robot_io.decode_state(payload, stats)
    assert (state is None) == (stats.bad == 1)
    assert stats.ok + stats.bad == 1


def test_decode_robot_command_is_none_for_what_it_cannot_read() -> None:
    assert robot_io.decode_robot_command(b"") is None
    assert robot_io.decode_robot_command(b"\x08") is None
    cmd = robot_io.decode_robot_command(
        encoder().command(codec.velocity(0.2), EPOCH).SerializeToString()
    )
    assert cmd is not None and cmd.WhichOneof("command_data") == "policy"


# ------------------------------------------------------------ state_as_telemetry
# RobotState fields state_as_telemetry maps, and the EdgeTelemetry field each fills.
MAPPED = {
    "timestamp_us": ("timestamp_us", "fw_timestamp_us"),
    "sequence": ("sequence",),
    "current_mode": ("fw_mode",),
    "joint_pos": ("joint_pos",),
    "joint_vel": ("joint_vel",),
    "joint_current": ("joint_current",),
    "joint_temp": ("joint_temp",),
    "base_quat": ("imu_quat",),
    "base_ang_vel": ("imu_gyro",),
    "projected_gravity": ("imu_gravity",),
    "error_flags": ("error_flags",),
    "active_alerts": ("active_alerts", "alert_count"),
    "last_cmd_sequence": ("applied_cmd",),
}
# What has no place in EdgeTelemetry and stays on the RobotState (frame.state).
KEPT_ON_STATE = {
    "policy_timing",
    "onnx_metrics",
    "can_health",
    "protocol_version",
    "eol_mode",
    "eol_status",
    "eol_complete",
    "battery",
    "firmware_epoch_id",
}
# What EdgeTelemetry has that RobotState does not carry.
NOT_IN_STATE = {"fw_age_ms", "last_video_timestamp_us", "last_audio_timestamp_us"}


def test_every_field_is_mapped_or_deliberately_kept() -> None:
    state_fields = set(io.RobotState.DESCRIPTOR.fields_by_name)
    assert state_fields == set(MAPPED) | KEPT_ON_STATE
    filled = {name for names in MAPPED.values() for name in names}
    assert set(pb.EdgeTelemetry.DESCRIPTOR.fields_by_name) == filled | NOT_IN_STATE


@given(strategies.values(vendor_state.RobotState.DESCRIPTOR))
def test_state_as_telemetry_maps_every_field(fields: dict[str, Any]) -> None:
    theirs = strategies.build(vendor_state.RobotState, fields)
    # An all-default state is zero bytes, which decode_state counts as empty.
    state = io.RobotState.FromString(theirs.SerializeToString())
    got = strategies.values_of(robot_io.state_as_telemetry(state))
    want = strategies.values_of(theirs)
    assert got["timestamp_us"] == got["fw_timestamp_us"] == want["timestamp_us"]
    assert got["sequence"] == want["sequence"]
    assert got["fw_mode"] == want["current_mode"]
    for ours, theirs_name in (
        ("joint_pos", "joint_pos"),
        ("joint_vel", "joint_vel"),
        ("joint_current", "joint_current"),
        ("joint_temp", "joint_temp"),
        ("imu_quat", "base_quat"),
        ("imu_gyro", "base_ang_vel"),
        ("imu_gravity", "projected_gravity"),
        ("error_flags", "error_flags"),
        ("active_alerts", "active_alerts"),
    ):
        assert got[ours] == want[theirs_name], ours
    assert got["alert_count"] == len(want["active_alerts"])
    if want["last_cmd_sequence"]:
        assert got["applied_cmd"] == {
            "seq": want["last_cmd_sequence"],
            "recv_us": 0,
            "proc_us": 0,
            "age_us": 0,
        }
    else:
        assert got["applied_cmd"] is None
    assert all(got[name] == 0 for name in NOT_IN_STATE)


def test_the_alert_fields_have_the_same_names_on_both_sides() -> None:
    assert [f.name for f in io.Alert.DESCRIPTOR.fields] == [
        f.name for f in pb.FirmwareAlert.DESCRIPTOR.fields
    ]


def test_base_quat_is_imu_quat_in_order_w_x_y_z() -> None:
    state = io.RobotState(base_quat=[1.0, 0.0, 0.25, -0.5], base_ang_vel=[1, 2, 3])
    state.projected_gravity.extend([0.0, 0.0, -1.0])
    telemetry = robot_io.state_as_telemetry(state)
    assert list(telemetry.imu_quat) == [1.0, 0.0, 0.25, -0.5]
    assert list(telemetry.imu_gyro) == [1.0, 2.0, 3.0]
    assert list(telemetry.imu_gravity) == [0.0, 0.0, -1.0]


@pytest.mark.parametrize(
    ("current_mode", "mode"),
    [
        (io.CONTROL_MODE_DAMP, RobotMode.DAMP),
        (io.CONTROL_MODE_STAND, RobotMode.STAND),
        (io.CONTROL_MODE_MOVE, RobotMode.MOVE),
        (io.CONTROL_MODE_FAULT_DAMP, RobotMode.FAULT_DAMP),
        (3, RobotMode.UNKNOWN),
    ],
)
def test_modes_read_by_name_and_fault_damp_stays_5(current_mode: int, mode: RobotMode) -> None:
    state = io.RobotState(current_mode=current_mode)  # type: ignore[arg-type]
    telemetry = robot_io.state_as_telemetry(state)
    assert telemetry.fw_mode == current_mode
    assert mode_from_control(current_mode) is mode
    frame = TelemetryFrame(telemetry, T0_US, 0.0, 0, state)
    assert frame.mode is mode
    assert frame.protocol is WireProtocol.SDK
    assert frame.mode.limp == (mode in (RobotMode.DAMP, RobotMode.FAULT_DAMP))


def test_fault_damp_is_not_a_firmware_mode_of_the_cloud_protocol() -> None:
    # 5 means nothing to FirmwareMode: only the RobotState on the frame names it.
    assert mode_from_telemetry(5) is RobotMode.UNKNOWN
    telemetry = robot_io.state_as_telemetry(io.RobotState(current_mode=5))
    assert TelemetryFrame(telemetry, T0_US, 0.0).mode is RobotMode.UNKNOWN
    assert RobotMode.FAULT_DAMP.limp and RobotMode.DAMP.limp
    assert not RobotMode.STAND.limp and not RobotMode.MOVE.limp


@pytest.mark.parametrize("last", [1, 77, UINT32_MAX])
def test_last_cmd_sequence_becomes_applied_cmd_seq(last: int) -> None:
    telemetry = robot_io.state_as_telemetry(io.RobotState(last_cmd_sequence=last))
    assert telemetry.HasField("applied_cmd")
    assert telemetry.applied_cmd.seq == last


def test_no_last_cmd_sequence_is_no_applied_cmd() -> None:
    telemetry = robot_io.state_as_telemetry(io.RobotState(sequence=3))
    assert not telemetry.HasField("applied_cmd")
