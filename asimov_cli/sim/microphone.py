"""The simulated robot's microphone: a quiet, steady tone in chunks of `CHUNK_S`.

Chunk `k` is due `k * CHUNK_S` seconds after the microphone started and
holds the samples from `floor(k * CHUNK_S * rate)` up to the next chunk's
first, so however the chunks are paced the count of samples follows the
clock exactly (no drift, whatever the rate: 441 samples at 22050 Hz, 220 and
221 in turn at 11025 Hz). The tone's phase runs on from one chunk to the
next. When the loop falls more than `MAX_BEHIND_S` behind (a suspended
process), the schedule starts again from now rather than sending a burst.
"""

from __future__ import annotations

from asimov_cli.media.tone import ToneGenerator

CHUNK_S = 0.02
LEVEL_DBFS = -30.0
MAX_BEHIND_S = 0.5
CHANNELS = 1


class SimMicrophone:
    """The tone of `tone_hz` at `sample_rate` (mono, `LEVEL_DBFS` RMS) and when each chunk is due.

    `start(now)` begins the schedule on a clock in seconds (the event loop's);
    `due()` says when the next chunk is; `next_chunk(now)` gives it as int16
    PCM (and starts the schedule again first if `now` is far past it).
    """

    def __init__(self, tone_hz: float, sample_rate: int, level_dbfs: float = LEVEL_DBFS) -> None:
        self.sample_rate = sample_rate
        self.channels = CHANNELS
        self.tone = ToneGenerator(tone_hz, sample_rate, level_dbfs)
        self.chunks = 0  # chunks since the schedule (re)started
        self.restarts = 0
        self._started_at = 0.0

    def start(self, now: float) -> None:
        """Begin (or begin again) the schedule at `now`: chunk 0 is due at once."""
        self._started_at = now
        self.chunks = 0

    def due(self) -> float:
        """When the next chunk is due, on the clock `start` was given."""
        return self._started_at + self.chunks * CHUNK_S

    def _first_sample(self, chunk: int) -> int:
        return (chunk * self.sample_rate * round(CHUNK_S * 1000)) // 1000

    def next_chunk(self, now: float) -> bytes:
        """The next chunk's PCM; the schedule starts again first if `now` is far behind it."""
        if now - self.due() > MAX_BEHIND_S:
            self.restarts += 1
            self.start(now)
        count = self._first_sample(self.chunks + 1) - self._first_sample(self.chunks)
        self.chunks += 1
        return self.tone.pcm(count)
