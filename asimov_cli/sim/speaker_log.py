"""What the simulated robot's speaker heard: one record per audio track a client published.

Per track it counts the audio received (`duration_s`), the part of it that is
sound (chunks louder than `SILENCE_DBFS`: `sound_s`) and measures the sound's
dominant frequency (over its first `ANALYSED_S` seconds). When the track ends
(or the robot stops) the record is kept in a list (`SimRobot.heard`, how a
`--sim` test reads it) and written as one JSON line to a sink
(`asimov sim --speaker-log FILE`), flushed at once.

The track's name comes from a client: it is kept as the string it was, and
JSON escapes it; nothing here prints it raw.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from asimov_cli.media.frames import AudioChunk
from asimov_cli.media.tone import dominant_frequency, mono, rms_dbfs

SILENCE_DBFS = -50.0
ANALYSED_S = 5.0
"""Sound kept per track for its frequency: bounded, whatever a client sends."""


@dataclasses.dataclass(frozen=True)
class HeardTrack:
    """One client audio track, as the speaker heard it from its first chunk to its end."""

    track: str  # "identity/track", as the link names it (untrusted)
    duration_s: float
    sound_s: float
    dominant_hz: float | None  # None when it was silent throughout
    sample_rate: int
    channels: int
    started_us: int
    ended_us: int

    def as_record(self) -> dict[str, Any]:
        """The JSON line's fields."""
        return {
            "track": self.track,
            "duration_s": round(self.duration_s, 4),
            "sound_s": round(self.sound_s, 4),
            "dominant_hz": None if self.dominant_hz is None else round(self.dominant_hz, 2),
            "sample_rate": self.sample_rate,
            "channels": self.channels,
            "started_us": self.started_us,
            "ended_us": self.ended_us,
        }


class _Track:
    def __init__(self, chunk: AudioChunk) -> None:
        self.sample_rate = chunk.sample_rate
        self.channels = chunk.channels
        self.started_us = chunk.received_us
        self.duration_s = 0.0
        self.sound_s = 0.0
        self._sound: list[npt.NDArray[np.float64]] = []
        self._kept = 0
        self._limit = round(ANALYSED_S * chunk.sample_rate)

    def add(self, chunk: AudioChunk) -> None:
        self.duration_s += chunk.duration_s
        samples = chunk.array()
        if rms_dbfs(samples) <= SILENCE_DBFS:
            return
        self.sound_s += chunk.duration_s
        same_format = (chunk.sample_rate, chunk.channels) == (self.sample_rate, self.channels)
        if same_format and self._kept < self._limit:
            kept = mono(samples)[: self._limit - self._kept]
            self._sound.append(kept)
            self._kept += kept.size

    def dominant_hz(self) -> float | None:
        if not self._sound:
            return None
        return dominant_frequency(np.concatenate(self._sound), self.sample_rate)


class SpeakerLog:
    """Hears the robot's speaker (`on_chunk`, `on_end`: a `RobotMedia.on_speaker` pair).

    `records` receives a `HeardTrack` per ended track; `sink`, when given,
    one JSON line each. `clock_us` stamps the end.
    """

    def __init__(
        self,
        records: list[HeardTrack],
        sink: IO[str] | None,
        clock_us: Callable[[], int],
    ) -> None:
        self.records = records
        self.sink = sink
        self._clock_us = clock_us
        self._open: dict[str, _Track] = {}

    def on_chunk(self, chunk: AudioChunk) -> None:
        """One chunk of a client's audio track."""
        track = self._open.get(chunk.track)
        if track is None:
            track = self._open[chunk.track] = _Track(chunk)
        track.add(chunk)

    def on_end(self, name: str) -> None:
        """The client's track `name` is gone: its record is written (none if it sent nothing)."""
        track = self._open.pop(name, None)
        if track is None:
            return
        heard = HeardTrack(
            track=name,
            duration_s=track.duration_s,
            sound_s=track.sound_s,
            dominant_hz=track.dominant_hz(),
            sample_rate=track.sample_rate,
            channels=track.channels,
            started_us=track.started_us,
            ended_us=self._clock_us(),
        )
        self.records.append(heard)
        if self.sink is not None:
            self.sink.write(json.dumps(heard.as_record(), separators=(",", ":")) + "\n")
            self.sink.flush()

    def close(self) -> None:
        """End every track still open (the robot stops): each gets its record."""
        for name in list(self._open):
            self.on_end(name)
