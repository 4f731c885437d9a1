"""The human lines of `asimov tail` for frames the simulator does not easily produce."""

from __future__ import annotations

from rich.text import Text

from asimov_cli.commands.tail_view import TelemetryView, event_line
from asimov_cli.model.alerts import (
    FALL_DETECTED,
    MOTOR_OVERTEMP,
    MOTOR_TEMP_HIGH,
    error_flag_for_alert,
)
from asimov_cli.model.state import EventFrame, TelemetryFrame
from asimov_cli.wire import edge_cloud_pb2 as pb


def frame(sequence: int, received_us: int, **fields: object) -> TelemetryFrame:
    return TelemetryFrame(pb.EdgeTelemetry(sequence=sequence, **fields), received_us, 0.0)  # type: ignore[arg-type]


def style_of(text: Text, part: str) -> str:
    start = text.plain.index(part)
    return next(str(span.style) for span in text.spans if span.start <= start < span.end)


def test_alerts_by_catalog_name_faults_decoded_and_gaps_counted() -> None:
    view = TelemetryView()
    temps = [30.0] * 25
    temps[3] = 82.5
    first = view.line(frame(7, 1_000_000, fw_mode=pb.FW_MODE_DAMP, joint_temp=temps))
    assert first.plain.split()[:2] == ["#7", "DAMP"]
    assert "max 82.5°C L_Knee" in first.plain
    assert "tilt -" in first.plain  # no gravity vector: no tilt, no crash
    second = view.line(
        frame(
            10,
            1_300_000,
            fw_mode=pb.FW_MODE_DAMP,
            imu_gravity=[0.0, -0.5, -0.5],
            active_alerts=[
                pb.FirmwareAlert(
                    id=MOTOR_OVERTEMP, severity=0, value=82, threshold=80, source_id=3
                ),
                pb.FirmwareAlert(id=FALL_DETECTED, severity=0, source_id=0),
                pb.FirmwareAlert(id=999, severity=7, source_id=1),
                pb.FirmwareAlert(id=MOTOR_TEMP_HIGH, severity=9, source_id=2),
            ],
            error_flags=1 | error_flag_for_alert(MOTOR_OVERTEMP),
        )
    )
    text = second.plain
    assert "dt 300ms (+2 lost)" in text
    assert "tilt 45.0° gz -0.50" in text
    assert "MOTOR_OVERTEMP(L_Knee 82/80)" in text
    assert "FALL_DETECTED(src 0 0/0)" in text
    assert "ALERT_999(src 1 0/0)" in text
    # Styled by the severity the robot sent, or by the catalog's class when it sent no known one.
    assert style_of(second, "MOTOR_OVERTEMP(") == "bold red"
    assert style_of(second, "ALERT_999(") == "blue"
    assert style_of(second, "MOTOR_TEMP_HIGH(") == "yellow"
    assert text.endswith("faults DAMP_LATCHED,MOTOR_OVERTEMP")


def test_event_lines() -> None:
    controller = pb.EdgeEvent(
        sequence=4,
        controller=pb.ControllerEvent(previous="ble", current="cloud", reason="override"),
    )
    assert (
        event_line(EventFrame(controller, 0)).plain
        == "#4      controller   ble -> cloud (override)"
    )
    error = pb.EdgeEvent(
        sequence=5,
        error=pb.EdgeError(subsystem=pb.SUBSYSTEM_MIC, code="MIC_LOST", message="[gone]"),
    )
    assert event_line(EventFrame(error, 0)).plain == "#5      error        MIC MIC_LOST: [gone]"
    diagnostics = pb.EdgeEvent(
        sequence=6,
        diagnostics=pb.EdgeDiagnostics(
            can_health=[pb.CanBusHealth(errors=2, bus_offs=1), pb.CanBusHealth(errors=3)],
            onnx_avg_ms=1.25,
            onnx_max_ms=4.5,
            controller="cloud",
            ble_connected=True,
        ),
    )
    assert event_line(EventFrame(diagnostics, 0)).plain == (
        "#6      diagnostics  controller cloud  onnx 1.25/4.50 ms avg/max"
        "  CAN errors 5 bus-offs 1  [ble]"
    )
    assert event_line(EventFrame(pb.EdgeEvent(sequence=8), 0)).plain == "#8      empty"
