"""Human-readable lines for `asimov tail`: one compact line per telemetry frame or event.

Rendered as Rich `Text` (never markup strings, so brackets in robot-sent text
stay literal), with every robot-sent string passed through `escape_control`;
the console decides about colour (NO_COLOR, not a terminal).
"""

from __future__ import annotations

import math

from rich.text import Text

from asimov_cli.model.alerts import (
    Severity,
    alert_source,
    describe_alert,
    describe_error_flags,
    severity_of,
)
from asimov_cli.model.joints import JOINT_NAMES
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import EventFrame, TelemetryFrame
from asimov_cli.model.text import escape_control
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io

_MODE_STYLE = {
    RobotMode.DAMP: "yellow",
    RobotMode.STAND: "cyan",
    RobotMode.MOVE: "green",
    RobotMode.FAULT_DAMP: "bold red",
}
SEVERITY_STYLE = {Severity.CRITICAL: "bold red", Severity.WARNING: "yellow", Severity.INFO: "blue"}
"""The style of each alert severity class, in every human view."""


class TelemetryView:
    """One line per frame: seq, mode, firmware age, gap, hottest motor, tilt, alerts, faults.

    When lines are thinned (a 200 Hz robot), the view still sees every frame
    (`observe`): a line's `dt` is the interval before that frame on the link,
    and `+N lost` the sequence numbers the link lost since the line before,
    never the frames left unprinted.
    """

    def __init__(self) -> None:
        self._last: TelemetryFrame | None = None
        self._gap_ms: float | None = None
        self._lost = 0

    def observe(self, frame: TelemetryFrame) -> None:
        """One frame received, printed or not: its interval and the sequence numbers it skips."""
        previous, self._last = self._last, frame
        if previous is None:
            return
        self._gap_ms = (frame.received_us - previous.received_us) / 1000
        self._lost += max(0, frame.message.sequence - previous.message.sequence - 1)

    def line(self, frame: TelemetryFrame) -> Text:
        """The human line for `frame`, the latest observed (observed here if it is not)."""
        if frame is not self._last:
            self.observe(frame)
        message = frame.message
        text = Text(f"#{message.sequence:<6} ")
        mode = frame.mode
        text.append(f"{mode:<5}", style=_MODE_STYLE.get(mode, "bold red"))
        state = frame.state
        if state is None:
            text.append(f"  fw_age {message.fw_age_ms}ms")
        elif (battery := robot_io.battery_of(state)) is not None:
            # The SDK protocol: no firmware age, a battery instead.
            text.append(f"  batt {battery.soc_percent:.0f}% {battery.voltage_v:.1f}V")
        if self._gap_ms is not None:
            text.append(f"  dt {self._gap_ms:.0f}ms")
            if self._lost > 0:
                text.append(f" (+{self._lost} lost)", style="yellow")
        self._lost = 0
        text.append(_hottest(message))
        text.append(_tilt(message))
        for alert in message.active_alerts:
            name = describe_alert(alert.id).name
            source = alert_source(alert.id, alert.source_id)
            # Styled by the severity the robot sent, or by the catalog's class for an unknown one.
            style = SEVERITY_STYLE[severity_of(alert.severity, alert.id)]
            text.append(f"  {name}({source} {alert.value}/{alert.threshold})", style=style)
        if message.error_flags:
            faults = describe_error_flags(message.error_flags)
            names = [*(["DAMP_LATCHED"] if faults.damp_latched else []), *faults.faults]
            text.append(f"  faults {','.join(names) or hex(faults.value)}", style="bold red")
        return text


def _hottest(message: pb.EdgeTelemetry) -> str:
    temps = list(message.joint_temp)
    if not temps:
        return "  temp -"
    index = max(range(len(temps)), key=temps.__getitem__)
    name = JOINT_NAMES[index] if index < len(JOINT_NAMES) else f"motor {index}"
    return f"  max {temps[index]:.1f}°C {name}"


def _tilt(message: pb.EdgeTelemetry) -> str:
    """Angle between the body's up axis and vertical, from the projected gravity vector."""
    gravity = list(message.imu_gravity)
    norm = math.sqrt(sum(g * g for g in gravity)) if len(gravity) == 3 else 0.0
    if norm == 0.0:
        return "  tilt -"
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, -gravity[2] / norm))))
    return f"  tilt {tilt:.1f}° gz {gravity[2]:+.2f}"


def event_line(event: EventFrame) -> Text:
    """The human line for one system event."""
    message = event.message
    kind = event.kind or "empty"
    text = Text(f"#{message.sequence:<6} ")
    if kind == "error":
        error = message.error
        text.append(f"{kind:<11}", style="bold red")
        code, detail = escape_control(error.code), escape_control(error.message)
        text.append(f"  {_subsystem(error.subsystem)} {code}: {detail}")
    elif kind == "diagnostics":
        diag = message.diagnostics
        errors = sum(bus.errors for bus in diag.can_health)
        bus_offs = sum(bus.bus_offs for bus in diag.can_health)
        flags = [
            name
            for name, on in (
                ("provisioned", diag.provisioned),
                ("cloud", diag.cloud_connected),
                ("ble", diag.ble_connected),
                ("camera", diag.camera_active),
                ("mic", diag.mic_active),
            )
            if on
        ]
        text.append(f"{kind:<11}", style="cyan")
        text.append(
            f"  controller {escape_control(diag.controller) or '-'}"
            f"  onnx {diag.onnx_avg_ms:.2f}/{diag.onnx_max_ms:.2f} ms avg/max"
            f"  CAN errors {errors} bus-offs {bus_offs}"
            f"  [{' '.join(flags)}]"
        )
    elif kind == "controller":
        change = message.controller
        text.append(f"{kind:<11}", style="magenta")
        previous, current = escape_control(change.previous), escape_control(change.current)
        reason = escape_control(change.reason)
        text.append(f"  {previous or '-'} -> {current or '-'} ({reason or '?'})")
    else:
        text.append(kind, style="dim")
    return text


def _subsystem(value: int) -> str:
    try:
        return pb.Subsystem.Name(value).removeprefix("SUBSYSTEM_")
    except ValueError:
        return f"SUBSYSTEM_{value}"
