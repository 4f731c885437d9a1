"""The simulator's microphone: 20 ms chunks on a schedule that never drifts, one steady tone."""

from __future__ import annotations

import numpy as np
import pytest

from asimov_cli.media.tone import dominant_frequency, rms_dbfs
from asimov_cli.sim.microphone import CHUNK_S, MAX_BEHIND_S, SimMicrophone


def samples(pcm: bytes) -> np.ndarray:
    return np.frombuffer(pcm, dtype="<i2")


def test_chunks_are_due_every_20_ms_from_the_start_however_late_they_are_taken() -> None:
    mic = SimMicrophone(440.0, 16000)
    mic.start(100.0)
    late = [0.0, 0.013, 0.004, 0.019, 0.0]  # how late each chunk is taken
    for k, lateness in enumerate(late):
        assert mic.due() == pytest.approx(100.0 + k * CHUNK_S)
        assert len(samples(mic.next_chunk(mic.due() + lateness))) == 320
    assert mic.due() == pytest.approx(100.0 + len(late) * CHUNK_S)  # the lateness is not added


@pytest.mark.parametrize(("rate", "sizes"), [(11025, {220, 221}), (22050, {441}), (48000, {960})])
def test_the_samples_follow_the_clock_exactly_at_any_rate(rate: int, sizes: set[int]) -> None:
    mic = SimMicrophone(440.0, rate)
    mic.start(0.0)
    counts = [len(samples(mic.next_chunk(mic.due()))) for _ in range(500)]  # 10 s
    assert set(counts) == sizes
    assert sum(counts) == rate * 10


def test_the_tone_is_continuous_across_chunks_quiet_and_at_its_frequency() -> None:
    mic = SimMicrophone(440.0, 16000)
    mic.start(0.0)
    audio = np.concatenate([samples(mic.next_chunk(mic.due())) for _ in range(50)])
    assert mic.channels == 1
    assert abs(dominant_frequency(audio, 16000) - 440.0) < 0.1
    assert rms_dbfs(audio) == pytest.approx(-30.0, abs=0.1)
    # Continuous: no step between chunks bigger than the sine's own slope allows.
    steepest = 2 * np.pi * 440.0 / 16000 * np.abs(audio).max()
    assert np.abs(np.diff(audio.astype(int))).max() <= steepest + 1


def test_far_behind_the_schedule_starts_again_instead_of_sending_a_burst() -> None:
    mic = SimMicrophone(440.0, 16000)
    mic.start(0.0)
    mic.next_chunk(0.0)
    mic.next_chunk(5.0)  # the process was suspended for seconds
    assert mic.restarts == 1
    assert mic.due() == pytest.approx(5.0 + CHUNK_S)
    mic.next_chunk(mic.due() + MAX_BEHIND_S / 2)  # late, but not that late
    assert mic.restarts == 1
