"""The dashboard's panels, each mounted in a small App and fed a Board built from real frames."""

from __future__ import annotations

import io
import math
import sys
from pathlib import Path
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st
from rich.console import Console
from rich.text import Text
from textual.app import App, ComposeResult

from asimov_cli.model.alerts import MOTOR_OVERTEMP
from asimov_cli.model.state import EventFrame, TelemetryFrame
from asimov_cli.model.text import is_unsafe
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.tui.app import DashboardApp
from asimov_cli.tui.board import Board, TeleopView
from asimov_cli.tui.widgets import (
    AlertsPanel,
    BoardPanel,
    DiagnosticsPanel,
    ImuPanel,
    JointsPanel,
    LinkPanel,
    ModePanel,
    TeleopPanel,
)
from asimov_cli.tui.widgets.panel import fit
from asimov_cli.wire import edge_cloud_pb2 as pb

sys.path.insert(0, str(Path(__file__).parents[1] / "unit"))
import strategies  # tests/unit's wire strategies
from frames import WALL_US, frame  # and its hand-made frames


def temps_with(index: int, value: float) -> list[float]:
    temps = [35.0] * 25
    temps[index] = value
    return temps


class PanelApp(App[None]):
    """One panel, nothing else."""

    def __init__(self, panel: BoardPanel) -> None:
        super().__init__()
        self.panel = panel

    def compose(self) -> ComposeResult:
        yield self.panel


async def shown(panel: BoardPanel, board: Board, now_mono: float) -> Text:
    """Mount `panel`, show `board` at `now_mono`, and return the Text it holds."""
    async with PanelApp(panel).run_test(size=(120, 40)) as pilot:
        panel.show(board, now_mono)
        await pilot.pause()
        content = panel.content
        assert isinstance(content, Text)
        return content


def style_of(text: Text, part: str) -> str:
    """Every style that covers the first occurrence of `part` in `text`, joined."""
    start = text.plain.index(part)
    styles = [str(text.style)] if text.style else []
    styles += [str(span.style) for span in text.spans if span.start <= start < span.end]
    return " ".join(styles)


# ------------------------------------------------------------------- joints
async def test_a_joint_over_the_trip_renders_in_the_trip_style() -> None:
    board = Board()
    temps = temps_with(9, 85.0)
    temps[3] = 65.0
    temps[4] = 72.0
    board.add_telemetry(frame(1, 0.0, joint_temp=temps))
    text = await shown(JointsPanel(), board, 0.1)
    assert "R_Knee" in text.plain
    assert "on red" in style_of(text, "85.0")
    assert "yellow" in style_of(text, "65.0")
    assert "dark_orange" in style_of(text, "72.0")
    assert "red" not in style_of(text, "35.0") and "yellow" not in style_of(text, "35.0")


async def test_joints_are_grouped_by_limb_in_firmware_order() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0))
    plain = (await shown(JointsPanel(), board, 0.1)).plain
    order = ["Left leg", "L_Hip_Pitch", "R_Ankle_B", "Left arm", "Waist & neck", "Neck_Pitch"]
    positions = [plain.index(name) for name in order]
    assert positions == sorted(positions)


async def test_a_joint_reading_that_rounds_to_zero_reads_zero_never_minus_zero() -> None:
    board = Board()
    pos = [0.0] * 25
    pos[0], pos[1], pos[2] = -0.0001, -0.0, -0.0006
    board.add_telemetry(frame(1, 0.0, joint_pos=pos))
    rows = (await shown(JointsPanel(), board, 0.1)).plain.splitlines()
    row = {line.split()[0]: line.split()[1] for line in rows if line.startswith(("L_", "R_"))}
    assert (row["L_Hip_Pitch"], row["L_Hip_Roll"], row["L_Hip_Yaw"]) == ("0.000", "0.000", "-0.001")
    assert fit(-0.0004, 6, 3, sign=True) == "+0.000"
    assert fit(-0.04, 4, 2) == " 0.0"  # fewer decimals: -0.04 rounds to 0.0
    assert fit(-0.06, 4, 2) == "-0.1"


