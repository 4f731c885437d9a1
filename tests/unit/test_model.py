"""The robot model: joint table and limits, modes by name, alerts, link freshness."""

from __future__ import annotations

import math

import asimov_protocol
import pytest
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model import alerts, joints, modes, state
from asimov_cli.model.modes import RobotMode
from asimov_cli.wire import edge_cloud_pb2 as pb

FIRMWARE_ORDER = (
    "L_Hip_Pitch", "L_Hip_Roll", "L_Hip_Yaw", "L_Knee", "L_Ankle_A", "L_Ankle_B",
    "R_Hip_Pitch", "R_Hip_Roll", "R_Hip_Yaw", "R_Knee", "R_Ankle_A", "R_Ankle_B",
    "L_Shoulder_Pitch", "L_Shoulder_Roll", "L_Shoulder_Yaw", "L_Elbow", "L_Wrist_Yaw",
    "R_Shoulder_Pitch", "R_Shoulder_Roll", "R_Shoulder_Yaw", "R_Elbow", "R_Wrist_Yaw",
    "Waist_Yaw", "Neck_Yaw", "Neck_Pitch",
)  # fmt: skip


# -------------------------------------------------------------------- joints


def test_joints_are_the_25_in_firmware_order() -> None:
    assert FIRMWARE_ORDER == joints.JOINT_NAMES
    assert joints.JOINT_COUNT == 25
    assert joints.JOINT_INDEX["R_Knee"] == 9 and joints.JOINT_INDEX["Neck_Pitch"] == 24
    assert tuple(range(12)) == joints.LEG_JOINTS
    assert tuple(range(12, 25)) == joints.UPPER_BODY_JOINTS


def test_published_limits_for_every_joint() -> None:
    limits = joints.DEFAULT_LIMITS
    assert limits["L_Hip_Pitch"] == joints.JointLimit(-2.0944, 1.0)
    assert limits["R_Hip_Pitch"] == joints.JointLimit(-1.0, 2.0944)
    assert limits["L_Knee"] == joints.JointLimit(0.0, 1.5)
    assert limits["R_Knee"] == joints.JointLimit(-1.5, 0.0)
    assert limits["R_Elbow"] == joints.JointLimit(-2.4435, 0.0)
    assert limits["Neck_Pitch"] == joints.JointLimit(-0.7854, 0.7854)
    assert all(limits[name] is not None for name in FIRMWARE_ORDER)
    assert set(limits) == set(FIRMWARE_ORDER)


def test_positions_inside_the_limits_pass_and_boundaries_are_inside() -> None:
    positions = [0.0] * 25
    positions[joints.JOINT_INDEX["L_Hip_Pitch"]] = -2.0944
    positions[joints.JOINT_INDEX["R_Hip_Pitch"]] = 2.0944
    positions[joints.JOINT_INDEX["Neck_Yaw"]] = 1.5708
    joints.check_positions(positions)


@pytest.mark.parametrize(
    ("name", "value"),
    [("L_Knee", -0.01), ("R_Knee", 0.2), ("L_Ankle_A", 0.8), ("R_Hip_Roll", -0.8)],
)
def test_a_position_outside_its_limit_names_the_joint(name: str, value: float) -> None:
    positions = [0.0] * 25
    positions[joints.JOINT_INDEX[name]] = value
    with pytest.raises(joints.JointLimitError, match=rf"^{name}=.* is outside its limit"):
        joints.check_positions(positions)


def test_user_limits_override_and_are_checked() -> None:
    table = joints.merged_limits({"Neck_Yaw": (-1.0, 1.0), "L_Knee": (0.0, 2.0)})
    positions = [0.0] * 25
    positions[joints.JOINT_INDEX["L_Knee"]] = 1.9
    joints.check_positions(positions, table)
    positions[joints.JOINT_INDEX["Neck_Yaw"]] = 1.2
    with pytest.raises(joints.JointLimitError, match="Neck_Yaw"):
        joints.check_positions(positions, table)
    # The default table is untouched.
    assert joints.DEFAULT_LIMITS["Neck_Yaw"] == joints.JointLimit(-1.5708, 1.5708)


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"Tail": (0.0, 1.0)}, "unknown joint 'Tail'"),
        ({"Neck_Yaw": (1.0, -1.0)}, "low <= high"),
        ({"Neck_Yaw": (-math.inf, 1.0)}, "finite"),
        ({"Neck_Yaw": (math.nan, 1.0)}, "finite"),
    ],
)
def test_bad_user_limits_are_refused(overrides: dict[str, tuple[float, float]], match: str) -> None:
    with pytest.raises(joints.JointLimitError, match=match):
        joints.merged_limits(overrides)


@given(st.floats(allow_nan=False), st.floats(allow_nan=False), st.floats(allow_nan=False))
def test_joint_limit_contains_is_the_closed_interval(low: float, high: float, x: float) -> None:
    # Closed, widened by 1e-6 so a float32-rounded target at the limit passes.
    slack = 1e-6
    assert joints.JointLimit(low, high).contains(x) == (low - slack <= x <= high + slack)


# --------------------------------------------------------------------- modes


@pytest.mark.parametrize(
    ("text", "mode"),
    [("stand", RobotMode.STAND), (" DAMP ", RobotMode.DAMP), ("Move", RobotMode.MOVE)],
)
def test_parse_mode_reads_user_text(text: str, mode: RobotMode) -> None:
    assert modes.parse_mode(text) is mode


