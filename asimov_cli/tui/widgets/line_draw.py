"""One line of Rich Text drawn as Textual's Static draws it, with what it converted kept.

Static converts a Rich Text to Textual's Content (each span's style parsed and
converted), renders it over the widget's visual style, and gives every piece
a Rich style carrying its offset (text selection reads it). Done afresh for
every line of every repaint, that conversion is most of what drawing a
changed line costs. `LineDrawer` does the same steps on the Rich Text
directly and keeps each converted span style, and each piece's final style
by its column and row, so that a redrawn line whose styles sit where they
sat before costs a few dictionary lookups.

The result is what `Content.from_rich_text(line)` then `Content.render`
would give, piece for piece (tests/tui/test_panel_lines.py checks it against
Textual's own drawing of every panel). Lines this does not cover (empty, or
with characters Content would strip) are drawn by Content itself.
"""

from __future__ import annotations

from collections.abc import Hashable
from itertools import pairwise

from rich.segment import Segment
from rich.style import Style as RichStyle
from rich.text import Text
from textual.app import App
from textual.content import Content
from textual.strip import Strip
from textual.style import Style

MAX_CACHED_STYLES = 4096
"""Final styles kept (one per style, column and row drawn); more and the cache starts over."""

_TEXT_STYLE = "text"  # marks a line's own style: it is parsed as Content parses it
_SPAN_STYLE = "span"


class LineDrawer:
    """Draws lines over one widget style; `clear()` when that style (or the theme) changes."""

    def __init__(self) -> None:
        self._converted: dict[tuple[str, str | RichStyle], Style] = {}
        self._final: dict[Hashable, RichStyle] = {}

    def clear(self) -> None:
        """Forget every converted style."""
        self._converted.clear()
        self._final.clear()

    def draw(self, line: Text, y: int, base: Style, app: App[object]) -> Strip:
        """Row `y`: `line` over `base` (the widget's visual style), as Static draws it in `app`."""
        plain = line.plain
        if not plain or not plain.isprintable():
            return self._draw_with_content(line, y, base)
        styles: list[tuple[str, str | RichStyle]] = []
        starts: list[int] = []
        ends: list[int] = []
        if line.style:
            styles.append((_TEXT_STYLE, line.style))
            starts.append(0)
            ends.append(len(plain))
        for span in line.spans:
            styles.append((_SPAN_STYLE, span.style))
            starts.append(span.start)
            ends.append(span.end)
        cuts = sorted({0, len(plain), *starts, *ends})
        final = self._final
        if len(final) > MAX_CACHED_STYLES:
            final.clear()
        segments = []
        for x, next_x in pairwise(cut for cut in cuts if cut <= len(plain)):
            active = tuple(
                style
                for style, start, end in zip(styles, starts, ends, strict=True)
                if start <= x < end
            )
            key = (active, x, y)
            rich_style = final.get(key)
            if rich_style is None:
                rich_style = final[key] = self._style_of(active, x, y, base, app)
            segments.append(Segment(plain[x:next_x], rich_style))
        return Strip(segments, line.cell_len)

    def _style_of(
        self,
        active: tuple[tuple[str, str | RichStyle], ...],
        x: int,
        y: int,
        base: Style,
        app: App[object],
    ) -> RichStyle:
        # Content.render combines the widget's style with every span over the
        # piece, lowest first; Static's line adds the widget's style once more.
        combined = base
        for style in active:
            combined = combined + self._convert(style, app)
        return (base + combined).rich_style_with_offset(x, y)

    def _convert(self, style: tuple[str, str | RichStyle], app: App[object]) -> Style:
        converted = self._converted.get(style)
        if converted is None:
            converted = self._converted[style] = _textual_style(*style, app)
        return converted

    @staticmethod
    def _draw_with_content(line: Text, y: int, base: Style) -> Strip:
        content = Content.from_rich_text(line)
        segments = []
        x = 0
        for piece, style in content.render(base, end=""):
            segments.append(Segment(piece, (base + style).rich_style_with_offset(x, y)))
            x += len(piece)
        return Strip(segments, content.cell_length)


def _textual_style(kind: str, style: str | RichStyle, app: App[object]) -> Style:
    """A span's style as `Content.from_rich_text` converts it (a line's own: as Content parses)."""
    if isinstance(style, str):
        if kind == _TEXT_STYLE:
            return Style.parse(style)
        return Style.from_rich_style(app.console.get_style(style), app.ansi_theme)
    return Style.from_rich_style(style, app.ansi_theme)