async def test_nan_and_wrong_length_arrays_are_shown_as_invalid() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, joint_temp=temps_with(2, math.nan), joint_pos=[0.0] * 24))
    text = await shown(JointsPanel(), board, 0.1)
    assert "nan!" in text.plain and "magenta" in style_of(text, "nan!")
    assert "joint_pos: 24 values, expected 25" in text.plain
    assert "—" in text.plain


async def test_the_sparkline_rises_with_the_temperature() -> None:
    board = Board(history_s=12.0, history_hz=1.0)
    for second in range(12):
        board.add_telemetry(
            frame(second + 1, float(second), joint_temp=temps_with(9, 35 + 5 * second))
        )
    line = next(
        row
        for row in (await shown(JointsPanel(), board, 12.0)).plain.splitlines()
        if row.startswith("R_Knee")
    )
    spark = line[-12:]
    assert spark[0] < spark[-1] and spark[-1] == "█"


async def test_a_simulated_overheating_motor_is_red_with_its_alert() -> None:
    now = [0.0]
    robot = SimRobot(SimConfig(hot_joint=9), clock_us=lambda: WALL_US + round(now[0] * 1e6))
    board = Board()
    for _ in range(20):
        robot.step(0.1)
        now[0] += 0.1
        board.add_telemetry(TelemetryFrame(robot.make_telemetry(), robot.clock_us(), now[0]))
    temp = board.joints.temp
    assert temp is not None
    joints = await shown(JointsPanel(), board, now[0])
    assert "on red" in style_of(joints, f"{temp[9]:5.1f}")
    alerts = await shown(AlertsPanel(), board, now[0])
    assert "MOTOR_OVERTEMP" in alerts.plain and "R_Knee" in alerts.plain
    assert "red" in style_of(alerts, "MOTOR_OVERTEMP")


# ------------------------------------------------------------------- alerts
def alert(alert_id: int, source: int = 9) -> pb.FirmwareAlert:
    return pb.FirmwareAlert(
        id=alert_id, severity=0 if alert_id < 16 else 1, value=85, threshold=80,
        first_set_us=41_000_000, source_id=source,
    )  # fmt: skip


async def test_no_alerts_is_said_in_green() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0))
    text = await shown(AlertsPanel(), board, 0.1)
    assert "no active alerts" in text.plain and "green" in style_of(text, "no active alerts")


async def test_alerts_critical_first_then_cleared_fading_with_error_flags() -> None:
    board = Board(fade_s=10.0)
    flags = 1 | 1 << (1 + MOTOR_OVERTEMP)
    board.add_telemetry(frame(1, 0.0, active_alerts=[alert(17, 3), alert(2)], error_flags=flags))
    board.add_telemetry(frame(2, 1.0, active_alerts=[alert(2)], error_flags=flags))
    text = await shown(AlertsPanel(), board, 3.0)
    lines = text.plain.splitlines()
    assert lines[0].startswith("CRIT MOTOR_OVERTEMP R_Knee 85/80")
    assert "MOTOR_TEMP_HIGH L_Knee cleared 2s ago" in lines[1]
    assert "grey" in style_of(text, "MOTOR_TEMP_HIGH")
    assert "error_flags 0x00000009: DAMP latched, MOTOR_OVERTEMP" in text.plain
    later = await shown(AlertsPanel(), board, 11.5)
    assert "MOTOR_TEMP_HIGH" not in later.plain


# --------------------------------------------------------------------- mode
async def test_mode_unknown_number_since_connect_and_our_last_command() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0, fw_mode=7))
    board.note_mode_command("STAND", 41, 0.5)
    text = await shown(ModePanel(), board, 2.5)
    assert "UNKNOWN (7)" in text.plain and "magenta" in style_of(text, "UNKNOWN (7)")
    assert "since connect" in text.plain
    assert "STAND seq 41, 2s ago" in text.plain
    board.add_telemetry(frame(2, 3.0, fw_mode=pb.FW_MODE_MOVE))
    text = await shown(ModePanel(), board, 4.0)
    assert "MOVE" in text.plain and "since 1s" in text.plain
    assert "green" in style_of(text, "MOVE")


