"""The frame time stamp reads back through JPEG, blur, noise and scaling; a misread is None."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image, ImageFilter

from asimov_cli.media.stamp import (
    COLUMNS,
    ROWS,
    STAMP_MODULUS,
    band_height,
    read_stamp,
    unwrap_stamp,
    write_stamp,
)

NOW_US = 1_767_225_600_123_456  # 2026-01-01, in µs since the epoch
RNG_SEED = 18


def background(width: int = 320, height: int = 240) -> np.ndarray:
    """A busy picture (seeded noise), so the stamp does not read because all else is plain."""
    rng = np.random.default_rng(RNG_SEED)
    return rng.integers(0, 256, size=(height, width, 3), dtype=np.uint8)


def stamped(time_us: int, width: int = 320, height: int = 240) -> np.ndarray:
    pixels = background(width, height)
    write_stamp(pixels, time_us)
    return pixels


def jpeg(pixels: np.ndarray, quality: int) -> np.ndarray:
    buffer = io.BytesIO()
    Image.fromarray(pixels).save(buffer, format="JPEG", quality=quality)
    return np.asarray(Image.open(io.BytesIO(buffer.getvalue())).convert("RGB"))


def blurred(pixels: np.ndarray, radius: float) -> np.ndarray:
    return np.asarray(Image.fromarray(pixels).filter(ImageFilter.GaussianBlur(radius)))


def noisy(pixels: np.ndarray, sigma: float) -> np.ndarray:
    noise = np.random.default_rng(RNG_SEED).normal(0.0, sigma, size=pixels.shape)
    return np.clip(pixels.astype(np.float64) + noise, 0, 255).astype(np.uint8)


def scaled(pixels: np.ndarray, width: int, height: int) -> np.ndarray:
    return np.asarray(Image.fromarray(pixels).resize((width, height), Image.Resampling.BILINEAR))


@given(st.integers(min_value=0, max_value=2**63))
def test_any_time_reads_back_modulo_48_bits(time_us: int) -> None:
    assert read_stamp(stamped(time_us)) == time_us % STAMP_MODULUS


def test_the_stamp_is_a_band_of_big_blocks_at_the_bottom() -> None:
    pixels = stamped(NOW_US)
    untouched = background()
    band = band_height(320)
    assert band == 40 and 320 // COLUMNS >= 8
    assert (pixels[: 240 - band] == untouched[: 240 - band]).all()
    assert set(np.unique(pixels[240 - band :])) == {0, 255}
    assert ROWS * COLUMNS == 72


@pytest.mark.parametrize(
    "damage",
    [
        pytest.param(lambda p: jpeg(p, 75), id="jpeg-75"),
        pytest.param(lambda p: jpeg(p, 30), id="jpeg-30"),
        pytest.param(lambda p: blurred(p, 2.0), id="blur-2px"),
        pytest.param(lambda p: noisy(p, 25.0), id="noise-25"),
        pytest.param(lambda p: jpeg(noisy(blurred(p, 1.5), 15.0), 75), id="blur-noise-jpeg"),
        pytest.param(lambda p: (p * 0.6 + 50).astype(np.uint8), id="washed-out"),
        pytest.param(lambda p: scaled(p, 640, 480), id="scaled-up"),
        pytest.param(lambda p: scaled(p, 256, 192), id="scaled-down"),
    ],
)
def test_the_stamp_survives_what_a_video_path_does_to_a_frame(damage: object) -> None:
    assert callable(damage)
    for time_us in (NOW_US, NOW_US + 1, 0, STAMP_MODULUS - 1):
        assert read_stamp(damage(stamped(time_us))) == time_us % STAMP_MODULUS


def test_a_picture_without_a_stamp_reads_as_none() -> None:
    assert read_stamp(background()) is None
    assert read_stamp(np.full((240, 320, 3), 128, dtype=np.uint8)) is None
    assert read_stamp(np.zeros((240, 320, 3), dtype=np.uint8)) is None


def test_one_wrong_block_is_none_not_a_wrong_time() -> None:
    pixels = stamped(NOW_US)
    block = 320 / COLUMNS
    top = 240 - band_height(320)
    for cell in (10, 30, 60):  # a time bit, another, a check bit
        row, column = divmod(cell, COLUMNS)
        damaged = pixels.copy()
        y0, x0 = top + round(row * block), round(column * block)
        region = damaged[y0 : y0 + round(block), x0 : x0 + round(block)]
        region[:] = 255 - region
        assert read_stamp(damaged) is None


def test_a_block_neither_black_nor_white_is_none() -> None:
    pixels = stamped(NOW_US)
    top = 240 - band_height(320)
    pixels[top : top + 13, 13 * 8 : 13 * 9] = 128
    assert read_stamp(pixels) is None


def test_too_small_a_picture_cannot_be_stamped_and_reads_as_none() -> None:
    small = np.zeros((120, 160, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="at least 192 px wide"):
        write_stamp(small, NOW_US)
    assert read_stamp(small) is None
    with pytest.raises(ValueError, match=r"\(height, width, 3\) uint8"):
        read_stamp(np.zeros((240, 320), dtype=np.uint8))


def test_a_stamp_unwraps_to_the_time_nearest_a_clock() -> None:
    stamp = NOW_US % STAMP_MODULUS
    assert unwrap_stamp(stamp, NOW_US + 80_000) == NOW_US
    assert unwrap_stamp(stamp, NOW_US - 80_000) == NOW_US
    just_before_a_wrap = STAMP_MODULUS * 7 - 10
    wrapped = (just_before_a_wrap + 30) % STAMP_MODULUS  # sent after the wrap, read before it
    assert unwrap_stamp(wrapped, just_before_a_wrap) == just_before_a_wrap + 30
