"""`BoardPanel`, the base of every dashboard panel, and the text helpers they share.

A panel is a Static that shows one Rich `Text` built from a `Board`. Every
string that could come from the robot or its room goes through `safe`
(control characters escaped) and is appended as plain text, never as markup.
A number the wire should not carry (NaN, infinity, one too wide for its
column) is shown as such, in INVALID_STYLE.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from itertools import accumulate
from typing import ClassVar, Self

from rich.console import OverflowMethod
from rich.text import Span, Text
from textual.geometry import Region
from textual.strip import Strip
from textual.visual import Visual, VisualType, visualize
from textual.widgets import Static

from asimov_cli.model.state import LinkHealth
from asimov_cli.model.text import escape_control
from asimov_cli.tui.board import Board
from asimov_cli.tui.widgets.lines import PanelLines

INVALID_STYLE = "bold magenta"
LABEL_STYLE = "bold"
MUTED_STYLE = "dim"


MAX_ROBOT_TEXT = 160
"""Robot strings are cut to this many characters: a panel is a glance, `asimov tail` has it all."""


def safe(text: str, style: str = "", limit: int = MAX_ROBOT_TEXT) -> Text:
    """Robot- or room-sourced text as Rich Text: cut to `limit`, control characters escaped."""
    if len(text) > limit:
        text = text[:limit] + "…"
    return Text(escape_control(text), style=style)


def fit(value: float, width: int, decimals: int, *, sign: bool = False) -> str | None:
    """`value` right-aligned in `width` columns, fewer decimals if needed; None if it cannot fit.

    None also for NaN and infinity: the caller shows those with `invalid_text`. A value
    that rounds to zero reads 0, never -0: its sign says nothing at this precision, and a
    reading hovering around zero would otherwise flicker between the two (and redraw).
    """
    if not math.isfinite(value):
        return None
    plus = "+" if sign else ""
    for places in range(decimals, -1, -1):
        text = f"{value:{plus}z.{places}f}"
        if len(text) <= width:
            return text.rjust(width)
    return None


def invalid_text(value: float, width: int) -> Text:
    """A value that cannot be shown as a number of this column: `nan!`, `inf!`, `big!`."""
    if math.isnan(value):
        word = "nan!"
    elif math.isinf(value):
        word = "inf!" if value > 0 else "-inf!"
    else:
        word = "big!"
    return Text(word.rjust(width), style=INVALID_STYLE)


def number(
    value: float,
    width: int,
    decimals: int,
    style: str = "",
    *,
    sign: bool = False,
    pad: bool = True,
) -> Text:
    """A number in at most `width` columns: fitted, or marked invalid (see `fit`).

    `pad=False` drops the alignment spaces, for a number inside a sentence.
    """
    text = fit(value, width, decimals, sign=sign)
    if text is None:
        return invalid_text(value, width if pad else 0)
    return Text(text if pad else text.lstrip(), style=style)


def age(seconds: float | None, *, tenths: bool = True) -> str:
    """`0.4s` (`0s` without tenths), `12s`, `3m05s`, `2h05m`; `?` when unknown."""
    if seconds is None or not math.isfinite(seconds):
        return "?"
    seconds = max(0.0, seconds)
    if seconds < 10 and tenths:
        return f"{seconds:.1f}s"
    whole = int(seconds)
    if whole < 60:
        return f"{whole}s"
    if whole < 3600:
        return f"{whole // 60}m{whole % 60:02d}s"
    return f"{whole // 3600}h{whole % 3600 // 60:02d}m"


def count(value: int) -> str:
    """A counter in at most 6 columns: `123456`, `5.0M`, `45.6G`, `123T`."""
    if value < 1_000_000:
        return str(value)
    for unit, scale in (("M", 1e6), ("G", 1e9), ("T", 1e12), ("P", 1e15)):
        scaled = value / scale
        if scaled < 100:
            return f"{scaled:.1f}{unit}"
        if scaled < 1000:
            return f"{scaled:.0f}{unit}"
    return f"{value:.0e}"


class Lines:
    """A fast Text builder for the hot panels: strings and their styles, one Text at the end.

    Rich's `Text.append` strips control codes from every piece, which a
    25-row table rebuilt ten times a second pays for a thousand times a
    second. This takes the pieces as they are, so give it only text this
    program made (names, numbers) or text already passed through `safe`.
    """

    def __init__(
        self, *, no_wrap: bool | None = None, overflow: OverflowMethod | None = None
    ) -> None:
        self.no_wrap, self.overflow = no_wrap, overflow
        self._parts: list[str] = []
        self._spans: list[Span] = []
        self._length = 0
        # Where each line starts (part, span, offset), while every newline is a piece of its own.
        self._breaks: list[tuple[int, int, int]] | None = [(0, 0, 0)]

    def add(self, piece: str, style: str = "") -> None:
        """Append `piece`, in `style` when one is given."""
        end = self._length + len(piece)
        if style:
            self._spans.append(Span(self._length, end, style))
        self._parts.append(piece)
        self._length = end
        if self._breaks is not None:
            if piece == "\n" and not style:
                self._breaks.append((len(self._parts), len(self._spans), end))
            elif "\n" in piece:
                self._breaks = None

    def add_text(self, text: Text) -> None:
        """Append a Text, keeping its styles."""
        start = self._length
        self.add(text.plain, str(text.style) if text.style else "")
        self._spans.extend(span.move(start) for span in text.spans)

    def text(self) -> Text:
        """The Text built so far."""
        return Text(
            "".join(self._parts), spans=self._spans, no_wrap=self.no_wrap, overflow=self.overflow
        )

    def lines(self) -> list[Text]:
        """The Text built so far, a Text per line (as `text().split("\\n")` gives them)."""
        breaks = self._breaks
        if breaks is None:
            return list(self.text().split("\n", allow_blank=True))
        ends = [*breaks[1:], (len(self._parts) + 1, len(self._spans), self._length + 1)]
        lines = []
        for (part, span, offset), (next_part, next_span, _) in zip(breaks, ends, strict=True):
            spans = [s.move(-offset) for s in self._spans[span:next_span]]
            lines.append(
                Text(
                    "".join(self._parts[part : next_part - 1]),
                    spans=spans,
                    no_wrap=self.no_wrap,
                    overflow=self.overflow,
                )
            )
        return lines


class BoardPanel(Static):
    """A panel that re-renders from a Board; subclasses say what they show.

    `show(board, now_mono)` is the one public update method. A subclass gives
    two keys: `_urgent_key`, the state an operator must see at once (a link
    gone stale, a motor over a threshold, a new alert), and `_view_key`,
    everything else it shows (numbers, ages). The panel is rebuilt when the
    urgent key changes, or when the view key changes and the monotonic clock
    is in another REFRESH_S slot than at the last rebuild; otherwise `show`
    costs next to nothing. Numbers are looked at on the first repaint of each
    slot only, and the slots are the same for every panel (0.5 s ones begin
    with each 1 s one), so the panels whose numbers changed draw in one screen
    update rather than each in its own; a number is at most one slot (and a
    repaint) old.

    A rebuilt panel redraws only the lines that changed (`PanelLines`), and
    lays the screen out again only when its height can have changed: Textual
    would redraw the whole panel, and drawing is what a watcher pays for.
    """

    PANEL_ID: ClassVar[str] = ""
    TITLE: ClassVar[str] = ""
    TRACKS_LINK: ClassVar[bool] = True
    """Mark the panel `-stale` / `-lost` while the telemetry it shows is old."""
    REFRESH_S: ClassVar[float] = 0.0
    """Numbers and ages are redrawn at most this often (0: on every change).

    Drawing is what costs (Textual renders every line of a changed panel);
    a calm panel that redraws its numbers twice a second reads better too."""

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        # Before Static's __init__: Textual may refresh the widget while making it.
        self._text = Text()
        self._visual: Visual | None = None
        self._lines = PanelLines()
        self._drawing: bool | None = None  # during render_lines: whether lines are drawn here
        super().__init__("", id=id or self.PANEL_ID, classes=classes, markup=False)
        self.border_title = self.TITLE
        self._urgent_shown: Hashable = object()
        self._shown_key: Hashable = object()
        self._slot_seen: float | None = None
        self._height: tuple[int, int] | None = None  # (width, rows) when last drawn whole
        self._health_shown: LinkHealth | None = None

    def show(self, board: Board, now_mono: float) -> None:
        """Re-render from `board` as of `now_mono`, unless nothing shown has changed."""
        if self.TRACKS_LINK:
            health = board.health(now_mono)
            if health is not self._health_shown:
                self._health_shown = health
                self.set_class(health is LinkHealth.STALE, "-stale")
                self.set_class(health is LinkHealth.LOST, "-lost")
        urgent = self._urgent_key(board, now_mono)
        # Numbers are looked at on the first repaint of each slot only: a change
        # later in the slot waits for the next one, with every other panel's.
        slot = self._slot(now_mono)
        due, self._slot_seen = slot != self._slot_seen, slot
        if not due and urgent == self._urgent_shown:
            return
        key = (urgent, self._view_key(board, now_mono))
        if key == self._shown_key:
            return
        self._urgent_shown, self._shown_key = urgent, key
        self._draw(*self._build_lines(board, now_mono))

    def _slot(self, now_mono: float) -> float:
        """The REFRESH_S slot `now_mono` is in (every instant its own, without REFRESH_S)."""
        return now_mono // self.REFRESH_S if self.REFRESH_S > 0 else now_mono

    def _draw(self, text: Text, split: list[Text] | None = None) -> None:
        """Show `text` (`split` in lines, if known): only the changed lines if the rows stay."""
        width = self.content_size.width
        lines = self._lines
        before = list(lines.rows(self, width)) if width else None
        changed = lines.replace(text, split)
        self._text, self._visual = text, None
        after = lines.rows(self, width) if width else None
        if changed is not None and after is not None and after == before:
            # Every line takes the rows it took: redraw the changed ones, no layout.
            if changed:
                starts = list(accumulate(after, initial=0))
                self.refresh(*(Region(0, starts[y], width, after[y]) for y in changed))
            return
        # A relayout of the screen costs more than the update itself: only when
        # the panel's height changed.
        height = None if after is None else (width, sum(after))
        self.refresh(layout=height is None or height != self._height)
        self._height = height

    @property
    def content(self) -> VisualType:
        """The Text the panel shows."""
        return self._text

    @content.setter
    def content(self, content: VisualType) -> None:
        self.update(content)

    @property
    def visual(self) -> Visual:
        """The panel's text as Textual's Content (made only when Textual asks for it)."""
        if self._visual is None:
            self._visual = visualize(self, self._text, markup=False)
        return self._visual

    def update(self, content: VisualType = "", *, layout: bool = True) -> None:
        """Show `content` (Text, or a plain string) in full."""
        if not isinstance(content, (Text, str)):
            raise TypeError(f"a board panel shows Rich Text, not {type(content).__name__}")
        text = content if isinstance(content, Text) else Text(content)
        self._text, self._visual = text, None
        self._lines.replace(text)
        self.refresh(layout=layout)

    def refresh(
        self,
        *regions: Region,
        repaint: bool = True,
        layout: bool = False,
        recompose: bool = False,
    ) -> Self:
        """Textual's refresh; a whole-widget repaint draws every line again."""
        if repaint and not regions:
            self._lines.forget_strips()
        return super().refresh(*regions, repaint=repaint, layout=layout, recompose=recompose)

    def render_lines(self, crop: Region) -> list[Strip]:
        """Textual's rendering of the rows in `crop`, deciding once how its lines are drawn."""
        self._drawing = self._draws_lines()
        try:
            return super().render_lines(crop)
        finally:
            self._drawing = None

    def render_line(self, y: int) -> Strip:
        """Row `y` of the content, from its line's own rows."""
        drawing = self._drawing if self._drawing is not None else self._draws_lines()
        if not drawing:
            return super().render_line(y)
        return self._lines.strip(self, y)

    def _draws_lines(self) -> bool:
        """True when the panel's lines are drawn one by one: left-aligned, unpadded, unselected."""
        styles = self.styles
        return (
            bool(self._lines.lines)
            and self.text_selection is None
            and styles.text_align in ("left", "start")
            and styles.content_align == ("left", "top")
            and styles.line_pad == 0
        )

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        """What must show at once when it changes; by default nothing."""
        return None

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        """Everything else the panel would show; by default the board's version."""
        return board.version

    def _build(self, board: Board, now_mono: float) -> Text:
        raise NotImplementedError

    def _build_lines(self, board: Board, now_mono: float) -> tuple[Text, list[Text] | None]:
        """The Text to show, and its lines when the panel has them split already."""
        return self._build(board, now_mono), None
