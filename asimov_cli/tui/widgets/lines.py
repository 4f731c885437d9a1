"""A panel's text as one Strip per line, so that a repaint redraws only the lines that changed.

Textual's Static redraws all of itself on any update: it converts the whole
Text, wraps every line and re-renders each one through the widget's styles,
borders and the compositor. Most of a panel stays the same from one repaint
to the next (labels, headings, the joints that did not move), so `PanelLines`
keeps each line with the Strip drawn for it and says which lines differ from
the last text; the panel marks only those dirty.

A line is drawn as Static draws it: `Content.from_rich_text`, `Content.render`
over the widget's visual style, and each piece's Rich style with its offset
(which text selection reads). This holds only for a line that fits the width
unwrapped, left-aligned and with no selection; `drawable` says when it does,
and the panel falls back to Static's own drawing otherwise.
"""

from __future__ import annotations

from collections.abc import Hashable

from rich.cells import cell_len
from rich.segment import Segment
from rich.style import Style as RichStyle
from rich.text import Text
from textual.content import Content
from textual.strip import Strip
from textual.style import Style

MAX_CACHED_STYLES = 4096
"""Rich styles kept per panel (one per style, column and row drawn); more and it starts over."""


def line_key(line: Text) -> Hashable:
    """What a line shows: its characters, its spans and its base style (Text's == skips that)."""
    return (line.plain, tuple(line.spans), line.style)


class PanelLines:
    """One panel's current lines, what each one shows, and the Strip drawn for each.

    `replace(text)` takes the panel's new text and returns the rows that
    changed. `strip(y, style)` is row y drawn over the widget's visual style,
    drawn once and then reused until that row changes or the style does.
    """

    def __init__(self) -> None:
        self.lines: list[Text] = []
        self.widest = 0
        """The widest line, in terminal cells."""
        self.has_tab = False
        self._keys: list[Hashable] = []
        self._cells: list[int] = []
        self._strips: list[Strip | None] = []
        self._style: Style | None = None
        self._rich_styles: dict[tuple[Style, int, int], RichStyle] = {}

    def replace(self, text: Text) -> list[int] | None:
        """Take the new text; the rows whose content changed, or None if the line count did."""
        lines = list(text.split("\n", allow_blank=True))
        keys = [line_key(line) for line in lines]
        changed: list[int] | None = None
        if len(keys) == len(self._keys):
            changed = [
                y for y, (key, was) in enumerate(zip(keys, self._keys, strict=True)) if key != was
            ]
            for y in changed:
                self._strips[y] = None
        else:
            self._strips = [None] * len(lines)
        self.lines, self._keys = lines, keys
        self._cells = [cell_len(line.plain) for line in lines]
        self.widest = max(self._cells)
        self.has_tab = "\t" in text.plain
        return changed

    def fits(self, width: int) -> bool:
        """True when every line is drawn on one row of `width` cells, as it is."""
        return bool(self.lines) and self.widest <= width and not self.has_tab

    def shape(self, width: int) -> Hashable:
        """What the panel's height at `width` depends on: the line count, and each wrapped line."""
        if self.has_tab:
            return (width, tuple(self._cells))
        return (
            width,
            len(self._cells),
            tuple((y, n) for y, n in enumerate(self._cells) if n > width),
        )

    def forget_strips(self) -> None:
        """Draw every line again (the widget was redrawn whole, e.g. after a style change)."""
        self._strips = [None] * len(self.lines)

    def strip(self, y: int, style: Style) -> Strip:
        """Row `y` drawn over `style` (the widget's visual style), as Static draws it."""
        if style != self._style:
            self._style = style
            self._rich_styles.clear()
            self.forget_strips()
        strip = self._strips[y]
        if strip is None:
            strip = self._strips[y] = self._draw(self.lines[y], y, style)
        return strip

    def _draw(self, line: Text, y: int, base: Style) -> Strip:
        content = Content.from_rich_text(line)
        rich_styles = self._rich_styles
        if len(rich_styles) > MAX_CACHED_STYLES:
            rich_styles.clear()
        segments = []
        x = 0
        for piece, style in content.render(base, end=""):
            key = (style, x, y)
            rich_style = rich_styles.get(key)
            if rich_style is None:
                rich_style = rich_styles[key] = (base + style).rich_style_with_offset(x, y)
            segments.append(Segment(piece, rich_style))
            x += len(piece)
        return Strip(segments, content.cell_length)
