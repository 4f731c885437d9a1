"""The SDK protocol's state side: decode_state's counts and state_as_telemetry's mapping."""

from __future__ import annotations

from typing import Any

import pytest
import strategies
from asimov_protocol.v1 import asimov_state_pb2 as vendor_state
from hypothesis import given
from hypothesis import strategies as st
from test_robot_io import encoder

from asimov_cli.model.modes import RobotMode, mode_from_control, mode_from_telemetry
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol

T0_US = 1_700_000_000_000_000
EPOCH = 0xDEAD_BEEF_0000_0001
UINT32_MAX = 2**32 - 1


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


# ------------------------------------------------------------------ battery_of
def test_a_battery_absent_or_all_zero_is_not_reported() -> None:
    assert robot_io.battery_of(io.RobotState()) is None
    zero = io.RobotState()
    zero.battery.SetInParent()  # present, every field 0: no BMS fitted
    assert robot_io.battery_of(zero) is None
    for field in ("voltage_v", "current_a", "soc_percent", "max_cell_temp_c", "protection_flags"):
        state = io.RobotState()
        setattr(state.battery, field, 1)
        battery = robot_io.battery_of(state)
        assert battery is not None and getattr(battery, field) == 1
