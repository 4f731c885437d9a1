"""Dominant frequency, level and the steady tone the simulator's microphone sends."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asimov_cli.media.tone import ToneGenerator, dominant_frequency, mono, rms_dbfs


def sine(hz: float, rate: int, seconds: float, amplitude: float = 0.5) -> np.ndarray:
    t = np.arange(round(rate * seconds)) / rate
    return amplitude * np.sin(2 * np.pi * hz * t)


def as_int16(values: np.ndarray) -> np.ndarray:
    return np.round(values * 32767).astype(np.int16)


@pytest.mark.parametrize(
    ("hz", "rate", "seconds"),
    [(440.0, 16000, 1.0), (441.37, 16000, 1.0), (880.0, 48000, 0.5), (1234.5, 44100, 0.2)],
)
def test_the_dominant_frequency_is_found_within_a_fraction_of_a_bin(
    hz: float, rate: int, seconds: float
) -> None:
    found = dominant_frequency(as_int16(sine(hz, rate, seconds)), rate)
    bin_hz = 1 / seconds
    assert abs(found - hz) < 0.1 * bin_hz + 0.01


def test_stereo_is_mixed_and_a_quieter_tone_and_noise_do_not_win() -> None:
    rate = 48000
    left = sine(880.0, rate, 1.0, 0.4) + sine(300.0, rate, 1.0, 0.05)
    noise = np.random.default_rng(1).normal(0.0, 0.02, size=left.size)
    right = sine(880.0, rate, 1.0, 0.4) + noise
    stereo = as_int16(np.stack([left, right], axis=1))
    assert abs(dominant_frequency(stereo, rate) - 880.0) < 0.1


def test_float_samples_and_int16_samples_agree() -> None:
    values = sine(523.25, 16000, 0.5)
    assert dominant_frequency(values, 16000) == pytest.approx(
        dominant_frequency(as_int16(values), 16000), abs=0.01
    )


def test_silence_and_too_little_audio_have_no_frequency() -> None:
    assert dominant_frequency(np.zeros(1600, dtype=np.int16), 16000) == 0.0
    assert dominant_frequency(np.zeros(0, dtype=np.int16), 16000) == 0.0
    assert dominant_frequency(np.full(1600, 1000, dtype=np.int16), 16000) == 0.0  # DC only
    with pytest.raises(ValueError):
        dominant_frequency(np.zeros(10), 0)


def test_rms_dbfs() -> None:
    assert rms_dbfs(sine(1000.0, 48000, 1.0, 1.0)) == pytest.approx(-3.01, abs=0.01)
    assert rms_dbfs(as_int16(sine(1000.0, 48000, 1.0, 0.1))) == pytest.approx(-23.01, abs=0.02)
    assert rms_dbfs(np.zeros(100, dtype=np.int16)) == -math.inf
    assert rms_dbfs(np.zeros(0)) == -math.inf


def test_mono_accepts_one_or_more_channels_only() -> None:
    mixed = mono(np.array([[32767, -32768], [16384, 16384]], dtype=np.int16))
    assert mixed.tolist() == pytest.approx([0.0, 0.5], abs=1e-4)
    with pytest.raises(ValueError, match="shape"):
        mono(np.zeros((2, 2, 2)))


def test_a_tone_in_chunks_is_the_same_tone_as_in_one_piece() -> None:
    chunked = ToneGenerator(440.0, 16000, -30.0)
    whole = ToneGenerator(440.0, 16000, -30.0)
    pieces = np.concatenate([chunked.samples(n) for n in (320, 321, 1, 7000, 320)])
    reference = whole.samples(pieces.size)
    assert np.abs(pieces.astype(int) - reference.astype(int)).max() <= 1  # float rounding only
    assert rms_dbfs(pieces) == pytest.approx(-30.0, abs=0.1)
    assert abs(dominant_frequency(pieces, 16000) - 440.0) < 0.1
    assert ToneGenerator(440.0, 16000).pcm(3) == reference[:3].astype("<i2").tobytes()


def test_a_tone_above_half_the_rate_is_refused() -> None:
    with pytest.raises(ValueError, match="cannot be sampled"):
        ToneGenerator(9000.0, 16000)