async def test_controller_strings_are_escaped() -> None:
    board = Board()
    change = pb.ControllerEvent(previous="", current="evil\x1b]52;c;AAAA\x07", reason="why\r")
    board.add_event(EventFrame(pb.EdgeEvent(controller=change), WALL_US), at_mono=1.0)
    text = await shown(ModePanel(), board, 2.0)
    assert "\x1b" not in text.plain and "\r" not in text.plain
    assert "evil\\x1b]52;c;AAAA\\x07" in text.plain


# --------------------------------------------------------------------- link
async def test_link_badge_goes_fresh_stale_lost() -> None:
    board = Board()
    assert "WAITING" in (await shown(LinkPanel(), board, 0.0)).plain
    for index in range(20):
        board.add_telemetry(frame(index + 1 + (index >= 10) * 2, index / 10, fw_age_ms=4))
    fresh = await shown(LinkPanel(), board, 2.0)
    assert "FRESH" in fresh.plain and "green" in style_of(fresh, "FRESH")
    assert "lost 2" in fresh.plain and "fw_age  4 ms" in fresh.plain
    stale = await shown(LinkPanel(), board, 2.6)
    assert "STALE" in stale.plain and "yellow" in style_of(stale, "STALE")
    lost = await shown(LinkPanel(), board, 4.5)
    assert "LINK LOST" in lost.plain and "on red" in style_of(lost, "LINK LOST")


async def test_panels_showing_telemetry_are_marked_stale() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0))
    panel = JointsPanel()
    async with PanelApp(panel).run_test() as pilot:
        panel.show(board, 1.0)
        await pilot.pause()
        assert panel.has_class("-stale") and not panel.has_class("-lost")
        panel.show(board, 3.0)
        assert panel.has_class("-lost") and not panel.has_class("-stale")


# ---------------------------------------------------------------------- IMU
async def test_imu_angles_gravity_gyro_and_a_bad_quaternion() -> None:
    board = Board()
    half = math.radians(90.0) / 2
    board.add_telemetry(frame(1, 0.0, imu_quat=[math.cos(half), 0, 0, math.sin(half)]))
    text = await shown(ImuPanel(), board, 0.1)
    assert "roll +0.0°" in text.plain and "yaw +90.0°" in text.plain
    assert "-1.000" in text.plain
    board.add_telemetry(frame(2, 0.2, imu_quat=[1.0, 0.0], imu_gyro=[math.inf, 0, 0]))
    text = await shown(ImuPanel(), board, 0.3)
    assert "imu_quat: 2 values, expected 4" in text.plain
    assert "inf!" in text.plain


# -------------------------------------------------------------- diagnostics
async def test_diagnostics_waiting_then_table_flags_and_escaped_error() -> None:
    board = Board()
    assert "waiting for diagnostics" in (await shown(DiagnosticsPanel(), board, 0.0)).plain
    diagnostics = pb.EdgeDiagnostics(
        onnx_avg_ms=math.nan, onnx_max_ms=9.5, onnx_count=1234, controller="cloud",
        provisioned=True, cloud_connected=False,
        can_health=[pb.CanBusHealth(frames_sent=10, frames_received=9),
                    pb.CanBusHealth(frames_sent=5_000_000, errors=3, bus_offs=1)],
    )  # fmt: skip
    board.add_event(EventFrame(pb.EdgeEvent(diagnostics=diagnostics), WALL_US), at_mono=1.0)
    error = pb.EdgeError(subsystem=pb.SUBSYSTEM_CAMERA, code="OPEN", message="x\x1b[2Jy\u202e")
    board.add_event(EventFrame(pb.EdgeEvent(error=error), WALL_US), at_mono=1.5)
    text = await shown(DiagnosticsPanel(), board, 2.0)
    assert "nan!" in text.plain and "9.50" in text.plain and "1234" in text.plain
    assert "5.0M" in text.plain
    row = next(line for line in text.plain.splitlines() if "5.0M" in line)
    assert row.split()[-2:] == ["3", "1"]
    assert "cloud✗" in text.plain and "provisioned✓" in text.plain
    assert "CAMERA OPEN: x\\x1b[2Jy\\u202e" in text.plain
    assert "\x1b" not in text.plain and "\u202e" not in text.plain


