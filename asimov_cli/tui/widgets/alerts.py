"""The alerts panel: active alerts critical first, recently cleared ones fading, error_flags."""

from __future__ import annotations

from collections.abc import Hashable

from rich.text import Text

from asimov_cli.model.active_alerts import ActiveAlert
from asimov_cli.model.alerts import FaultSummary, Severity, severity_name
from asimov_cli.tui.board import Board
from asimov_cli.tui.readings import ClearedAlert
from asimov_cli.tui.widgets.panel import MUTED_STYLE, BoardPanel, age, safe

SEVERITY_STYLE: dict[Severity, str] = {
    Severity.CRITICAL: "bold red",
    Severity.WARNING: "yellow",
    Severity.INFO: "dim",
}
SEVERITY_LABEL: dict[str, str] = {"CRITICAL": "CRIT", "WARNING": "WARN", "INFO": "INFO"}
FADE_STYLES = ("grey70", "grey50", "grey35")
"""Cleared alerts get dimmer as they age, over the board's `fade_s`."""


def _severity(alert: ActiveAlert) -> str:
    name = severity_name(alert.severity)
    return SEVERITY_LABEL[name] if name is not None else f"SEV{alert.severity}"


def _active_for(active_us: int | None) -> str:
    return age(None if active_us is None else active_us / 1e6, tenths=False)


def _ago(seconds: float) -> str:
    return age(seconds, tenths=False)


class AlertsPanel(BoardPanel):
    """Active alerts with source, value/threshold and age; cleared ones; decoded error_flags."""

    PANEL_ID = "alerts"
    TITLE = "Alerts"
    REFRESH_S = 1.0  # ages; a raised or cleared alert is urgent

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        active = tuple((a.key, a.severity, a.first_set_us) for a in board.alerts)
        cleared = tuple(c.alert.key for c in board.cleared_alerts(now_mono))
        faults = None if board.faults is None else board.faults.value
        return (board.latest is None, active, cleared, faults)

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        active = tuple((a.value, a.threshold, _active_for(a.active_us)) for a in board.alerts)
        cleared = tuple(
            (self._fade(board, now_mono, c), _ago(now_mono - c.cleared_mono))
            for c in board.cleared_alerts(now_mono)
        )
        return (active, cleared)

    def _build(self, board: Board, now_mono: float) -> Text:
        out = Text()
        if board.latest is None:
            return out.append("waiting for telemetry", style=MUTED_STYLE)
        alerts = board.alerts
        if not alerts:
            out.append("no active alerts", style="green")
        for number, alert in enumerate(alerts):
            if number:
                out.append("\n")
            style = SEVERITY_STYLE[alert.level]
            label_style = style + " reverse" if alert.critical else style
            out.append(f"{_severity(alert):<4}", style=label_style)
            out.append(" ")
            out.append_text(safe(alert.name, style))
            out.append(" ")
            out.append_text(safe(alert.source))
            out.append(f" {alert.value}/{alert.threshold}")
            out.append(f" for {_active_for(alert.active_us)}", style=MUTED_STYLE)
        for cleared in board.cleared_alerts(now_mono):
            self._cleared_line(board, now_mono, cleared, out)
        if board.faults is not None:
            out.append("\n")
            out.append_text(faults_text(board.faults))
        return out

    def _fade(self, board: Board, now_mono: float, cleared: ClearedAlert) -> str:
        share = (now_mono - cleared.cleared_mono) / board.fade_s if board.fade_s > 0 else 1.0
        step = min(len(FADE_STYLES) - 1, max(0, int(share * len(FADE_STYLES))))
        return FADE_STYLES[step]

    def _cleared_line(
        self, board: Board, now_mono: float, cleared: ClearedAlert, out: Text
    ) -> None:
        style = self._fade(board, now_mono, cleared)
        alert = cleared.alert
        out.append("\n")
        out.append("OK   ", style=style)
        out.append_text(safe(alert.name, style))
        out.append(" ", style=style)
        out.append_text(safe(alert.source, style))
        out.append(f" cleared {_ago(now_mono - cleared.cleared_mono)} ago", style=style)


def faults_text(faults: FaultSummary) -> Text:
    """The decoded sticky error_flags word, e.g. `error_flags 0x00000005: DAMP latched, ...`."""
    text = Text(f"error_flags 0x{faults.value:08x}", style="" if faults.value else MUTED_STYLE)
    if not faults.value:
        return text
    parts = (["DAMP latched"] if faults.damp_latched else []) + list(faults.faults)
    text.append(": ")
    text.append_text(safe(", ".join(parts) or "unknown bits", "bold red"))
    return text
