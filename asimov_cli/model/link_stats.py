"""Link health as a client measures it from the telemetry frames it receives.

`LinkStats.add(frame)` for each frame, `summary()` for a JSON-ready dict:

- the telemetry rate (frames per second between the first and last frame)
  and the arrival interval (min, p50, max), on this machine's monotonic clock;
- `fw_age_ms`, how stale the firmware data was when the edge forwarded it
  (p50, p95, max);
- sequence gaps: frames lost (a gap that no late frame filled), reordered
  (a late frame that filled a gap), duplicates, and robot restarts (the
  sequence falls back by more than 1000 or the firmware clock by more than
  1 s, the vendor SDK's rule; counting starts again after one);
- the latest `applied_cmd`: the robot's own timing of the last command it
  applied (its sequence, when it was received, processing and age in µs).

Memory is bounded: percentiles come from the latest `max_samples` frames, and
at most `max_samples` missing sequence numbers are remembered for reordering.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import TypeVar

from asimov_cli.model.state import TelemetryFrame

RESTART_SEQUENCE_DROP = 1000
RESTART_FW_DROP_US = 1_000_000
_UINT32 = 0xFFFFFFFF
N = TypeVar("N", int, float)


def percentile(values: Sequence[N], fraction: float) -> N:
    """The nearest-rank percentile of sorted `values` (not empty)."""
    rank = max(1, math.ceil(fraction * len(values)))
    return values[rank - 1]


class LinkStats:
    """Accumulates link measurements from telemetry frames; see the module docstring."""

    def __init__(self, max_samples: int = 4096) -> None:
        self.max_samples = max_samples
        self.frames = 0
        self.lost = 0
        self.reordered = 0
        self.duplicates = 0
        self.restarts = 0
        self._first_mono: float | None = None
        self._last_mono: float | None = None
        self._intervals: deque[float] = deque(maxlen=max_samples)
        self._interval_min = math.inf
        self._interval_max = 0.0
        self._ages: deque[int] = deque(maxlen=max_samples)
        self._age_max = 0
        self._first_sequence: int | None = None
        self._highest: int | None = None
        self._last_fw_us: int | None = None
        self._missing: dict[int, None] = {}  # an ordered set, oldest first
        self._applied: dict[str, int] | None = None

    def add(self, frame: TelemetryFrame) -> None:
        """Count one received frame."""
        message = frame.message
        self.frames += 1
        if self._last_mono is not None:
            interval = max(0.0, frame.received_mono - self._last_mono)
            self._intervals.append(interval)
            self._interval_min = min(self._interval_min, interval)
            self._interval_max = max(self._interval_max, interval)
        else:
            self._first_mono = frame.received_mono
        self._last_mono = frame.received_mono
        self._ages.append(message.fw_age_ms)
        self._age_max = max(self._age_max, message.fw_age_ms)
        self._sequence(message.sequence, message.fw_timestamp_us)
        if message.HasField("applied_cmd"):
            applied = message.applied_cmd
            self._applied = {
                "seq": applied.seq,
                "recv_us": applied.recv_us,
                "proc_us": applied.proc_us,
                "age_us": applied.age_us,
            }

    def _sequence(self, sequence: int, fw_us: int) -> None:
        highest, last_fw = self._highest, self._last_fw_us
        self._last_fw_us = fw_us
        if highest is None:
            self._first_sequence = self._highest = sequence
            return
        ahead = (sequence - highest) & _UINT32
        behind = (highest - sequence) & _UINT32
        fw_went_back = last_fw is not None and fw_us + RESTART_FW_DROP_US < last_fw
        if fw_went_back or (ahead >= 0x80000000 and behind > RESTART_SEQUENCE_DROP):
            self.restarts += 1
            self._missing.clear()
            self._highest = sequence
        elif ahead == 0:
            self.duplicates += 1
        elif ahead < 0x80000000:
            self._note_missing(highest, ahead - 1)
            self._highest = sequence
        elif sequence in self._missing:
            del self._missing[sequence]
            self.lost -= 1
            self.reordered += 1
        else:
            self.duplicates += 1  # seen already, or a gap too old to remember

    def _note_missing(self, after: int, count: int) -> None:
        self.lost += count
        for offset in range(1, min(count, self.max_samples) + 1):
            self._missing[(after + offset) & _UINT32] = None
        while len(self._missing) > self.max_samples:
            del self._missing[next(iter(self._missing))]

    def summary(self) -> dict[str, object]:
        """What was measured, as a JSON-ready dict (None where nothing could be measured)."""
        span = (
            self._last_mono - self._first_mono
            if self._first_mono is not None and self._last_mono is not None
            else 0.0
        )
        intervals = sorted(self._intervals)
        ages = sorted(self._ages)
        return {
            "frames": self.frames,
            "span_s": round(span, 6),
            "rate_hz": round((self.frames - 1) / span, 3) if span > 0 else None,
            "interval_ms": {
                "min": _ms(self._interval_min),
                "p50": _ms(percentile(intervals, 0.5)),
                "max": _ms(self._interval_max),
            }
            if intervals
            else None,
            "fw_age_ms": {
                "p50": percentile(ages, 0.5),
                "p95": percentile(ages, 0.95),
                "max": self._age_max,
            }
            if ages
            else None,
            "sequence": {
                "first": self._first_sequence,
                "last": self._highest,
                "lost": self.lost,
                "reordered": self.reordered,
                "duplicates": self.duplicates,
                "restarts": self.restarts,
            },
            "applied_cmd": dict(self._applied) if self._applied is not None else None,
        }


def _ms(seconds: float) -> float:
    return round(seconds * 1000, 3)
