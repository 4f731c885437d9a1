"""Active alerts of a frame and the changes between frames, from hand-made telemetry."""

from __future__ import annotations

from asimov_cli.model.active_alerts import AlertTracker, active_alerts, active_for_us, any_critical
from asimov_cli.model.alerts import (
    DAMP_LATCHED_FLAG,
    FALL_DETECTED,
    MOTOR_OVERTEMP,
    MOTOR_TEMP_HIGH,
    Severity,
    alert_joint,
    alert_source,
    catalog,
    error_flag_for_alert,
)
from asimov_cli.wire import edge_cloud_pb2 as pb

BMS_LOW_SOC = 27
FW_NOW = 50_000_000


def alert(
    alert_id: int, severity: int, source: int = 0, first: int = 40_000_000
) -> pb.FirmwareAlert:
    return pb.FirmwareAlert(
        id=alert_id, severity=severity, value=82, threshold=80, first_set_us=first, source_id=source
    )


def telemetry(
    sequence: int, *alerts: pb.FirmwareAlert, flags: int = 0, fw: int = FW_NOW
) -> pb.EdgeTelemetry:
    return pb.EdgeTelemetry(
        sequence=sequence, fw_timestamp_us=fw, active_alerts=alerts, error_flags=flags
    )


def test_joint_and_source_names() -> None:
    assert alert_joint(MOTOR_OVERTEMP, 3) == "L_Knee"
    assert alert_joint(MOTOR_TEMP_HIGH, 24) == "Neck_Pitch"
    assert alert_joint(11, 0) == "L_Hip_Pitch"  # JOINT_OUT_OF_RANGE
    assert alert_joint(MOTOR_OVERTEMP, 25) is None  # not a motor index
    assert alert_joint(FALL_DETECTED, 3) is None
    assert alert_source(FALL_DETECTED, 3) == "src 3"
    assert alert_source(999, 1) == "src 1"
    assert alert_source(MOTOR_OVERTEMP, 99) == "src 99"


def test_critical_first_with_catalog_names_and_durations() -> None:
    message = telemetry(
        1,
        alert(BMS_LOW_SOC, 1),
        alert(MOTOR_TEMP_HIGH, 1, source=3),
        alert(MOTOR_OVERTEMP, 0, source=3, first=49_000_000),
        alert(40, 2),
        alert(FALL_DETECTED, 0),
    )
    alerts = active_alerts(message)
    assert [(a.name, a.level) for a in alerts] == [
        ("MOTOR_OVERTEMP", Severity.CRITICAL),
        ("FALL_DETECTED", Severity.CRITICAL),
        ("MOTOR_TEMP_HIGH", Severity.WARNING),
        ("BMS_LOW_SOC", Severity.WARNING),
        ("IMU_RATE_DROP", Severity.INFO),
    ]
    overtemp = alerts[0]
    assert (overtemp.joint, overtemp.source, overtemp.active_us) == ("L_Knee", "L_Knee", 1_000_000)
    assert alerts[1].source == "src 0"
    assert overtemp.to_dict() == {
        "id": 2,
        "name": "MOTOR_OVERTEMP",
        "severity": 0,
        "severity_name": "CRITICAL",
        "catalog_severity": "CRITICAL",
        "critical": True,
        "source_id": 3,
        "joint": "L_Knee",
        "value": 82,
        "threshold": 80,
        "first_set_us": 49_000_000,
        "active_us": 1_000_000,
        "description": "A motor became too hot.",
    }
    assert any_critical(alerts)
    assert not any_critical(alerts[2:])


def test_unknown_severity_falls_back_to_the_catalog_class_and_unknown_ids_are_kept() -> None:
    alerts = active_alerts(telemetry(1, alert(MOTOR_OVERTEMP, 7), alert(999, 9, source=4)))
    first, second = alerts
    assert (first.name, first.severity, first.level, first.critical) == (
        "MOTOR_OVERTEMP",
        7,
        Severity.CRITICAL,
        True,
    )
    assert first.to_dict()["severity_name"] is None
    assert (second.name, second.level, second.source) == ("ALERT_999", Severity.INFO, "src 4")
    # The robot's own word wins over the catalog class when it is a known severity.
    (demoted,) = active_alerts(telemetry(1, alert(MOTOR_OVERTEMP, 1)))
    assert demoted.level is Severity.WARNING and not demoted.critical


def test_a_first_set_in_the_future_or_unset_is_unknown() -> None:
    assert active_for_us(FW_NOW, FW_NOW + 1) is None
    assert active_for_us(FW_NOW, 0) is None
    assert active_for_us(FW_NOW, FW_NOW) == 0
    (future,) = active_alerts(telemetry(1, alert(MOTOR_OVERTEMP, 0, first=2**64 - 1)))
    assert future.active_us is None


def test_tracker_reports_active_raised_cleared_and_error_flags() -> None:
    tracker = AlertTracker()
    assert tracker.update(telemetry(1)) == []
    overtemp = alert(MOTOR_OVERTEMP, 0, source=3, first=FW_NOW)
    flags = DAMP_LATCHED_FLAG | error_flag_for_alert(MOTOR_OVERTEMP)
    raised = tracker.update(telemetry(2, overtemp, flags=flags, fw=FW_NOW + 100_000))
    assert [(c.kind, c.alert.name if c.alert else None) for c in raised] == [
        ("raised", "MOTOR_OVERTEMP"),
        ("error_flags", None),
    ]
    faults = raised[1].faults
    assert faults is not None and faults.damp_latched and faults.faults == ("MOTOR_OVERTEMP",)
    assert tracker.critical
    assert tracker.update(telemetry(3, overtemp, flags=flags)) == []  # nothing changed
    cleared = tracker.update(telemetry(4, flags=flags, fw=FW_NOW + 5_000_000))
    assert [(c.kind, c.alert.active_us if c.alert else None) for c in cleared] == [
        ("cleared", 5_000_000)
    ]
    assert not tracker.critical


def test_tracker_first_frame_is_active_and_a_reset_alert_is_cleared_then_raised() -> None:
    tracker = AlertTracker()
    first = tracker.update(telemetry(1, alert(MOTOR_TEMP_HIGH, 1, first=1), flags=1))
    assert [c.kind for c in first] == ["active", "error_flags"]
    again = tracker.update(telemetry(2, alert(MOTOR_TEMP_HIGH, 1, first=2), flags=1))
    assert [c.kind for c in again] == ["cleared", "raised"]


def test_tracker_skips_old_frames_but_follows_a_restart() -> None:
    tracker = AlertTracker()
    tracker.update(telemetry(5000, alert(FALL_DETECTED, 0)))
    assert tracker.update(telemetry(4999)) == []  # reordered: older than the last one
    assert tracker.update(telemetry(5000)) == []  # a repeat
    restarted = tracker.update(telemetry(1))  # fell back by more than 1000: a restart
    assert [c.kind for c in restarted] == ["cleared"]


def test_catalog_lists_every_id_of_the_makers_catalog() -> None:
    entries = catalog()
    assert [entry.id for entry in entries] == list(range(48))
    assert entries[MOTOR_OVERTEMP].name == "MOTOR_OVERTEMP"
    assert entries[MOTOR_OVERTEMP].severity is Severity.CRITICAL
    assert entries[BMS_LOW_SOC].severity is Severity.WARNING
    assert all(entry.known and entry.description for entry in entries)
