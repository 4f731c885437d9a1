"""The level listen's progress line shows, in dBFS."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asimov_cli.media.levels import level_dbfs


def test_full_scale_square_is_0_and_a_sine_about_minus_3() -> None:
    square = np.array([32767, -32768] * 100, "<i2").tobytes()
    assert level_dbfs(square) == pytest.approx(0.0, abs=0.01)
    t = np.arange(16000) / 16000
    sine = (np.sin(2 * np.pi * 440 * t) * 32767).astype("<i2").tobytes()
    assert level_dbfs(sine) == pytest.approx(-3.01, abs=0.05)


def test_a_tenth_of_the_amplitude_is_20_db_lower() -> None:
    loud = np.array([10000, -10000] * 50, "<i2").tobytes()
    quiet = np.array([1000, -1000] * 50, "<i2").tobytes()
    assert level_dbfs(loud) - level_dbfs(quiet) == pytest.approx(20.0)


def test_silence_and_nothing_are_minus_infinity() -> None:
    assert level_dbfs(bytes(64)) == -math.inf
    assert level_dbfs(b"") == -math.inf
