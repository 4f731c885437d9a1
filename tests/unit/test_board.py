"""Board: the dashboard's state folded from hand-made and simulated frames."""

from __future__ import annotations

import math

import pytest
import strategies
from frames import WALL_US, frame
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model.alerts import MOTOR_OVERTEMP, MOTOR_TEMP_HIGH
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import EventFrame, LinkHealth, TelemetryFrame
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.sim.body import Body
from asimov_cli.tui.board import MAX_CLEARED_ALERTS, Board, TeleopView
from asimov_cli.wire import edge_cloud_pb2 as pb


def stream(board: Board, hz: float, seconds: float, start_s: float = 0.0, **fields: object) -> int:
    """Feed `board` frames at `hz` for `seconds`; the number fed."""
    count = round(hz * seconds)
    for index in range(count):
        board.add_telemetry(frame(index + 1, start_s + index / hz, **fields))
    return count


def alert(alert_id: int, source: int = 9, first_set_us: int = 41_000_000) -> pb.FirmwareAlert:
    severity = 0 if alert_id < 16 else 1
    return pb.FirmwareAlert(
        id=alert_id, severity=severity, value=85, threshold=80, first_set_us=first_set_us,
        source_id=source,
    )  # fmt: skip


# ----------------------------------------------------------------- history
@pytest.mark.parametrize("hz", [10.0, 200.0])
def test_history_is_sampled_at_history_hz_whatever_the_stream_rate(hz: float) -> None:
    board = Board(history_hz=2.0)
    stream(board, hz, 10.0)
    assert board.temp_history.samples in (20, 21)
    assert len(board.temp_history.rings) == 25


def test_history_is_bounded_by_history_s() -> None:
    board = Board(history_s=5.0, history_hz=2.0)
    stream(board, 200.0, 60.0)
    assert board.temp_history.capacity == 10
    assert all(len(ring) == 10 for ring in board.temp_history.rings)
    assert len(board.link._intervals) <= 256  # the link ring is bounded too


def test_history_records_the_temperatures() -> None:
    board = Board(history_hz=1.0)
    for second in range(5):
        temps = [35.0] * 25
        temps[9] = 60.0 + second
        board.add_telemetry(frame(second + 1, float(second), joint_temp=temps))
    assert list(board.temp_history.rings[9]) == [60.0, 61.0, 62.0, 63.0, 64.0]
    assert list(board.temp_history.rings[0]) == [35.0] * 5


def test_wrong_length_arrays_are_missing_not_a_crash() -> None:
    board = Board(history_hz=1.0)
    board.add_telemetry(frame(1, 0.0, joint_pos=[0.1] * 24, joint_temp=[40.0] * 26))
    joints = board.joints
    assert joints.pos is None and joints.temp is None
    assert joints.vel == (0.0,) * 25 and joints.current == (0.0,) * 25
    assert math.isnan(board.temp_history.rings[0][0])  # a gap, kept in step


def test_nan_temperatures_are_kept_for_the_panel_to_flag() -> None:
    board = Board()
    temps = [35.0] * 25
    temps[3] = math.nan
    board.add_telemetry(frame(1, 0.0, joint_temp=temps))
    assert board.joints.temp is not None and math.isnan(board.joints.temp[3])


# -------------------------------------------------------------------- mode
def test_mode_change_time_is_none_until_a_change_is_seen() -> None:
    board = Board()
    assert board.mode is None
    stream(board, 10.0, 2.0, fw_mode=pb.FW_MODE_DAMP)
    assert board.mode is RobotMode.DAMP and board.mode_changed_mono is None
    board.add_telemetry(frame(100, 3.0, fw_mode=pb.FW_MODE_STAND))
    board.add_telemetry(frame(101, 3.1, fw_mode=pb.FW_MODE_STAND))
    assert board.mode is RobotMode.STAND and board.mode_changed_mono == 3.0


def test_unknown_fw_mode_number_is_unknown_with_its_number() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, fw_mode=7))
    assert board.mode is RobotMode.UNKNOWN and board.fw_mode_number == 7


def test_mode_command_and_controller_are_remembered() -> None:
    board = Board()
    board.note_mode_command("DAMP", 12, 4.5)
    assert (board.mode_command.mode, board.mode_command.sequence) == ("DAMP", 12)  # type: ignore[union-attr]
    board.add_event(event(diagnostics=pb.EdgeDiagnostics(controller="cloud")), at_mono=1.0)
    assert board.controller == "cloud"
    change = pb.ControllerEvent(previous="cloud", current="", reason="timeout")
    board.add_event(event(controller=change), at_mono=2.0)
    assert board.controller == ""
    assert board.controller_event is not None and board.controller_event.reason == "timeout"