async def test_no_control_character_reaches_the_screen() -> None:
    board = Board()
    error = pb.EdgeError(subsystem=pb.SUBSYSTEM_CAMERA, code="\x1b[31m", message="\x1b]0;pwned\x07")
    board.add_event(EventFrame(pb.EdgeEvent(error=error), WALL_US), at_mono=0.0)
    panel = DiagnosticsPanel()
    async with PanelApp(panel).run_test(size=(100, 20)) as pilot:
        panel.show(board, 0.5)
        await pilot.pause()
        screen = screen_text(pilot.app)
    assert "\\x1b]0;pwned\\x07" in screen
    assert "pwned\x07" not in screen


def screen_text(app: App[Any]) -> str:
    """The screen as plain text, as a terminal would show it."""
    console = Console(width=app.size.width, file=io.StringIO(), record=True)
    console.print(app.screen._compositor.render_update(full=True))
    return console.export_text()


# ------------------------------------------------------------------- teleop
async def test_teleop_view_only_banner_and_held_velocity() -> None:
    board = Board()
    board.teleop = TeleopView(enabled=False)
    assert "VIEW ONLY" in (await shown(TeleopPanel(), board, 0.0)).plain
    board.teleop = TeleopView(
        speed_scale=0.5, limits=(0.4, 0.4, 0.8), held=(0.2, 0.0, -0.4), last_sent="velocity seq 9",
        banner="stopped by al\x1bice", banner_level="error",
    )  # fmt: skip
    text = await shown(TeleopPanel(), board, 0.0)
    assert "50% max vx 0.20 vy 0.20 vyaw 0.40" in text.plain
    assert "vx +0.20 vy +0.00 vyaw -0.40" in text.plain
    assert "stopped by al\\x1bice" in text.plain and "on red" in style_of(text, "stopped")
    board.teleop = TeleopView()
    assert "idle" in (await shown(TeleopPanel(), board, 0.0)).plain


async def test_a_panel_skips_work_and_holds_numbers_back_but_not_urgent_state() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0))
    panel = ImuPanel()
    async with PanelApp(panel).run_test() as pilot:
        panel.show(board, 0.1)
        await pilot.pause()
        first = panel.content
        panel.show(board, 0.2)
        assert panel.content is first  # nothing changed
        board.add_telemetry(frame(2, 0.3, imu_gyro=[0.5, 0.0, 0.0]))
        panel.show(board, 0.3)
        assert panel.content is first  # new numbers wait for REFRESH_S
        panel.show(board, 0.1 + ImuPanel.REFRESH_S)
        assert "+0.500" in str(panel.content)
        board.add_telemetry(frame(3, 0.7, imu_quat=[0.0, 0.0]))
        panel.show(board, 0.7)
        assert "imu_quat: 2 values" in str(panel.content)  # a broken reading: at once


async def test_numbers_are_looked_at_once_a_slot_so_panels_draw_together() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0))
    panel = ImuPanel()
    async with PanelApp(panel).run_test() as pilot:
        panel.show(board, 0.1)
        await pilot.pause()
        first = panel.content
        panel.show(board, 0.55)  # the slot's first repaint: nothing new to draw
        board.add_telemetry(frame(2, 0.6, imu_gyro=[0.5, 0.0, 0.0]))
        panel.show(board, 0.65)
        panel.show(board, 0.95)
        assert panel.content is first  # changed within the slot: waits for the next
        panel.show(board, 1.02)
        assert "+0.500" in str(panel.content)


