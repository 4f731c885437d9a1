"""One `asimov stats` window: the telemetry link measured from the frames received.

`LinkWindow.add(frame)` for each frame in the order received,
`note_interruption(reason, at_us)` when the link dropped and is being re-made,
`summary(end_us)` for a JSON-ready dict at any time (a live view asks once a
second). Memory stays bounded however long the window: percentiles come from
streaming histograms, sequence gaps from `SequenceTracker`.

Time is `frame.received_us`: when this machine received the frame or, in a
replay, when the recording did, so a replay at any speed measures the link as
it was recorded. The window starts at its first frame; its time is the sum of
the gaps between frames (a gap that runs backwards, as when a replay starts
over, counts as 0), plus, when `summary` is given the window's end, the
silence after the last frame.

Health: a gap longer than `stale_after_s` (0.5 s) makes the link stale that
long after the frame before it, one longer than `lost_after_s` (2 s) lost, and
the frame that ends it fresh again; each transition is kept with its offset
from the window start. Interruptions (the SDK reconnecting) are kept the same
way. The latest `MAX_TRANSITIONS` are kept (`health_dropped` counts the
earlier ones let go).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from asimov_cli.model.sequence import SequenceTracker
from asimov_cli.model.state import LOST_AFTER_S, STALE_AFTER_S, LinkHealth, TelemetryFrame
from asimov_cli.stats.histogram import StreamingHistogram

MAX_TRANSITIONS = 1000
INTERRUPTED = "interrupted"

Summary = dict[str, object]


@dataclass(frozen=True, slots=True)
class Transition:
    """A change of the link's health, `at_us` after the window's start."""

    at_us: int
    state: str
    gap_us: int | None = None  # FRESH: how long the silence it ends lasted
    reason: str | None = None  # INTERRUPTED: why, as the transport said

    def summary(self) -> Summary:
        """{at_s, state, gap_s, reason}: gap_s and reason are None where they do not apply."""
        return {
            "at_s": round(self.at_us / 1e6, 3),
            "state": str(self.state),
            "gap_s": None if self.gap_us is None else round(self.gap_us / 1e6, 3),
            "reason": self.reason,
        }


class AppliedTimings:
    """The robot's `applied_cmd` timing: each command counted once, from its first report."""

    def __init__(self) -> None:
        self.frames = 0  # frames that carried applied_cmd
        self.commands = 0
        self.last_seq: int | None = None
        self.proc_us = StreamingHistogram()
        self.age_us = StreamingHistogram()

    def add(self, seq: int, proc_us: int, age_us: int) -> None:
        """One frame's applied_cmd; a sequence other than the last one is a new command."""
        self.frames += 1
        if seq != self.last_seq:
            self.commands += 1
            self.last_seq = seq
            self.proc_us.record(proc_us)
            self.age_us.record(age_us)

    def summary(self) -> Summary | None:
        """{frames, commands, last_seq, proc_us, age_us}, or None when no frame carried it."""
        if not self.frames:
            return None
        return {
            "frames": self.frames,
            "commands": self.commands,
            "last_seq": self.last_seq,
            "proc_us": _spread(self.proc_us),
            "age_us": _spread(self.age_us),
        }


