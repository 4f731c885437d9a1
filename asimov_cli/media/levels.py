"""How loud a block of audio is, for a progress line a person reads."""

from __future__ import annotations

import math

import numpy as np

FULL_SCALE = 32768.0  # int16


def level_dbfs(pcm: bytes) -> float:
    """The RMS level of interleaved int16 PCM in dB below full scale; -inf for silence.

    A full-scale square wave is 0 dBFS and a full-scale sine about -3 dBFS.
    """
    samples = np.frombuffer(pcm, dtype="<i2")
    if samples.size == 0:
        return -math.inf
    rms = math.sqrt(float(np.mean(np.square(samples, dtype=np.float64))))
    return 20.0 * math.log10(rms / FULL_SCALE) if rms > 0 else -math.inf