async def test_a_diagnostics_snapshot_waits_for_its_slot_but_a_change_of_state_does_not() -> None:
    def snapshot(onnx_ms: float, *, camera: bool = True) -> EventFrame:
        diagnostics = pb.EdgeDiagnostics(onnx_avg_ms=onnx_ms, camera_active=camera)
        return EventFrame(pb.EdgeEvent(diagnostics=diagnostics), WALL_US)

    board = Board()
    board.add_telemetry(frame(1, 0.0))
    panel = DiagnosticsPanel()
    async with PanelApp(panel).run_test() as pilot:
        board.add_event(snapshot(1.0), 0.0)
        panel.show(board, 0.1)
        await pilot.pause()
        board.add_event(snapshot(7.5), 0.4)
        panel.show(board, 0.4)
        assert "7.50" not in str(panel.content)  # new numbers: at the next slot
        board.add_event(snapshot(7.5, camera=False), 0.5)
        panel.show(board, 0.5)
        assert "camera✗" in str(panel.content)  # a flag that changed: at once
        error = pb.EdgeError(subsystem=pb.SUBSYSTEM_CAMERA, code="CAMERA_LOST", message="gone")
        board.add_event(EventFrame(pb.EdgeEvent(error=error), WALL_US), 0.6)
        panel.show(board, 0.6)
        assert "CAMERA_LOST" in str(panel.content)  # a new error: at once


# ------------------------------------------------------------------- layout
async def test_every_joint_is_visible_at_120x40_and_at_100x30() -> None:
    board = Board()
    board.add_telemetry(frame(1, 0.0))
    board.add_event(EventFrame(pb.EdgeEvent(diagnostics=pb.EdgeDiagnostics()), WALL_US), 0.0)
    for size in ((120, 40), (100, 30)):
        app = DashboardApp(None, board, None, clock=lambda: 0.1)  # the real layout, footer too
        async with app.run_test(size=size) as pilot:
            await pilot.pause()
            screen = screen_text(app)
            assert "Neck_Pitch" in screen and "L_Hip_Pitch" in screen, size
            assert ("Left leg" in screen) is (size == (120, 40))
            for name in ("Mode", "Link", "Teleop", "Alerts"):
                assert f"─ {name} ─" in screen, (size, name)


# --------------------------------------------------------------------- fuzz
@settings(max_examples=60)
@given(
    st.lists(strategies.messages(pb.EdgeTelemetry), min_size=1, max_size=3),
    st.lists(strategies.messages(pb.EdgeEvent), max_size=3),
)
def test_any_frame_or_event_renders_without_a_control_character(
    messages: list[pb.EdgeTelemetry], events: list[pb.EdgeEvent]
) -> None:
    board = Board()
    for index, message in enumerate(messages):
        board.add_telemetry(TelemetryFrame(message, WALL_US + index, float(index)))
    for event_message in events:
        board.add_event(EventFrame(event_message, WALL_US), at_mono=0.0)
    panels = [
        JointsPanel(),
        ModePanel(),
        LinkPanel(),
        AlertsPanel(),
        ImuPanel(),
        DiagnosticsPanel(),
    ]
    for panel in panels:
        plain = panel._build(board, float(len(messages))).plain
        assert not any(is_unsafe(char) for char in plain.replace("\n", "")), type(panel).__name__


async def test_every_joint_stays_visible_when_the_terminal_is_made_shorter() -> None:
    # Only the height changes: the joints panel keeps its width, and must still notice
    # that its column no longer has room for the limb heading rows.
    board = Board()
    board.add_telemetry(frame(1, 0.0))
    board.add_event(EventFrame(pb.EdgeEvent(diagnostics=pb.EdgeDiagnostics()), WALL_US), 0.0)
    now = [0.1]
    app = DashboardApp(None, board, None, clock=lambda: now[0])
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause()
        assert "Left leg" in screen_text(app)
        await pilot.resize_terminal(120, 30)
        await pilot.pause()
        board.add_telemetry(frame(2, 1.0))
        now[0] = 1.1
        app.repaint()
        await pilot.pause()
        screen = screen_text(app)
        assert "Neck_Pitch" in screen and "L_Hip_Pitch" in screen
        assert "Left leg" not in screen
