"""The teleop panel: the speed scale and caps, what is being sent, and the latest banner."""

from __future__ import annotations

from collections.abc import Hashable

from rich.text import Text

from asimov_cli.tui.board import Board, TeleopView
from asimov_cli.tui.widgets.panel import LABEL_STYLE, MUTED_STYLE, BoardPanel, number, safe

BANNER_STYLE: dict[str, str] = {
    "info": "bold cyan",
    "warning": "bold black on yellow",
    "error": "bold white on red",
}
_LABEL_WIDTH = 6
_AXES = ("vx", "vy", "vyaw")


def _label(out: Text, name: str) -> None:
    out.append(f"\n{name:<{_LABEL_WIDTH}}", style=LABEL_STYLE)


def _velocity(
    out: Text, values: tuple[float, float, float], style: str = "", *, sign: bool = True
) -> None:
    for index, (axis, value) in enumerate(zip(_AXES, values, strict=True)):
        out.append(f"{' ' if index else ''}{axis} ", style=MUTED_STYLE)
        out.append_text(number(value, 6, 2, style, sign=sign, pad=False))


class TeleopPanel(BoardPanel):
    """What the keyboard teleop does: scale, caps, held velocity, release mode, last sent."""

    PANEL_ID = "teleop"
    TITLE = "Teleop"
    TRACKS_LINK = False

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        return board.teleop

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        return None

    def _build(self, board: Board, now_mono: float) -> Text:
        view: TeleopView = board.teleop
        out = Text()
        if not view.enabled:
            out.append(" VIEW ONLY ", style="bold reverse")
            out.append("  command keys are off", style=MUTED_STYLE)
        else:
            out.append(f"{'speed':<{_LABEL_WIDTH}}", style=LABEL_STYLE)
            out.append_text(number(view.speed_scale * 100, 3, 0))
            out.append("% ")
            caps = (
                view.limits[0] * view.speed_scale,
                view.limits[1] * view.speed_scale,
                view.limits[2] * view.speed_scale,
            )
            out.append("max ", style=MUTED_STYLE)
            _velocity(out, caps, sign=False)
            _label(out, "held")
            if view.held is None:
                out.append("idle", style=MUTED_STYLE)
            else:
                _velocity(out, view.held, "bold")
            _label(out, "keys")
            out.append_text(safe(view.release_mode))
            if view.last_sent:
                _label(out, "last")  # a line of its own: sequences are 10 digits
                out.append_text(safe(view.last_sent))
        if view.banner:
            out.append("\n")
            out.append_text(safe(view.banner, BANNER_STYLE.get(view.banner_level, "bold")))
        return out