def test_a_late_frame_counts_for_the_link_but_does_not_roll_the_state_back() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, fw_mode=pb.FW_MODE_DAMP))
    board.add_telemetry(frame(3, 0.2, fw_mode=pb.FW_MODE_STAND))
    board.add_telemetry(frame(2, 0.3, fw_mode=pb.FW_MODE_DAMP))
    assert board.mode is RobotMode.STAND and board.latest is not None
    assert board.latest.sequence == 3
    assert (board.link.lost, board.link.reordered) == (0, 1)
    assert board.age_s(0.3) == 0.0  # the late frame still proves the link alive


# ------------------------------------------------------------------ alerts
def test_active_alerts_critical_first() -> None:
    board = Board()
    board.add_telemetry(
        frame(1, 0.0, active_alerts=[alert(MOTOR_TEMP_HIGH), alert(MOTOR_OVERTEMP)])
    )
    assert [a.id for a in board.alerts] == [MOTOR_OVERTEMP, MOTOR_TEMP_HIGH]
    assert board.alerts[0].joint == "R_Knee"


def test_cleared_alerts_fade_after_fade_s() -> None:
    board = Board(fade_s=10.0)
    board.add_telemetry(frame(1, 0.0, active_alerts=[alert(MOTOR_OVERTEMP)]))
    board.add_telemetry(frame(2, 1.0))
    assert board.alerts == []
    cleared = board.cleared_alerts(5.0)
    assert [(c.alert.id, c.cleared_mono) for c in cleared] == [(MOTOR_OVERTEMP, 1.0)]
    assert board.cleared_alerts(10.9) != []
    assert board.cleared_alerts(11.1) == []


def test_a_raised_again_alert_is_no_longer_listed_as_cleared() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, active_alerts=[alert(MOTOR_OVERTEMP)]))
    board.add_telemetry(frame(2, 1.0))
    board.add_telemetry(
        frame(3, 2.0, active_alerts=[alert(MOTOR_OVERTEMP, first_set_us=43_000_000)])
    )
    assert board.cleared_alerts(2.5) == [] and len(board.alerts) == 1


def test_a_flapping_alert_keeps_the_cleared_list_bounded() -> None:
    board = Board()
    for index in range(2000):
        alerts = [alert(MOTOR_OVERTEMP, source=index % 25)] if index % 2 else []
        board.add_telemetry(frame(index + 1, index / 200, active_alerts=alerts))
    assert len(board.cleared_alerts(10.0)) <= MAX_CLEARED_ALERTS


def test_error_flags_are_decoded() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, error_flags=1 | 1 << (1 + MOTOR_OVERTEMP)))
    assert board.faults is not None and board.faults.damp_latched
    assert board.faults.faults == ("MOTOR_OVERTEMP",)


# -------------------------------------------------------------------- link
def test_rate_over_the_last_two_seconds() -> None:
    board = Board()
    assert board.rate_hz(0.0) is None
    stream(board, 10.0, 5.0)
    assert board.rate_hz(4.95) == pytest.approx(10.0, rel=0.01)
    fast = Board()
    stream(fast, 200.0, 5.0)
    assert fast.rate_hz(5.0) == pytest.approx(200.0, rel=0.02)
    assert board.rate_hz(5.0) == pytest.approx(10.0, rel=0.01)  # the next frame is not late yet
    assert board.rate_hz(5.9) == pytest.approx(5.0, rel=0.1)  # a second of silence: falling
    assert board.rate_hz(8.0) == 0.0  # nothing in the last two seconds


def test_rate_just_after_connecting() -> None:
    board = Board()
    stream(board, 10.0, 0.5)
    assert board.rate_hz(0.45) == pytest.approx(10.0, rel=0.01)


def test_health_goes_stale_then_lost() -> None:
    board = Board()
    assert board.health(0.0) is LinkHealth.WAITING and board.age_s(0.0) is None
    board.add_telemetry(frame(1, 10.0))
    assert board.health(10.4) is LinkHealth.FRESH
    assert board.health(10.6) is LinkHealth.STALE
    assert board.health(12.1) is LinkHealth.LOST
    assert board.age_s(12.0) == pytest.approx(2.0)


def test_fw_age_and_applied_cmd() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, fw_age_ms=7))
    assert board.fw_age_ms == 7 and board.applied_cmd is None
    timing = pb.AppliedCommandTiming(seq=41, recv_us=5, proc_us=120, age_us=3000)
    board.add_telemetry(frame(2, 0.1, applied_cmd=timing))
    assert board.applied_cmd is not None
    assert (board.applied_cmd.seq, board.applied_cmd.proc_us) == (41, 120)


# --------------------------------------------------------------------- IMU
@pytest.mark.parametrize(
    ("axis", "expected"),
    [((1, 0, 0), (30.0, 0.0, 0.0)), ((0, 1, 0), (0.0, 30.0, 0.0)), ((0, 0, 1), (0.0, 0.0, 30.0))],
)
def test_imu_angles_for_known_quaternions(
    axis: tuple[int, int, int], expected: tuple[float, float, float]
) -> None:
    half = math.radians(30.0) / 2
    quat = [math.cos(half)] + [math.sin(half) * component for component in axis]  # [w, x, y, z]
    board = Board()
    board.add_telemetry(frame(1, 0.0, imu_quat=quat))
    assert board.imu is not None
    assert board.imu.roll_pitch_yaw_deg == pytest.approx(expected, abs=1e-4)


