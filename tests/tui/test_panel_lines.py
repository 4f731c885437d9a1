"""A repaint redraws only the lines of a panel that changed: what changed is on screen at once,
and the screen is what a whole redraw would show, line by line and colour by colour."""

from __future__ import annotations

import io
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.text import Text
from textual.app import App, ComposeResult
from textual.pilot import Pilot
from textual.visual import Visual, visualize

from asimov_cli.model.state import EventFrame
from asimov_cli.tui.app import DashboardApp
from asimov_cli.tui.board import Board
from asimov_cli.tui.widgets import AlertsPanel, BoardPanel, LinkPanel, ModePanel
from asimov_cli.tui.widgets.lines import PanelLines, line_key
from asimov_cli.tui.widgets.panel import Lines
from asimov_cli.wire import edge_cloud_pb2 as pb

sys.path.insert(0, str(Path(__file__).parents[1] / "unit"))
from frames import WALL_US, frame  # tests/unit's hand-made frames

SIZE = (120, 40)


def screen_ansi(app: App[Any]) -> str:
    """The screen as a terminal would show it, colours and all (ANSI codes)."""
    console = Console(
        width=app.size.width, file=io.StringIO(), record=True, color_system="truecolor"
    )
    console.print(app.screen._compositor.render_update(full=True))
    return console.export_text(styles=True)


def screen_text(app: App[Any]) -> str:
    """The screen as plain text."""
    console = Console(width=app.size.width, file=io.StringIO(), record=True)
    console.print(app.screen._compositor.render_update(full=True))
    return console.export_text()


def rows_of(app: DashboardApp, panel: type[BoardPanel]) -> list[str]:
    """The screen rows inside `panel`'s border, as plain text."""
    screen = screen_text(app).splitlines()
    region = app.query_one(panel).content_region
    return [row[region.x : region.right] for row in screen[region.y : region.bottom]]


async def drawn_as_a_whole_redraw_draws(app: App[Any], pilot: Pilot[Any]) -> None:
    """What is on screen now equals the screen after every panel is redrawn whole."""
    await pilot.pause()
    shown = screen_ansi(app)
    for panel in app.query(BoardPanel):
        panel.refresh()
    await pilot.pause()
    assert screen_ansi(app) == shown


async def test_a_mode_change_an_alert_and_a_stale_link_are_drawn_at_the_next_repaint() -> None:
    board, now = Board(), [0.1]
    board.add_telemetry(frame(1, 0.0, fw_mode=pb.FW_MODE_STAND, joint_temp=[35.0] * 25))
    app = DashboardApp(None, board, None, clock=lambda: now[0])
    async with app.run_test(size=SIZE) as pilot:
        await pilot.pause()
        mode_rows = rows_of(app, ModePanel)
        assert "STAND" in mode_rows[0]
        assert rows_of(app, AlertsPanel)[0].startswith("no active alerts")
        link_rows = rows_of(app, LinkPanel)

        # The mode and an alert change 0.2 s later: no REFRESH_S holds them back.
        hot = pb.FirmwareAlert(id=17, severity=1, value=85, threshold=80, source_id=9)
        board.add_telemetry(frame(2, 0.2, fw_mode=pb.FW_MODE_DAMP, active_alerts=[hot]))
        now[0] = 0.3
        app.repaint()
        await pilot.pause()
        mode = rows_of(app, ModePanel)
        assert "DAMP" in mode[0] and "STAND" not in mode[0]
        assert mode[1:] == mode_rows[1:]  # the other rows as they were
        assert " 85/80 " in rows_of(app, AlertsPanel)[0]
        await drawn_as_a_whole_redraw_draws(app, pilot)

        # No frame for 0.6 s: the badge says STALE, and the rest of the panel is redrawn
        # in its colours even where the characters are the same.
        now[0] = 0.8
        app.repaint()
        await pilot.pause()
        assert "STALE" in rows_of(app, LinkPanel)[0] and "FRESH" in link_rows[0]
        await drawn_as_a_whole_redraw_draws(app, pilot)

        # A second alert: a line more, so the panel grows and both are on screen.
        warm = pb.FirmwareAlert(id=2, severity=0, value=75, threshold=70, source_id=3)
        board.add_telemetry(frame(3, 0.9, fw_mode=pb.FW_MODE_DAMP, active_alerts=[hot, warm]))
        now[0] = 1.0
        app.repaint()
        await pilot.pause()
        alerts = rows_of(app, AlertsPanel)
        assert {" 85/80 " in row for row in alerts[:2]} == {True, False}
        assert {" 75/70 " in row for row in alerts[:2]} == {True, False}
        await drawn_as_a_whole_redraw_draws(app, pilot)


