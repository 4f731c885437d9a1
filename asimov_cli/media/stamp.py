"""A time stamp painted into a camera frame as big blocks, that survives video compression.

The simulator paints its send time into each frame; a reader decodes it from
the frame it received, so the latency of the whole video path (encode,
network, decode) is measured on the pixels themselves.

The code is a band along the bottom of the picture: `ROWS` rows of `COLUMNS`
square blocks, each block's side `width / COLUMNS` (13 px at 320 wide; at
least `MIN_BLOCK_PX`), full white for a 1 and full black for a 0. The band
holds, in reading order (row by row, left to right):

- a start pattern, white-black-white-black, that gives the reader its black
  and white levels;
- the time in µs modulo 2**48 (`STAMP_MODULUS`, about 8.9 years), 48 bits,
  most significant first;
- a CRC-16 (CCITT) of those six bytes;
- an end pattern, black-white-black-white.

The geometry scales with the width, so a frame scaled as a whole still reads.
A reader samples the middle half of each block, so blur and ringing at the
block edges do not matter. It gives None rather than a wrong number when the
patterns are missing or too faint, when a block is neither clearly black nor
clearly white, or when the check does not match.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

COLUMNS = 24
ROWS = 3
MIN_BLOCK_PX = 8
TIME_BITS = 48
CHECK_BITS = 16
STAMP_MODULUS = 1 << TIME_BITS
"""Stamps are the time in µs modulo this: `unwrap_stamp` puts one back near a clock."""

_START = (1, 0, 1, 0)
_END = (0, 1, 0, 1)
_CELLS = ROWS * COLUMNS
assert len(_START) + TIME_BITS + CHECK_BITS + len(_END) == _CELLS

MIN_CONTRAST = 96.0
"""Mean white minus mean black of the patterns, below which nothing is read (0..255)."""
MIN_MARGIN = 0.25
"""How far from the black-white midpoint each block must be, as a share of the contrast."""

Pixels = npt.NDArray[np.uint8]


def min_picture_size() -> tuple[int, int]:
    """The smallest (width, height) a stamp fits in."""
    width = COLUMNS * MIN_BLOCK_PX
    return width, ROWS * MIN_BLOCK_PX


def band_height(width: int) -> int:
    """How many rows of pixels at the bottom of a `width`-wide picture the stamp covers."""
    return round(ROWS * width / COLUMNS)


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF) of `data`."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def _bits(value: int, count: int) -> list[int]:
    return [(value >> (count - 1 - i)) & 1 for i in range(count)]


def _cells(time_us: int) -> list[int]:
    stamp = time_us % STAMP_MODULUS
    check = crc16(stamp.to_bytes(TIME_BITS // 8, "big"))
    return [*_START, *_bits(stamp, TIME_BITS), *_bits(check, CHECK_BITS), *_END]


def _edges(width: int, height: int) -> tuple[list[int], list[int]]:
    """Pixel edges of the block columns (COLUMNS + 1) and rows (ROWS + 1)."""
    if width < COLUMNS * MIN_BLOCK_PX:
        raise ValueError(
            f"a stamp needs a picture at least {COLUMNS * MIN_BLOCK_PX} px wide, got {width}"
        )
    block = width / COLUMNS
    top = height - band_height(width)
    if top < 0:
        raise ValueError(f"a stamp needs a picture at least {band_height(width)} px high")
    xs = [round(i * block) for i in range(COLUMNS + 1)]
    ys = [top + round(j * block) for j in range(ROWS + 1)]
    ys[-1] = height
    return xs, ys


def _check_shape(pixels: Pixels) -> tuple[int, int]:
    if pixels.ndim != 3 or pixels.shape[2] != 3 or pixels.dtype != np.uint8:
        raise ValueError(f"want (height, width, 3) uint8 pixels, got {pixels.shape} {pixels.dtype}")
    return pixels.shape[1], pixels.shape[0]


def write_stamp(pixels: Pixels, time_us: int) -> None:
    """Paint the stamp of `time_us` (modulo `STAMP_MODULUS`) into the bottom band, in place.

    `pixels` is a writable (height, width, 3) uint8 array; ValueError when it
    is too small (`min_picture_size`).
    """
    width, height = _check_shape(pixels)
    xs, ys = _edges(width, height)
    cells = _cells(time_us)
    for index, bit in enumerate(cells):
        row, column = divmod(index, COLUMNS)
        pixels[ys[row] : ys[row + 1], xs[column] : xs[column + 1]] = 255 if bit else 0


def _levels(pixels: Pixels, xs: list[int], ys: list[int]) -> list[float]:
    """The mean brightness of the middle half of every block, in reading order."""
    levels = []
    for row in range(ROWS):
        y0, y1 = ys[row], ys[row + 1]
        qy = (y1 - y0) // 4
        for column in range(COLUMNS):
            x0, x1 = xs[column], xs[column + 1]
            qx = (x1 - x0) // 4
            middle = pixels[y0 + qy : y1 - qy, x0 + qx : x1 - qx]
            levels.append(float(middle.mean()))
    return levels


def read_stamp(pixels: Pixels) -> int | None:
    """The time (µs modulo `STAMP_MODULUS`) stamped into `pixels`, or None if none reads.

    `pixels` is a (height, width, 3) uint8 array, at the size it was stamped
    or scaled as a whole. None for a picture too small to hold a stamp.
    """
    width, height = _check_shape(pixels)
    try:
        xs, ys = _edges(width, height)
    except ValueError:
        return None
    levels = _levels(pixels, xs, ys)
    known = list(zip((*_START, *_END), levels[: len(_START)] + levels[-len(_END) :], strict=True))
    white = float(np.mean([level for bit, level in known if bit]))
    black = float(np.mean([level for bit, level in known if not bit]))
    contrast = white - black
    if contrast < MIN_CONTRAST:
        return None
    middle = black + contrast / 2
    bits = []
    for level in levels:
        if abs(level - middle) < MIN_MARGIN * contrast:
            return None  # neither black nor white: a misread, not a guess
        bits.append(1 if level > middle else 0)
    if tuple(bits[: len(_START)]) != _START or tuple(bits[-len(_END) :]) != _END:
        return None
    payload = bits[len(_START) : len(_START) + TIME_BITS + CHECK_BITS]
    stamp = int("".join(map(str, payload[:TIME_BITS])), 2)
    check = int("".join(map(str, payload[TIME_BITS:])), 2)
    if crc16(stamp.to_bytes(TIME_BITS // 8, "big")) != check:
        return None
    return stamp


def unwrap_stamp(stamp: int, near_us: int) -> int:
    """The time in µs that `stamp` stands for: the one congruent to it nearest `near_us`."""
    base = near_us - near_us % STAMP_MODULUS
    candidates = (base - STAMP_MODULUS + stamp, base + stamp, base + STAMP_MODULUS + stamp)
    return min(candidates, key=lambda t: abs(t - near_us))