def test_imu_uses_the_simulators_quaternion_order() -> None:
    body = Body(lying=False)
    body.yaw = math.radians(40.0)
    board = Board()
    board.add_telemetry(frame(1, 0.0, imu_quat=list(body.quaternion())))
    assert board.imu is not None and board.imu.roll_pitch_yaw_deg is not None
    assert board.imu.roll_pitch_yaw_deg[2] == pytest.approx(40.0, abs=1e-4)


@pytest.mark.parametrize("quat", [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [math.nan, 0, 0, 1]])
def test_a_bad_quaternion_has_no_angles(quat: list[float]) -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, imu_quat=quat, imu_gravity=[0.0, -1.0]))
    assert board.imu is not None
    assert board.imu.roll_pitch_yaw_deg is None and board.imu.gravity is None
    assert board.imu.gyro == (0.0, 0.0, 0.0)


# ------------------------------------------------------------------ events
def event(**oneof: object) -> EventFrame:
    return EventFrame(pb.EdgeEvent(sequence=5, **oneof), WALL_US + 2_000_000)  # type: ignore[arg-type]


def test_diagnostics_and_errors() -> None:
    board = Board()
    assert board.diagnostics is None and board.last_error is None
    diagnostics = pb.EdgeDiagnostics(onnx_avg_ms=2.5, can_health=[pb.CanBusHealth(errors=3)])
    board.add_event(event(diagnostics=diagnostics), at_mono=4.0)
    assert board.diagnostics is not None and board.diagnostics.at_mono == 4.0
    assert board.diagnostics.diagnostics.can_health[0].errors == 3
    board.add_event(event(error=pb.EdgeError(subsystem=99, code="X", message="m")), at_mono=5.0)
    assert board.last_error is not None and board.last_error.subsystem == "SUBSYSTEM_99"
    board.add_event(event(error=pb.EdgeError(subsystem=pb.SUBSYSTEM_CAMERA)), at_mono=5.0)
    assert board.last_error.subsystem == "CAMERA"


def test_event_time_maps_the_wall_clock_through_the_last_frame() -> None:
    board = Board()
    board.add_telemetry(frame(1, 1.0))  # received at WALL_US + 1 s, monotonic 1.0
    board.add_event(event(diagnostics=pb.EdgeDiagnostics()))  # received at WALL_US + 2 s
    assert board.diagnostics is not None
    assert board.diagnostics.at_mono == pytest.approx(2.0)


def test_version_moves_with_what_is_shown() -> None:
    board = Board()
    before = board.version
    board.add_telemetry(frame(1, 0.0))
    assert board.version > before
    before = board.version
    board.teleop = TeleopView()  # the same view: nothing changed
    assert board.version == before
    board.teleop = TeleopView(enabled=False)
    assert board.version > before and not board.teleop.enabled


def test_bad_board_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="history_hz"):
        Board(history_hz=0.0)
    with pytest.raises(ValueError, match="fade_s"):
        Board(fade_s=math.nan)


def test_simulated_frames_fold_in() -> None:
    now = [0.0]
    robot = SimRobot(SimConfig(hot_joint=9), clock_us=lambda: WALL_US + round(now[0] * 1e6))
    board = Board()
    for _ in range(30):
        robot.step(0.1)
        now[0] += 0.1
        board.add_telemetry(TelemetryFrame(robot.make_telemetry(), robot.clock_us(), now[0]))
        for message in robot.pop_events():
            board.add_event(EventFrame(message, robot.clock_us()), at_mono=now[0])
    assert board.joints.temp is not None and board.joints.temp[9] > 80.0
    assert any(a.id == MOTOR_OVERTEMP and a.joint == "R_Knee" for a in board.alerts)
    assert board.diagnostics is not None
    assert board.imu is not None and board.imu.roll_pitch_yaw_deg is not None


# -------------------------------------------------------------------- fuzz
@given(
    st.lists(strategies.messages(pb.EdgeTelemetry), min_size=1, max_size=5),
    st.lists(strategies.messages(pb.EdgeEvent), max_size=3),
)
def test_any_frame_or_event_the_wire_allows_folds_in(
    messages: list[pb.EdgeTelemetry], events: list[pb.EdgeEvent]
) -> None:
    board = Board()
    for index, message in enumerate(messages):
        board.add_telemetry(TelemetryFrame(message, WALL_US + index, float(index)))
    for event_message in events:
        board.add_event(EventFrame(event_message, WALL_US))
    now = float(len(messages))
    assert board.joints is not None and board.imu is not None
    board.alerts, board.cleared_alerts(now), board.rate_hz(now), board.health(now)