@pytest.mark.parametrize("text", ["unknown", "", "walk", "1", "FW_MODE_DAMP"])
def test_parse_mode_refuses_anything_else(text: str) -> None:
    with pytest.raises(ValueError, match="expected DAMP, STAND or MOVE"):
        modes.parse_mode(text)


def test_every_firmware_mode_has_a_name() -> None:
    for value in pb.FirmwareMode.DESCRIPTOR.values:
        assert modes.mode_from_telemetry(value.number).name == value.name.removeprefix("FW_MODE_")
    for value in pb.Mode.DESCRIPTOR.values:
        assert modes.mode_from_command(value.number).name == value.name.removeprefix("MODE_")


# -------------------------------------------------------------------- alerts


def test_known_alerts_come_from_the_makers_catalog() -> None:
    info = alerts.describe_alert(alerts.MOTOR_OVERTEMP)
    assert (info.id, info.name, info.known) == (2, "MOTOR_OVERTEMP", True)
    assert info.description == asimov_protocol.get_alert_definition(asimov_protocol.AlertId(2))
    assert alerts.describe_alert(17).name == "MOTOR_TEMP_HIGH"
    assert alerts.FALL_DETECTED == 7


@pytest.mark.parametrize("alert_id", [48, 99, 4096, 2**32 - 1])
def test_unknown_alert_ids_are_shown_by_number(alert_id: int) -> None:
    info = alerts.describe_alert(alert_id)
    assert (info.name, info.known) == (f"ALERT_{alert_id}", False)
    assert info.description


def test_severities() -> None:
    assert alerts.catalog_severity(0) is alerts.Severity.CRITICAL
    assert alerts.catalog_severity(15) is alerts.Severity.CRITICAL
    assert alerts.catalog_severity(16) is alerts.Severity.WARNING
    assert alerts.catalog_severity(31) is alerts.Severity.WARNING
    assert alerts.catalog_severity(32) is alerts.Severity.INFO
    for member in asimov_protocol.AlertSeverity:
        assert alerts.Severity(int(member)).name == member.name
    assert alerts.describe_alert(alerts.MOTOR_OVERTEMP).severity is alerts.Severity.CRITICAL
    assert alerts.describe_alert(alerts.MOTOR_TEMP_HIGH).severity is alerts.Severity.WARNING
    assert alerts.describe_alert(99).severity is alerts.Severity.INFO


def test_the_severity_ranges_agree_with_every_id_in_the_makers_catalog() -> None:
    catalog = asimov_protocol.alerts.ALERT_CATALOG_DATA  # the maker's data, not its public API
    assert len(catalog) == asimov_protocol.ALERT_COUNT
    for entry in catalog:
        assert alerts.catalog_severity(entry["alert_id"]) == entry["severity_value"], entry


def test_error_flags_decode_the_damp_latch_and_critical_alerts() -> None:
    word = alerts.DAMP_LATCHED_FLAG | alerts.error_flag_for_alert(alerts.MOTOR_OVERTEMP)
    summary = alerts.describe_error_flags(word)
    assert summary == alerts.FaultSummary(word, True, ("MOTOR_OVERTEMP",))
    assert alerts.describe_error_flags(0) == alerts.FaultSummary(0, False, ())
    fall = alerts.describe_error_flags(alerts.error_flag_for_alert(alerts.FALL_DETECTED))
    assert (fall.damp_latched, fall.faults) == (False, ("FALL_DETECTED",))


@given(st.integers(0, 2**32 - 1))
def test_error_flags_agree_with_the_makers_report(word: int) -> None:
    summary = alerts.describe_error_flags(word)
    report = asimov_protocol.get_error_report(word)
    assert summary.damp_latched == bool(word & 1) == report.latched
    assert len(summary.faults) == len(report.faults)
    assert all(
        f.startswith("BIT_") or f in asimov_protocol.AlertId.__members__ for f in summary.faults
    )


# --------------------------------------------------------------------- state


@pytest.mark.parametrize(
    ("age", "health"),
    [
        (0.0, state.LinkHealth.FRESH),
        (0.5, state.LinkHealth.FRESH),
        (0.51, state.LinkHealth.STALE),
        (2.0, state.LinkHealth.STALE),
        (2.01, state.LinkHealth.LOST),
        (3600.0, state.LinkHealth.LOST),
    ],
)
def test_link_health_follows_the_vendor_thresholds(age: float, health: state.LinkHealth) -> None:
    assert state.link_health(100.0, 100.0 + age) is health


def test_link_health_waits_for_the_first_frame_and_takes_custom_thresholds() -> None:
    assert state.link_health(None, 5.0) is state.LinkHealth.WAITING
    assert state.link_health(0.0, 0.3, stale_after=0.2, lost_after=1.0) is state.LinkHealth.STALE
    assert state.link_health(0.0, 1.5, stale_after=0.2, lost_after=1.0) is state.LinkHealth.LOST


def test_frames_expose_mode_sequence_temperatures_and_event_kind() -> None:
    msg = pb.EdgeTelemetry(fw_mode=pb.FW_MODE_DAMP, sequence=12, joint_temp=[40.5] * 25)
    frame = state.TelemetryFrame(msg, received_us=1, received_mono=2.0)
    assert (frame.mode, frame.sequence) == (RobotMode.DAMP, 12)
    assert frame.joint_temp_c == [40.5] * 25
    assert state.EventFrame(pb.EdgeEvent(error=pb.EdgeError()), 1).kind == "error"
    assert state.EventFrame(pb.EdgeEvent(), 1).kind == ""
