"""Link health as a client measures it from the telemetry frames it receives.

`LinkStats.add(frame)` for each frame, `summary()` for a JSON-ready dict:

- the telemetry rate (frames per second between the first and last frame)
  and the arrival interval (min, p50, max), from the frames' `received_us`
  (this machine's clock when they arrived; a replay's are those recorded);
- `fw_age_ms`, how stale the firmware data was when the edge forwarded it
  (p50, p95, max);
- sequence gaps: frames lost (a gap that no late frame filled), reordered
  (a late frame that filled a gap), duplicates, and robot restarts (the
  sequence falls back by more than 1000 or the firmware clock by more than
  1 s, the vendor SDK's rule; counting starts again after one), counted by
  `asimov_cli.model.sequence.SequenceTracker`;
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

from asimov_cli.model.sequence import RESTART_FW_DROP_US, RESTART_SEQUENCE_DROP, SequenceTracker
from asimov_cli.model.state import TelemetryFrame

__all__ = ["RESTART_FW_DROP_US", "RESTART_SEQUENCE_DROP", "LinkStats", "percentile"]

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
        self.sequence = SequenceTracker(max_missing=max_samples)
        self._first_s: float | None = None
        self._last_s: float | None = None
        self._intervals: deque[float] = deque(maxlen=max_samples)
        self._interval_min = math.inf
        self._interval_max = 0.0
        self._ages: deque[int] = deque(maxlen=max_samples)
        self._age_max = 0
        self._applied: dict[str, int] | None = None

    def add(self, frame: TelemetryFrame) -> None:
        """Count one received frame."""
        message = frame.message
        self.frames += 1
        # Receive times, not the monotonic clock: a replay measures the link as recorded.
        at = frame.received_us / 1e6
        if self._last_s is not None:
            interval = max(0.0, at - self._last_s)
            self._intervals.append(interval)
            self._interval_min = min(self._interval_min, interval)
            self._interval_max = max(self._interval_max, interval)
        else:
            self._first_s = at
        self._last_s = at
        if frame.state is None:  # the SDK protocol's RobotState has no fw_age_ms
            self._ages.append(message.fw_age_ms)
            self._age_max = max(self._age_max, message.fw_age_ms)
        self.sequence.add(message.sequence, message.fw_timestamp_us)
        if message.HasField("applied_cmd"):
            applied = message.applied_cmd
            self._applied = {
                "seq": applied.seq,
                "recv_us": applied.recv_us,
                "proc_us": applied.proc_us,
                "age_us": applied.age_us,
            }

    @property
    def lost(self) -> int:
        """Frames lost: gaps in the sequence that no late frame filled."""
        return self.sequence.lost

    @property
    def reordered(self) -> int:
        """Late frames that filled a gap."""
        return self.sequence.reordered

    @property
    def duplicates(self) -> int:
        """Frames whose sequence number was seen already."""
        return self.sequence.duplicates

    @property
    def restarts(self) -> int:
        """Robot restarts seen in the sequence or the firmware clock."""
        return self.sequence.restarts

    @property
    def _missing(self) -> dict[int, None]:
        # The bounded memory of missing numbers (tests check the bound here).
        return self.sequence.missing

    def summary(self) -> dict[str, object]:
        """What was measured, as a JSON-ready dict (None where nothing could be measured)."""
        span = (
            self._last_s - self._first_s
            if self._first_s is not None and self._last_s is not None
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
            "sequence": self.sequence.summary(),
            "applied_cmd": dict(self._applied) if self._applied is not None else None,
        }


def _ms(seconds: float) -> float:
    return round(seconds * 1000, 3)
