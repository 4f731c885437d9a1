"""The camera panel: the robot's newest frame, its age, track and size; STALE when frames stop.

A view of the Board's `camera` (a CameraState): `show(board, now)` is called
by the app's repaint timer, so the picture is drawn at most REPAINT_HZ times
a second, and only when a new frame came (the frames in between were replaced
in the state, never drawn). The caption is one line: the track, the frame's
size and age, or why there is no picture. The picture is half-block characters
(`halfblock.py`) or, in a terminal that has one, its graphics protocol
(Kitty's or Sixel, through textual-image, which the command imported before
the app started: it asks the terminal what it can do as it loads).
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import TYPE_CHECKING, Any

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Vertical
from textual.geometry import Size
from textual.strip import Strip
from textual.widget import Widget
from textual.widgets import Static

from asimov_cli.media.frames import VideoFrame
from asimov_cli.model.state import LinkHealth
from asimov_cli.tui.board import Board
from asimov_cli.tui.camera_state import CameraGraphics, CameraStatus
from asimov_cli.tui.widgets.halfblock import HalfBlockRenderer
from asimov_cli.tui.widgets.link import BADGE
from asimov_cli.tui.widgets.panel import MUTED_STYLE, age, safe

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

MAX_COLS = 40
"""The picture's widest, in cells: 320x240 becomes 40x30 pixels of half blocks."""
MAX_ROWS = 15
"""Its tallest, in rows, so the panels below it stay on a 40-row screen."""
STALE_BADGE = BADGE[LinkHealth.STALE]
"""The link panel's STALE badge: old data looks the same everywhere on the dashboard."""


def picture_size(width: int, height: int, room: int) -> tuple[int, int]:
    """Cells (cols, rows) for a `width` x `height` frame in `room` columns: its aspect, capped.

    A cell is about twice as high as it is wide (two half-block pixels).
    """
    cols = max(1, min(room, MAX_COLS))
    rows = max(1, round(cols * height / width / 2))
    if rows > MAX_ROWS:
        rows = MAX_ROWS
        cols = max(1, min(cols, round(rows * 2 * width / height)))
    return cols, rows


class HalfBlockPicture(Widget):
    """A frame drawn in half blocks, at the widget's size."""

    DEFAULT_CSS = "HalfBlockPicture { width: auto; height: auto; }"

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self._renderer = HalfBlockRenderer()
        self._strips: list[Strip] = []
        self._cells = (0, 0)
        self.drawn = 0

    def set_frame(self, frame: VideoFrame, cols: int, rows: int) -> None:
        """Draw `frame` in `cols` x `rows` cells."""
        self._strips = self._renderer.strips(frame.array(), cols, rows)
        self.drawn += 1
        if (cols, rows) != self._cells:
            self._cells = (cols, rows)
            self.refresh(layout=True)
        else:
            self.refresh()

    def get_content_width(self, container: Size, viewport: Size) -> int:
        return self._cells[0]

    def get_content_height(self, container: Size, viewport: Size, width: int) -> int:
        return self._cells[1]

    def render_line(self, y: int) -> Strip:
        return self._strips[y] if y < len(self._strips) else Strip.blank(self._cells[0])


class GraphicsPicture(Widget):
    """A frame drawn with the terminal's graphics protocol, by textual-image's widget."""

    DEFAULT_CSS = "GraphicsPicture { width: auto; height: auto; }"

    def __init__(self, graphics: CameraGraphics, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.graphics = graphics
        self.drawn = 0
        self._image: Any = None

    def compose(self) -> ComposeResult:
        # Imported by the command before the app ran (loading asks the terminal).
        from textual_image.widget import SixelImage, TGPImage

        kind = SixelImage if self.graphics == "sixel" else TGPImage
        self._image = kind(id="camera-image")
        yield self._image

    def set_frame(self, frame: VideoFrame, cols: int, rows: int) -> None:
        """Hand `frame` to the terminal, to fill `cols` x `rows` cells."""
        if self._image is None:
            return
        styles = self._image.styles
        if (styles.width, styles.height) != (cols, rows):
            styles.width, styles.height = cols, rows
        self._image.image = _pil(frame)
        self.drawn += 1


def _pil(frame: VideoFrame) -> PILImage:
    from PIL import Image

    return Image.frombuffer("RGB", (frame.width, frame.height), frame.rgb, "raw", "RGB", 0, 1)


class CameraPanel(Vertical):
    """The camera panel; `show(board, now_mono)` redraws it from `board.camera`."""

    TITLE = "Camera (c)"

    def __init__(self, graphics: CameraGraphics = "halfblock", *, id: str | None = "camera"):
        super().__init__(id=id)
        self.border_title = self.TITLE
        self.graphics = graphics
        self.caption = Static("", id="camera-caption", markup=False)
        self.picture: HalfBlockPicture | GraphicsPicture = (
            HalfBlockPicture(id="camera-picture")
            if graphics == "halfblock"
            else GraphicsPicture(graphics, id="camera-picture")
        )
        self._frame_shown: VideoFrame | None = None
        self._caption_key: Hashable = object()
        self._status: CameraStatus | None = None

    def compose(self) -> ComposeResult:
        yield self.caption
        yield self.picture

    def show(self, board: Board, now_mono: float) -> None:
        """Redraw what changed: the picture when a new frame came, the caption when it reads
        differently."""
        state = board.camera
        status = state.status(now_mono)
        if status is not self._status:
            self._status = status
            self.set_class(status is CameraStatus.STALE, "-stale")
        frame = state.frame
        key = (status, state.problem, _age_text(state.age_s(now_mono), status), _about(frame))
        if key != self._caption_key:
            self._caption_key = key
            # One line whatever it says (no wrapping): no layout for a new age.
            self.caption.update(self._caption(board, now_mono), layout=False)
        if frame is None:
            if self._frame_shown is not None:
                self._frame_shown = None
                self.picture.display = False
            return
        if frame is not self._frame_shown:
            self._frame_shown = frame
            room = self.content_size.width or MAX_COLS
            self.picture.display = True
            self.picture.set_frame(frame, *picture_size(frame.width, frame.height, room))

    @property
    def drawn(self) -> int:
        """How many frames were drawn (for the bench and the tests)."""
        return self.picture.drawn

    def _caption(self, board: Board, now_mono: float) -> Text:
        state = board.camera
        status = state.status(now_mono)
        frame = state.frame
        if frame is None:
            if status is CameraStatus.NO_CAMERA and state.problem is not None:
                return _one_line(safe(state.problem, "yellow"))
            return _one_line(Text(status.value, style=MUTED_STYLE))
        out = _one_line(Text())
        if status is CameraStatus.STALE:
            label, style = STALE_BADGE
            out.append(label, style=style).append(" ")
        out.append_text(safe(frame.track, "bold", limit=32))
        out.append(f"  {frame.width}x{frame.height}  ")
        out.append(_age_text(state.age_s(now_mono), status))
        return out


def _one_line(text: Text) -> Text:
    text.no_wrap, text.overflow = True, "ellipsis"
    return text


def _about(frame: VideoFrame | None) -> Hashable:
    return None if frame is None else (frame.track, frame.width, frame.height)


def _age_text(seconds: float | None, status: CameraStatus) -> str:
    """`age 42 ms` while live; `no frame for 3.2s` once STALE."""
    if seconds is None:
        return ""
    if status is CameraStatus.STALE:
        return f"no frame for {age(seconds)}"
    return f"age {round(seconds * 1000)} ms"
