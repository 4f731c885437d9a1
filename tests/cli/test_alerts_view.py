"""The human views of `asimov alerts` and `asimov diag` for frames the simulator does not make."""

from __future__ import annotations

import io

from rich.console import Console, RenderableType
from rich.text import Text

from asimov_cli.commands.alerts_view import change_line, duration, snapshot
from asimov_cli.commands.diag_view import diagnostics_tables, link_table
from asimov_cli.model.active_alerts import AlertChange, active_alerts
from asimov_cli.model.alerts import MOTOR_OVERTEMP, describe_error_flags
from asimov_cli.model.link_stats import LinkStats
from asimov_cli.model.state import EventFrame, TelemetryFrame
from asimov_cli.wire import edge_cloud_pb2 as pb

FW_NOW = 10_000_000_000


def render(renderable: RenderableType) -> str:
    out = io.StringIO()
    Console(file=out, width=100, no_color=True, highlight=False).print(renderable)
    return "\n".join(line.rstrip() for line in out.getvalue().splitlines())


def style_of(text: Text, part: str) -> str:
    start = text.plain.index(part)
    return next(str(span.style) for span in text.spans if span.start <= start < span.end)


def frame(*alerts: pb.FirmwareAlert, flags: int = 0) -> TelemetryFrame:
    message = pb.EdgeTelemetry(
        sequence=9,
        fw_mode=pb.FW_MODE_STAND,
        fw_timestamp_us=FW_NOW,
        active_alerts=alerts,
        error_flags=flags,
    )
    return TelemetryFrame(message, 1_700_000_000_000_000, 0.0)


def test_unknown_severities_and_future_first_set_are_shown_as_such() -> None:
    shown = frame(
        pb.FirmwareAlert(id=MOTOR_OVERTEMP, severity=7, value=90, threshold=80, source_id=24,
                         first_set_us=FW_NOW + 5_000_000),
        pb.FirmwareAlert(id=999, severity=1, source_id=2, first_set_us=FW_NOW - 200_000_000),
        pb.FirmwareAlert(id=40, severity=2, source_id=0, first_set_us=FW_NOW - 8_000_000_000),
    )  # fmt: skip
    alerts = active_alerts(shown.message)
    assert render(snapshot(shown, alerts, describe_error_flags(1 << 31))) == (
        "3 active alerts, 1 critical (telemetry #9, mode STAND)\n"
        "SEVERITY    ALERT           SOURCE      VALUE/THRESHOLD      ACTIVE\n"
        "severity 7  MOTOR_OVERTEMP  Neck_Pitch  90/80               unknown\n"
        "warning     ALERT_999       src 2       0/0              3 min 20 s\n"
        "info        IMU_RATE_DROP   src 0       0/0              2 h 13 min\n"
        "error_flags 0x80000000: critical faults BIT_31"
    )


def test_change_lines_are_coloured_by_the_class_to_act_on() -> None:
    shown = frame(pb.FirmwareAlert(id=MOTOR_OVERTEMP, severity=7, source_id=3))
    (alert,) = active_alerts(shown.message)
    line = change_line(AlertChange("raised", alert), shown)
    assert line.plain.endswith("  raised   severity 7  MOTOR_OVERTEMP  L_Knee  0/0  active unknown")
    assert style_of(line, "severity 7") == "bold red"  # the catalog class of id 2: critical
    flags = change_line(AlertChange("error_flags", faults=describe_error_flags(1)), shown)
    assert flags.plain.endswith("  flags    error_flags 0x00000001: DAMP latched")


def test_durations() -> None:
    assert [duration(us) for us in (None, 0, 4_250_000, 187_000_000, 7_500_000_000)] == [
        "unknown",
        "0.0 s",
        "4.2 s",
        "3 min 07 s",
        "2 h 05 min",
    ]


def test_diag_tables_escape_the_controller_and_show_every_bus() -> None:
    event = pb.EdgeEvent(
        sequence=3,
        diagnostics=pb.EdgeDiagnostics(
            can_health=[
                pb.CanBusHealth(frames_sent=10, frames_received=9, errors=1, bus_offs=0),
                pb.CanBusHealth(frames_sent=20, frames_received=20, errors=0, bus_offs=2),
            ],
            onnx_avg_ms=2.25,
            onnx_max_ms=3.5,
            onnx_count=1200,
            controller="cl\x1b]0;x\x07oud",
            provisioned=True,
        ),
    )
    text = render(diagnostics_tables(EventFrame(event, 1_700_000_000_000_000)))
    assert "controller   cl\\x1b]0;x\\x07oud" in text
    assert "provisioned  yes" in text and "BLE          not connected" in text
    assert "ONNX         avg 2.25 ms, max 3.50 ms, 1200 inferences" in text
    assert "CAN BUS  FRAMES SENT  FRAMES RECEIVED  ERRORS  BUS-OFFS" in text
    assert "0                 10                9       1         0" in text
    assert "1                 20               20       0         2" in text


def test_link_table_with_nothing_measured_and_with_an_applied_command() -> None:
    empty = render(link_table({"measured_s": 3.0, **LinkStats().summary()}))
    assert empty.splitlines() == [
        "Link  (measured here over 3.0 s)",
        "telemetry    no frames received",
        "sequence     0 lost, 0 reordered, 0 duplicates",
        "applied_cmd  none (no command applied yet)",
    ]
    stats = LinkStats()
    applied = pb.AppliedCommandTiming(seq=41, recv_us=5, proc_us=180, age_us=2500)
    for i in range(4):
        message = pb.EdgeTelemetry(sequence=1 + 2 * i, fw_age_ms=3, applied_cmd=applied)
        stats.add(TelemetryFrame(message, i * 100_000, i * 0.1))
    text = render(link_table({"measured_s": 0.3, **stats.summary()}))
    assert "telemetry    10.0 frames/s, 4 frames, interval 100.0–100.0 ms (p50 100.0)" in text
    assert "fw_age_ms    p50 3, p95 3, max 3" in text
    assert "sequence     3 lost, 0 reordered, 0 duplicates" in text
    assert "applied_cmd  seq 41, processing 180 µs, age 2500 µs" in text