async def test_each_line_is_drawn_as_textual_draws_the_whole_text() -> None:
    board = Board()
    alert = pb.FirmwareAlert(id=17, severity=1, value=85, threshold=80, source_id=9)
    board.add_telemetry(frame(1, 0.0, active_alerts=[alert], error_flags=1))
    diagnostics = pb.EdgeDiagnostics(
        onnx_avg_ms=1.5, onnx_max_ms=9.5, controller="cloud", can_health=[pb.CanBusHealth()]
    )
    board.add_event(EventFrame(pb.EdgeEvent(diagnostics=diagnostics), WALL_US), at_mono=0.0)
    change = pb.ControllerEvent(previous="", current="cloud", reason="take over")
    board.add_event(EventFrame(pb.EdgeEvent(controller=change), WALL_US), at_mono=0.0)
    board.note_mode_command("STAND", 41, 0.0)
    app = DashboardApp(None, board, None, clock=lambda: 0.2)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.pause()
        for panel in app.query(BoardPanel):
            text = panel.content
            assert isinstance(text, Text)
            width = panel.size.width
            whole = Visual.to_strips(
                panel, visualize(panel, text, markup=False), width, None, panel.visual_style
            )
            assert [panel.render_line(y) for y in range(len(whole))] == whole, panel.id


class TextPanel(BoardPanel):
    """A panel that shows whatever text it is given."""

    TITLE = "Text"

    def __init__(self) -> None:
        super().__init__(id="text")
        self.text = Text()

    def _view_key(self, board: Board, now_mono: float) -> object:
        return self.text

    def _build(self, board: Board, now_mono: float) -> Text:
        return self.text


class TextApp(App[None]):
    def compose(self) -> ComposeResult:
        yield TextPanel()


def odd_text(word: str, style: str) -> Text:
    """Lines of every kind: styled, overlapping spans, wrapped, empty, a tab, a wide character."""
    text = Text("plain ", style="italic")
    text.append(word, style=style).append(" end")
    text.append("\n" + "a long line that wraps " * 4 + word, style="yellow")
    text.append("\n\ntab\there ").append("全角", style="bold")
    text.stylize("underline", 2, 12)
    return text.append(f"\nlast {word}")


async def test_wrapped_empty_and_wide_lines_are_drawn_as_textual_draws_them() -> None:
    app = TextApp()
    async with app.run_test(size=(40, 20)) as pilot:
        panel = app.query_one(TextPanel)
        for at, (word, style) in enumerate((("one", "red"), ("two", "red"), ("two", "bold"))):
            panel.text = odd_text(word, style)
            panel.show(Board(), float(at))
            await pilot.pause()
            width = panel.size.width
            whole = Visual.to_strips(
                panel, visualize(panel, panel.text, markup=False), width, None, panel.visual_style
            )
            assert [panel.render_line(y) for y in range(len(whole))] == whole
            rows = screen_text(app).splitlines()  # the panel has no border here
            assert rows[0].startswith(f"plain {word} end") and rows[3].startswith(
                f"that wraps {word}"
            )
            assert rows[5].startswith("tab     here 全角") and rows[6].startswith(f"last {word}")
            await drawn_as_a_whole_redraw_draws(app, pilot)


def test_the_rows_that_changed_are_those_whose_text_or_style_changed() -> None:
    lines = PanelLines()
    assert lines.replace(Text("mode STAND\nseq 1")) is None  # the first text: all of it
    assert lines.replace(Text("mode STAND\nseq 2")) == [1]
    assert lines.replace(Text("mode STAND\nseq 2")) == []
    assert lines.replace(Text("mode STAND\nseq 2", style="red")) == [0, 1]  # same characters
    assert lines.replace(Text("mode ").append("STAND", "bold").append("\nseq 2")) == [0, 1]
    assert lines.replace(Text("mode ").append("STAND", "bold cyan").append("\nseq 2")) == [0]
    assert lines.replace(Text("mode DAMP\nseq 2\nnew")) is None  # a line more


def test_a_builders_lines_are_those_its_text_splits_into() -> None:
    def keys(lines: list[Text]) -> list[object]:
        return [line_key(line) for line in lines]

    for newline in ("\n", "\nbold heading"):  # a newline of its own, or inside a piece
        out = Lines(no_wrap=True, overflow="crop")
        out.add("joint", "bold")
        out.add(" pos")
        out.add(newline)
        out.add("L_Knee", "underline")
        out.add_text(Text(" 0.5", style="red"))
        out.add("\n")
        out.add("\n")
        out.add("last", "dim")
        text = out.text()
        assert keys(out.lines()) == keys(list(text.split("\n", allow_blank=True)))
