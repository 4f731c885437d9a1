"""Measuring audio: its dominant frequency and its level, and making a steady tone.

Samples are numpy arrays: int16 (as `AudioChunk.array()` gives them, full
scale 32768) or float (full scale 1.0); one channel as (n,), several as
(n, channels), which are mixed to mono first.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

INT16_FULL_SCALE = 32768.0

Samples = npt.NDArray[np.generic]


def mono(samples: Samples) -> npt.NDArray[np.float64]:
    """The mono mix of `samples` as floats at full scale 1.0."""
    array = np.asarray(samples)
    scale = INT16_FULL_SCALE if np.issubdtype(array.dtype, np.integer) else 1.0
    values = array.astype(np.float64) / scale
    if values.ndim == 2:
        values = values.mean(axis=1)
    elif values.ndim != 1:
        raise ValueError(f"want (n,) or (n, channels) samples, got shape {array.shape}")
    return values


def dominant_frequency(samples: Samples, sample_rate: int) -> float:
    """The frequency in Hz of the strongest component of `samples` (0.0 for silence).

    The mono mix, less its mean, under a Hann window; the FFT's strongest bin
    above DC, refined by a parabola through the log magnitudes of it and its
    neighbours (a fraction of a bin: well under 1 Hz for a second of a tone).
    """
    if sample_rate <= 0:
        raise ValueError(f"sample_rate must be positive, got {sample_rate}")
    values = mono(samples)
    if values.size < 4:
        return 0.0
    values = values - values.mean()
    spectrum = np.abs(np.fft.rfft(values * np.hanning(values.size)))
    spectrum[0] = 0.0
    peak = int(np.argmax(spectrum))
    if spectrum[peak] <= 1e-12:
        return 0.0
    offset = 0.0
    if 0 < peak < spectrum.size - 1:
        low, mid, high = np.log(np.maximum(spectrum[peak - 1 : peak + 2], 1e-300))
        curve = low - 2 * mid + high
        if curve < 0:
            offset = float(0.5 * (low - high) / curve)
    return float((peak + offset) * sample_rate / values.size)


def rms_dbfs(samples: Samples) -> float:
    """The RMS level of the mono mix in dB relative to full scale (-inf for digital silence)."""
    values = mono(samples)
    if values.size == 0:
        return -math.inf
    rms = float(np.sqrt(np.mean(values * values)))
    return 20.0 * math.log10(rms) if rms > 0 else -math.inf


def sine_amplitude(level_dbfs: float) -> float:
    """The peak amplitude (full scale 1.0) of a sine whose RMS is `level_dbfs`."""
    return math.sqrt(2.0) * math.pow(10.0, level_dbfs / 20.0)


class ToneGenerator:
    """A sine of `frequency_hz` at `level_dbfs` RMS, as int16 PCM, continuous across calls."""

    def __init__(self, frequency_hz: float, sample_rate: int, level_dbfs: float = -30.0) -> None:
        if sample_rate <= 0 or not 0 < frequency_hz < sample_rate / 2:
            raise ValueError(f"a {frequency_hz} Hz tone cannot be sampled at {sample_rate} Hz")
        self.frequency_hz = frequency_hz
        self.sample_rate = sample_rate
        self.amplitude = sine_amplitude(level_dbfs) * (INT16_FULL_SCALE - 1)
        self._step = 2.0 * math.pi * frequency_hz / sample_rate
        self._phase = 0.0  # radians at the next sample, kept within one turn

    def samples(self, count: int) -> npt.NDArray[np.int16]:
        """The next `count` samples, mono int16."""
        phases = self._phase + self._step * np.arange(count, dtype=np.float64)
        self._phase = math.fmod(self._phase + self._step * count, 2.0 * math.pi)
        return np.round(self.amplitude * np.sin(phases)).astype(np.int16)

    def pcm(self, count: int) -> bytes:
        """The next `count` samples as int16 little-endian bytes."""
        return self.samples(count).astype("<i2").tobytes()
