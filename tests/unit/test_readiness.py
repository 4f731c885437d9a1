"""Readiness: the problems one frame shows, the verdict, and the status window's numbers."""

from __future__ import annotations

from asimov_cli.model.alerts import DAMP_LATCHED_FLAG, MOTOR_OVERTEMP, error_flag_for_alert
from asimov_cli.model.readiness import Problem, Verdict, assess, verdict_of
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.model.temperature import TempThresholds
from asimov_cli.stats.status_window import StatusWindow
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io
from asimov_cli.wire import robot_io_pb2 as io

T = TempThresholds()
UPRIGHT = [0.0, 0.0, -1.0]


def cloud(at: float = 0.0, **fields: object) -> TelemetryFrame:
    fields.setdefault("fw_mode", pb.FW_MODE_STAND)
    fields.setdefault("imu_gravity", UPRIGHT)
    fields.setdefault("joint_temp", [30.0] * 25)
    message = pb.EdgeTelemetry(**fields)  # type: ignore[arg-type]
    return TelemetryFrame(message, received_us=int(at * 1e6), received_mono=at)


def sdk(at: float = 0.0, **fields: object) -> TelemetryFrame:
    fields.setdefault("current_mode", io.CONTROL_MODE_STAND)
    fields.setdefault("projected_gravity", UPRIGHT)
    fields.setdefault("protocol_version", robot_io.PROTOCOL_VERSION)
    state = io.RobotState(**fields)  # type: ignore[arg-type]
    telemetry = robot_io.state_as_telemetry(state)
    return TelemetryFrame(telemetry, int(at * 1e6), at, state=state)


def codes(problems: list[Problem]) -> list[str]:
    return [p.code for p in problems]


def test_no_frame_is_no_state_and_not_ready() -> None:
    problems = assess(None, age_s=None, armed=None, thresholds=T)
    assert codes(problems) == ["no_state"] and problems[0].blocking
    assert verdict_of(problems) is Verdict.NOT_READY and Verdict.NOT_READY.exit_code == 3


def test_a_fresh_armed_standing_robot_is_ready() -> None:
    problems = assess(cloud(), age_s=0.1, armed=True, thresholds=T)
    assert problems == [] and verdict_of(problems) is Verdict.READY
    assert Verdict.READY.exit_code == 0


def test_state_older_than_half_a_second_is_stale_and_blocks() -> None:
    problems = assess(cloud(), age_s=0.6, armed=True, thresholds=T)
    assert codes(problems) == ["stale_state"] and problems[0].blocking
    assert assess(cloud(), age_s=0.5, armed=True, thresholds=T) == []


def test_fault_damp_is_faulted_and_faulted_wins_over_a_blocking_problem() -> None:
    frame = sdk(current_mode=io.CONTROL_MODE_FAULT_DAMP)
    problems = assess(frame, age_s=3.0, armed=False, thresholds=T)
    assert codes(problems) == ["stale_state", "faulted"]  # blocking first
    assert "robot mode FAULT_DAMP" in problems[1].message and not problems[1].blocking
    assert verdict_of(problems) is Verdict.FAULTED and Verdict.FAULTED.exit_code == 5


def test_latched_error_flags_name_the_alert_that_caused_them() -> None:
    flags = DAMP_LATCHED_FLAG | error_flag_for_alert(MOTOR_OVERTEMP)
    problems = assess(
        cloud(fw_mode=pb.FW_MODE_DAMP, error_flags=flags), age_s=0.1, armed=False, thresholds=T
    )
    assert codes(problems) == ["faulted"]
    assert problems[0].message.startswith("the firmware latched DAMP (MOTOR_OVERTEMP)")


def test_active_alerts_are_named_once() -> None:
    alert = pb.FirmwareAlert(id=17, severity=1, source_id=3)
    frame = cloud(active_alerts=[alert, alert])
    (problem,) = [p for p in assess(frame, age_s=0.1, armed=True, thresholds=T)]
    assert problem.code == "alerts" and problem.message.count(",") == 0


def test_not_armed_only_in_stand() -> None:
    assert codes(assess(cloud(), age_s=0.1, armed=False, thresholds=T)) == ["not_armed"]
    damp = cloud(fw_mode=pb.FW_MODE_DAMP)
    assert assess(damp, age_s=0.1, armed=False, thresholds=T) == []
    tilted = assess(cloud(imu_gravity=[0.0, 0.5, -0.8]), age_s=0.1, armed=False, thresholds=T)
    assert tilted[0].message.startswith("the robot is tilted 37° (gravity z -0.80)")


def test_a_low_battery_is_information() -> None:
    low = sdk(battery=io.BatteryState(soc_percent=12.0, voltage_v=44.0))
    (problem,) = assess(low, age_s=0.1, armed=True, thresholds=T)
    assert problem == Problem("battery_low", "the battery is at 12 % (under 20 %)", False)
    full = sdk(battery=io.BatteryState(soc_percent=80.0, voltage_v=50.0))
    assert assess(full, age_s=0.1, armed=True, thresholds=T) == []


def test_the_hottest_joint_is_judged_by_the_thresholds_and_bad_readings_ignored() -> None:
    temps = [30.0] * 25
    temps[3], temps[5] = 64.0, float("nan")
    frame = cloud(joint_temp=temps)
    (problem,) = assess(frame, age_s=0.1, armed=True, thresholds=T)
    assert problem.code == "hot_joint" and problem.message.startswith("L_Knee is at 64 °C")
    cooler = TempThresholds(warn_c=65.0)
    assert assess(frame, age_s=0.1, armed=True, thresholds=cooler) == []


def test_version_skew_is_information() -> None:
    frame = sdk(protocol_version=2)
    (problem,) = assess(frame, age_s=0.1, armed=True, thresholds=T)
    assert problem.code == "version_skew" and not problem.blocking
    allowed = assess(frame, age_s=0.1, armed=True, thresholds=T, allow_version_skew=True)
    assert "commands go anyway" in allowed[0].message


def test_the_window_measures_rate_loss_arming_and_the_edge_clock() -> None:
    window = StatusWindow(rate_window_s=1.0)
    for i in range(11):
        if i == 5:
            continue  # lost on the way
        at = i * 0.1
        frame = cloud(at, sequence=i + 1, timestamp_us=int(at * 1e6) + 2500)
        window.add(frame)
    report = window.report(frame, now=1.0, thresholds=T, protocol="cloud")
    numbers = report.as_json()
    assert numbers["verdict"] == "READY" and numbers["armed"] is True
    assert numbers["state_rate_hz"] == 9.0  # 9 intervals over 1.0 s (one frame lost)
    assert numbers["frames"] == 10 and numbers["frames_lost"] == 1
    assert numbers["clock_offset_ms"] == 2.5 and numbers["state_age_s"] == 0.0


def test_the_window_rate_falls_once_the_state_is_stale() -> None:
    window = StatusWindow(rate_window_s=2.0)
    for i in range(5):
        window.add(cloud(i * 0.1, sequence=i + 1))
    assert window.rate_hz(0.45) == 10.0
    assert window.rate_hz(1.4) < 4.0
    assert window.rate_hz(3.0) == 0.0


def test_a_link_error_is_not_connected_and_judges_no_frame() -> None:
    window = StatusWindow()
    frame = cloud(sequence=1)
    window.add(frame)
    report = window.report(frame, now=0.1, thresholds=T, link_error="gone\x1b[2J")
    assert [p.as_dict() for p in report.problems] == [
        {"code": "not_connected", "message": "gone\x1b[2J", "blocking": True}
    ]
    assert report.verdict is Verdict.NOT_READY and report.numbers["robot_mode"] is None