class LinkWindow:
    """Telemetry link measurements over one window; see the module docstring."""

    def __init__(
        self,
        *,
        stale_after_s: float = STALE_AFTER_S,
        lost_after_s: float = LOST_AFTER_S,
        max_missing: int = 4096,
    ) -> None:
        self.stale_after_us = round(stale_after_s * 1e6)
        self.lost_after_us = round(lost_after_s * 1e6)
        self.frames = 0
        self.bytes = 0
        self.sequence = SequenceTracker(max_missing=max_missing)
        self.intervals_us = StreamingHistogram()
        self.fw_age_ms = StreamingHistogram()
        self.applied = AppliedTimings()
        self.health_dropped = 0
        self._first_size = 0
        self._last_us: int | None = None
        self._elapsed_us = 0
        self._health: deque[Transition] = deque()

    @property
    def started(self) -> bool:
        """True once the first frame arrived (the window starts there)."""
        return self._last_us is not None

    @property
    def elapsed_s(self) -> float:
        """Window time from the first frame to the last, in seconds (0 before two frames)."""
        return self._elapsed_us / 1e6

    @property
    def last_received_us(self) -> int | None:
        """The received_us of the latest frame, None before the first."""
        return self._last_us

    def offset_s(self, at_us: int) -> float:
        """The window time at `at_us` (same clock as received_us): 0 before the first frame."""
        return self._offset_us(at_us) / 1e6

    def _offset_us(self, at_us: int) -> int:
        if self._last_us is None:
            return 0
        return self._elapsed_us + max(0, at_us - self._last_us)

    def add(self, frame: TelemetryFrame) -> None:
        """Count one received frame."""
        message = frame.message
        if self._last_us is None:
            self._first_size = frame.size
        else:
            gap = max(0, frame.received_us - self._last_us)
            self.intervals_us.record(gap)
            silence = self._gap(gap)
            if silence:
                silence.append(Transition(self._elapsed_us + gap, LinkHealth.FRESH, gap_us=gap))
                self._keep(silence)
            self._elapsed_us += gap
        self._last_us = frame.received_us
        self.frames += 1
        self.bytes += frame.size
        if frame.state is None:  # the SDK protocol's RobotState has no fw_age_ms
            self.fw_age_ms.record(message.fw_age_ms)
        self.sequence.add(message.sequence, message.fw_timestamp_us)
        if message.HasField("applied_cmd"):
            applied = message.applied_cmd
            self.applied.add(applied.seq, applied.proc_us, applied.age_us)

    def note_interruption(self, reason: str, at_us: int) -> None:
        """The link dropped at `at_us` (same clock as received_us) and is being re-made."""
        self._keep([Transition(self._offset_us(at_us), INTERRUPTED, reason=reason)])

    def _gap(self, gap_us: int) -> list[Transition]:
        """The stale and lost transitions of a silence of `gap_us` after the last frame."""
        if gap_us <= self.stale_after_us:
            return []
        found = [Transition(self._elapsed_us + self.stale_after_us, LinkHealth.STALE)]
        if gap_us > self.lost_after_us:
            found.append(Transition(self._elapsed_us + self.lost_after_us, LinkHealth.LOST))
        return found

    def _keep(self, transitions: list[Transition]) -> None:
        for transition in transitions:
            if len(self._health) >= MAX_TRANSITIONS:
                self._health.popleft()
                self.health_dropped += 1
            self._health.append(transition)

    def summary(
        self, end_us: int | None = None, *, source: str = "live", undecodable: int = 0
    ) -> Summary:
        """What was measured, JSON-ready; None where nothing could be measured (never NaN).

        `end_us` is the end of the window (same clock as received_us): the
        silence after the last frame then counts (its stale and lost
        transitions, and the window's length). Without it the window ends at
        the last frame.
        """
        health = list(self._health)
        window_us = self._elapsed_us
        if end_us is not None and self._last_us is not None:
            trailing = max(0, end_us - self._last_us)
            health += self._gap(trailing)
            window_us += trailing
        health.sort(key=lambda transition: transition.at_us)  # interruptions fall in gaps
        span_s = self._elapsed_us / 1e6
        sequence = self.sequence
        expected = self.frames - sequence.duplicates + sequence.lost
        return {
            "source": source,
            "window_s": round(window_us / 1e6, 3),
            "frames": self.frames,
            "span_s": round(span_s, 6),
            "rate_hz": round((self.frames - 1) / span_s, 3) if span_s > 0 else None,
            "loss": round(sequence.lost / expected, 6) if expected > 0 else 0.0,
            "interval_ms": self._intervals(),
            "sequence": {**sequence.summary(), "expected": expected},
            "bytes": self.bytes,
            "bytes_per_s": round((self.bytes - self._first_size) / span_s, 1)
            if span_s > 0
            else None,
            "fw_age_ms": _spread(self.fw_age_ms, (0.5, 0.9, 0.99)),
            "applied_cmd": self.applied.summary(),
            "health": [transition.summary() for transition in health],
            "health_dropped": self.health_dropped,
            "undecodable": undecodable,
        }

    def _intervals(self) -> Summary | None:
        intervals = self.intervals_us
        if not intervals.count:
            return None
        found = intervals.percentiles((0.5, 0.99))
        return {
            "min": _ms(intervals.min),
            "mean": _ms(intervals.mean),
            "max": _ms(intervals.max),
            "p50": _ms(found[0.5]),
            "p99": _ms(found[0.99]),
            "jitter": _ms(intervals.stddev),
        }


def _ms(us: float | None) -> float | None:
    return None if us is None else round(us / 1000, 3)


def _spread(
    histogram: StreamingHistogram, fractions: tuple[float, ...] = (0.5, 0.99)
) -> Summary | None:
    """{p50, p99.., max} of `histogram` in its own unit, None when it is empty."""
    if not histogram.count:
        return None
    found = histogram.percentiles(fractions)
    spread: Summary = {f"p{round(f * 100)}": found[f] for f in fractions}
    spread["max"] = histogram.max
    return spread
