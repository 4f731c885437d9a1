"""A panel's text as one Strip per line, so that a repaint redraws only the lines that changed.

Textual's Static redraws all of itself on any update: it converts the whole
Text, wraps every line and re-renders each one through the widget's styles,
borders and the compositor. Most of a panel stays the same from one repaint
to the next (labels, headings, the joints that did not move), so `PanelLines`
keeps each line with the Strip drawn for it and says which lines differ from
the last text; the panel marks only those dirty.

A line that fits the width is one row, drawn as Static draws it
(`LineDrawer`). A wider line (or one with a tab) is drawn by Textual itself,
wrapped into as many rows as Static gives it, at its own line number (which
the pieces' offsets carry). The panel uses Static's own drawing whenever the
text is selected or aligned other than left and top.
"""

from __future__ import annotations

from collections.abc import Hashable

from rich.cells import cell_len
from rich.text import Text
from textual.content import Content
from textual.strip import Strip
from textual.style import Style
from textual.visual import Visual
from textual.widget import Widget

from asimov_cli.tui.widgets.line_draw import LineDrawer


def line_key(line: Text) -> Hashable:
    """What a line shows: its characters, its spans and its base style (Text's == skips that)."""
    return (line.plain, tuple(line.spans), line.style)


class PanelLines:
    """One panel's current lines, what each one shows, and the rows drawn for each.

    `replace(text)` takes the panel's new text and returns the lines that
    changed. `rows(widget, width)` is how many rows each line takes;
    `strip(widget, y)` is row y, drawn once and then reused until its line
    changes, the widget's style changes or `forget_strips()`.
    """

    def __init__(self) -> None:
        self.lines: list[Text] = []
        self._keys: list[Hashable] = []
        self._cells: list[int] = []
        self._drawn: list[list[Strip] | None] = []
        self._rows: list[int | None] = []
        self._rows_width = 0
        self._row_lines: list[tuple[int, int]] | None = None
        self._style: Style | None = None
        self._drawer = LineDrawer()

    def replace(self, text: Text, lines: list[Text] | None = None) -> list[int] | None:
        """Take the new text (and its `lines`, when the caller has them split already).

        Returns the lines whose content changed, or None if the line count did.
        """
        if lines is None:
            lines = list(text.split("\n", allow_blank=True))
        keys = [line_key(line) for line in lines]
        changed: list[int] | None = None
        if len(keys) == len(self._keys):
            changed = [
                y for y, (key, was) in enumerate(zip(keys, self._keys, strict=True)) if key != was
            ]
            for y in changed:
                self._drawn[y] = None
                self._rows[y] = None
        else:
            self._drawn = [None] * len(lines)
            self._rows = [None] * len(lines)
        if changed != []:
            self._row_lines = None
        self.lines, self._keys = lines, keys
        self._cells = [cell_len(line.plain) for line in lines]
        return changed

    def rows(self, widget: Widget, width: int) -> list[int]:
        """How many rows each line takes at `width` cells, as Static wraps it."""
        if width != self._rows_width:
            self._rows_width, self._rows, self._row_lines = width, [None] * len(self.lines), None
        rows = self._rows
        for y, count in enumerate(rows):
            if count is None:
                line = self.lines[y]
                fits = self._cells[y] <= width and "\t" not in line.plain
                if fits:
                    rows[y] = 1
                else:  # as Widget.get_content_height asks it (its styles are the rules map)
                    content = Content.from_rich_text(line)
                    rows[y] = content.get_height(widget.styles, width)  # type: ignore[arg-type]
                self._row_lines = None
        return rows  # type: ignore[return-value]  # none is None any more

    def forget_strips(self) -> None:
        """Draw every line again (the widget was redrawn whole, e.g. after a style change)."""
        self._drawn = [None] * len(self.lines)

    def strip(self, widget: Widget, y: int) -> Strip:
        """Row `y` of the content, drawn over the widget's visual style as Static draws it."""
        style = widget.visual_style
        if style != self._style:
            self._style = style
            self._drawer.clear()
            self.forget_strips()
        width = widget.size.width
        rows = self.rows(widget, width)
        if self._row_lines is None:
            self._row_lines = [
                (line, row) for line, count in enumerate(rows) for row in range(count)
            ]
        if y >= len(self._row_lines):
            return Strip.blank(width, style.rich_style)
        index, row = self._row_lines[y]
        drawn = self._drawn[index]
        if drawn is None:
            drawn = self._drawn[index] = self._draw(widget, index, style, width)
        return drawn[row]

    def _draw(self, widget: Widget, index: int, style: Style, width: int) -> list[Strip]:
        line = self.lines[index]
        if self._cells[index] <= width and "\t" not in line.plain:
            return [self._drawer.draw(line, index, style, widget.app)]
        # Textual wraps it, drawn after `index` empty lines: its pieces then carry
        # their own line number, as in Static's drawing of the whole text.
        content = Content("\n" * index) + Content.from_rich_text(line)
        return Visual.to_strips(widget, content, width, None, style)[index:]
