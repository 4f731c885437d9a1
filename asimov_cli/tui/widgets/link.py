"""The link panel: how fresh the telemetry is, its rate, sequence gaps and the robot's timing."""

from __future__ import annotations

from collections.abc import Hashable

from rich.text import Text

from asimov_cli.model.state import LinkHealth
from asimov_cli.tui.board import Board
from asimov_cli.tui.widgets.panel import LABEL_STYLE, MUTED_STYLE, BoardPanel, age, number

BADGE: dict[LinkHealth, tuple[str, str]] = {
    LinkHealth.WAITING: (" WAITING ", "bold reverse"),
    LinkHealth.FRESH: (" FRESH ", "bold green"),
    LinkHealth.STALE: (" STALE ", "bold black on yellow"),
    LinkHealth.LOST: (" LINK LOST ", "bold white on red"),
}
"""The health badge: the one thing on the panel to read at a glance."""

_LABEL_WIDTH = 8


def _label(out: Text, name: str) -> None:
    out.append(f"\n{name:<{_LABEL_WIDTH}}", style=LABEL_STYLE)


def _count(out: Text, name: str, value: int, style: str) -> None:
    out.append(f" {name} ")
    out.append(str(value), style=style if value else "")


class LinkPanel(BoardPanel):
    """Link health badge, age of the last frame, rate, sequence gaps, fw_age_ms, applied_cmd."""

    PANEL_ID = "link"
    TITLE = "Link"
    TRACKS_LINK = False  # the badge says it
    REFRESH_S = 0.5  # the health badge is urgent: not held back

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        return (board.health(now_mono), board.link.restarts)

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        rate = board.rate_hz(now_mono)
        return (
            board.version,
            board.health(now_mono),
            age(board.age_s(now_mono)),
            None if rate is None else round(rate, 1),
        )

    def _build(self, board: Board, now_mono: float) -> Text:
        health = board.health(now_mono)
        label, style = BADGE[health]
        out = Text(label, style=style)
        frame_age = board.age_s(now_mono)
        if frame_age is None:
            out.append("  no telemetry yet", style=MUTED_STYLE)
            return out
        out.append(f"  last {age(frame_age)} ago")
        rate = board.rate_hz(now_mono)
        out.append("  ")
        if rate is None:
            out.append("rate ?", style=MUTED_STYLE)
        else:
            out.append_text(number(rate, 5, 1))
            out.append(" Hz")
        link = board.link
        _label(out, "seq")
        latest = board.latest
        out.append(f"#{latest.sequence if latest is not None else '?'} ")
        _count(out, "lost", link.lost, "yellow")
        _count(out, "reord", link.reordered, "")
        _count(out, "dup", link.duplicates, "")
        if link.restarts:
            _count(out, "restarts", link.restarts, "bold yellow")
        _label(out, "fw_age")
        fw_age = board.fw_age_ms
        if fw_age is not None:
            out.append(f"{fw_age} ms")
        elif board.latest is not None and board.latest.state is not None:
            out.append("n/a (sdk protocol)", style=MUTED_STYLE)
        else:
            out.append("?")
        _label(out, "applied")
        applied = board.applied_cmd
        if applied is None:
            out.append("none yet", style=MUTED_STYLE)
        else:
            out.append(f"#{applied.seq} proc {applied.proc_us}µs age {applied.age_us / 1000:.1f}ms")
        return out
