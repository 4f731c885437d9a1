"""A picture in half-block characters: one `▀` per cell, its top pixel the foreground, its bottom
the background, for terminals without a graphics protocol.

The frame is shrunk to the panel in numpy (a box filter: each cell's pixel is
the mean of the frame's pixels it covers), then turned into one Strip per row
of cells. Neighbouring cells of the same two colours are one segment, and the
Styles are kept between frames (a test picture has few colours, a camera's
repeat from frame to frame more than one would think), so a 40x15-cell picture
costs about a millisecond to build.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from rich.color import Color, ColorType
from rich.color_triplet import ColorTriplet
from rich.segment import Segment
from rich.style import Style
from textual.strip import Strip

UPPER_HALF = "▀"
MAX_STYLES = 16384
"""Styles remembered for the next frames; past this many the cache starts again."""

Pixels = npt.NDArray[np.uint8]


def downscale(pixels: Pixels, width: int, height: int) -> Pixels:
    """`pixels` (h, w, 3) shrunk to (height, width, 3) with a box filter (or repeated to grow)."""
    rows, cols = pixels.shape[:2]
    ys = np.arange(height) * rows // height
    xs = np.arange(width) * cols // width
    # Each output pixel sums the input rows ys[i]..ys[i+1]-1 (at least one: when growing,
    # reduceat gives the one row for a repeated index).
    count_y = np.maximum(np.diff(ys, append=rows), 1)
    count_x = np.maximum(np.diff(xs, append=cols), 1)
    sums = np.add.reduceat(np.add.reduceat(pixels.astype(np.uint32), ys, axis=0), xs, axis=1)
    means: Pixels = (sums // (count_y[:, None] * count_x[None, :])[:, :, None]).astype(np.uint8)
    return means


class HalfBlockRenderer:
    """Turns RGB pictures into Strips of half blocks, remembering the Styles it made."""

    def __init__(self) -> None:
        self._styles: dict[tuple[int, int], Style] = {}

    def _style(self, top: int, bottom: int) -> Style:
        key = (top, bottom)
        style = self._styles.get(key)
        if style is None:
            if len(self._styles) >= MAX_STYLES:
                self._styles.clear()
            style = Style.from_color(_colour(top), _colour(bottom))  # 3x quicker than Style()
            self._styles[key] = style
        return style

    def strips(self, pixels: Pixels, cols: int, rows: int) -> list[Strip]:
        """`pixels` (h, w, 3) as `rows` Strips of `cols` cells (2 * rows pixels high)."""
        small = downscale(pixels, cols, rows * 2).astype(np.uint32)
        packed = (small[:, :, 0] << 16) | (small[:, :, 1] << 8) | small[:, :, 2]
        out = []
        for top_row, bottom_row in zip(packed[0::2].tolist(), packed[1::2].tolist(), strict=True):
            segments = []
            run, start = None, 0
            pairs = list(zip(top_row, bottom_row, strict=True))
            for x, pair in enumerate(pairs):
                if pair != run:
                    if run is not None:
                        segments.append(Segment(UPPER_HALF * (x - start), self._style(*run)))
                    run, start = pair, x
            if run is not None:
                segments.append(Segment(UPPER_HALF * (cols - start), self._style(*run)))
            out.append(Strip(segments, cols))
        return out


def _colour(rgb: int) -> Color:
    triplet = ColorTriplet(rgb >> 16, (rgb >> 8) & 0xFF, rgb & 0xFF)
    return Color(f"#{rgb:06x}", ColorType.TRUECOLOR, triplet=triplet)
