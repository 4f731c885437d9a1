"""The mode panel: the firmware mode and since when, our last mode command, the controller."""

from __future__ import annotations

from collections.abc import Hashable

from rich.text import Text

from asimov_cli.model.modes import RobotMode
from asimov_cli.tui.board import Board
from asimov_cli.tui.widgets.panel import LABEL_STYLE, MUTED_STYLE, BoardPanel, age, safe

MODE_STYLE: dict[RobotMode, str] = {
    RobotMode.MOVE: "bold green",
    RobotMode.STAND: "bold cyan",
    RobotMode.DAMP: "bold yellow",
    RobotMode.FAULT_DAMP: "bold red",
    RobotMode.UNKNOWN: "bold magenta",
}
"""MOVE drives, STAND holds, DAMP is limp (a free-standing robot falls), FAULT_DAMP is limp on
a fault (the SDK protocol's), UNKNOWN is news."""

_LABEL_WIDTH = 6


def _ago(seconds: float) -> str:
    return age(seconds, tenths=False)


def _label(out: Text, name: str, *, first: bool = False) -> None:
    out.append(("" if first else "\n") + f"{name:<{_LABEL_WIDTH}}", style=LABEL_STYLE)


class ModePanel(BoardPanel):
    """The firmware mode by name and when it changed; the last mode command and controller."""

    PANEL_ID = "mode"
    TITLE = "Mode"
    REFRESH_S = 1.0

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        return (
            board.fw_mode_number,
            board.mode_changed_mono,
            board.mode_command,
            board.controller,
            board.controller_event,
        )

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        return tuple(
            None if at is None else _ago(now_mono - at)
            for at in (
                board.mode_changed_mono,
                None if board.mode_command is None else board.mode_command.at_mono,
                None if board.controller_event is None else board.controller_event.at_mono,
            )
        )

    def _build(self, board: Board, now_mono: float) -> Text:
        out = Text()
        _label(out, "mode", first=True)
        mode = board.mode
        if mode is None:
            out.append("waiting for telemetry", style=MUTED_STYLE)
        else:
            name = str(mode)
            if mode is RobotMode.UNKNOWN:
                name = f"UNKNOWN ({board.fw_mode_number})"
            out.append(f" {name} ", style=MODE_STYLE[mode] + " reverse")
            changed = board.mode_changed_mono
            since = "since connect" if changed is None else f"since {_ago(now_mono - changed)}"
            out.append(f"  {since}", style=MUTED_STYLE)
        _label(out, "sent")
        command = board.mode_command
        if command is None:
            out.append("no mode command from here", style=MUTED_STYLE)
        else:
            out.append(f"{command.mode}", style=LABEL_STYLE)
            out.append(f" seq {command.sequence}, {_ago(now_mono - command.at_mono)} ago")
        _label(out, "ctrl")
        if board.controller is None:
            out.append("unknown", style=MUTED_STYLE)
        elif not board.controller:
            out.append("none", style=MUTED_STYLE)
        else:
            out.append_text(safe(board.controller))
        event = board.controller_event
        if event is not None:
            _label(out, "")
            out.append_text(safe(event.previous or "none"))
            out.append(" → ")
            out.append_text(safe(event.current or "none"))
            if event.reason:
                out.append(" (")
                out.append_text(safe(event.reason))
                out.append(")")
            out.append(f" {_ago(now_mono - event.at_mono)} ago", style=MUTED_STYLE)
        return out
