"""Human views of `asimov alerts`: the active-alert table, change lines and the catalog.

Everything is Rich `Text` (never markup strings), and every string that could
come from the robot goes through `escape_control`; the console decides about
colour (NO_COLOR, not a terminal).
"""

from __future__ import annotations

from datetime import datetime

from rich.console import Group, RenderableType
from rich.table import Table
from rich.text import Text

from asimov_cli.commands.tail_view import SEVERITY_STYLE
from asimov_cli.model.active_alerts import ActiveAlert, AlertChange
from asimov_cli.model.alerts import AlertInfo, FaultSummary, severity_name
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.model.text import escape_control

_CHANGE_LABEL = {
    "active": "active",
    "raised": "raised",
    "cleared": "cleared",
    "error_flags": "flags",
}
_CHANGE_STYLE = {"raised": "bold", "cleared": "green", "error_flags": "bold red"}


def safe(text: str, style: str = "") -> Text:
    """Robot- or room-sourced text as Rich Text, with control characters escaped."""
    return Text(escape_control(text), style=style)


def severity_text(alert: ActiveAlert, width: int = 0) -> Text:
    """`critical`, `warning`, `info`, or `severity <n>` for a number the catalog does not define.

    Coloured by the severity to act on: the one sent, or the catalog's class for the id.
    """
    name = severity_name(alert.severity)
    label = name.lower() if name is not None else f"severity {alert.severity}"
    return Text(f"{label:<{width}}", style=SEVERITY_STYLE[alert.level])


def duration(active_us: int | None) -> str:
    """`4.2 s`, `3 min 07 s`, `2 h 05 min`, or `unknown`."""
    if active_us is None:
        return "unknown"
    seconds = active_us / 1e6
    if seconds < 60:
        return f"{seconds:.1f} s"
    whole = int(seconds)
    if whole < 3600:
        return f"{whole // 60} min {whole % 60:02d} s"
    return f"{whole // 3600} h {whole % 3600 // 60:02d} min"


def faults_text(faults: FaultSummary) -> Text:
    """The decoded error_flags word: DAMP latched and the critical faults it holds."""
    text = Text(f"error_flags 0x{faults.value:08x}: ")
    if not faults.value:
        return text.append("none")
    parts = []
    if faults.damp_latched:
        parts.append("DAMP latched")
    if faults.faults:
        parts.append("critical faults " + ", ".join(faults.faults))
    return text.append("; ".join(parts) or "unknown bits", style="bold red")


def snapshot(frame: TelemetryFrame, alerts: list[ActiveAlert], faults: FaultSummary) -> Group:
    """A header line, a table of the active alerts (when any) and the error_flags line."""
    critical = sum(alert.critical for alert in alerts)
    if alerts:
        head = Text(f"{len(alerts)} active alert{'s' if len(alerts) != 1 else ''}")
        if critical:
            head.append(f", {critical} critical", style="bold red")
    else:
        head = Text("no active alerts", style="green")
    head.append(f" (telemetry #{frame.sequence}, mode {frame.mode})")
    parts: list[RenderableType] = [head]
    if alerts:
        table = Table(box=None, pad_edge=False, header_style="bold")
        for column in ("SEVERITY", "ALERT", "SOURCE", "VALUE/THRESHOLD"):
            table.add_column(column, no_wrap=True)
        table.add_column("ACTIVE", no_wrap=True, justify="right")  # no trailing padding
        for alert in alerts:
            table.add_row(
                severity_text(alert),
                safe(alert.name),
                safe(alert.source),
                Text(f"{alert.value}/{alert.threshold}"),
                Text(duration(alert.active_us)),
            )
        parts.append(table)
    parts.append(faults_text(faults))
    return Group(*parts)


def clock(received_us: int) -> str:
    """Local wall-clock time of day with milliseconds."""
    return datetime.fromtimestamp(received_us / 1e6).strftime("%H:%M:%S.%f")[:-3]


def change_line(change: AlertChange, frame: TelemetryFrame) -> Text:
    """One `--watch` line: time, what changed, and the alert or the new error_flags."""
    text = Text(f"{clock(frame.received_us)}  ")
    label = _CHANGE_LABEL.get(change.kind, change.kind)
    text.append(f"{label:<8} ", style=_CHANGE_STYLE.get(change.kind, ""))
    alert = change.alert
    if alert is not None:
        text.append_text(severity_text(alert, 8))
        text.append(f"  {escape_control(alert.name)}  {escape_control(alert.source)}")
        text.append(f"  {alert.value}/{alert.threshold}")
        if change.kind == "cleared":
            text.append(f"  after {duration(alert.active_us)}")
        else:
            text.append(f"  active {duration(alert.active_us)}")
    elif change.faults is not None:
        text.append_text(faults_text(change.faults))
    return text


def catalog_lines(entries: tuple[AlertInfo, ...]) -> list[Text]:
    """A header and one line per catalog alert: id, name, severity, description."""
    width = max(len(entry.name) for entry in entries)
    lines = [Text(f"{'ID':>3}  {'NAME':<{width}}  {'SEVERITY':<8}  DESCRIPTION", style="bold")]
    for entry in entries:
        line = Text(f"{entry.id:>3}  {escape_control(entry.name):<{width}}  ")
        line.append(f"{entry.severity.name.lower():<8}", style=SEVERITY_STYLE[entry.severity])
        line.append(f"  {escape_control(entry.description)}")
        lines.append(line)
    return lines
