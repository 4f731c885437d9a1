"""A streaming histogram: percentiles over a run of any length, in fixed memory.

`StreamingHistogram` wraps `hdrh.histogram.HdrHistogram` (HdrHistogram's
Python port) for whole numbers in one unit (µs, ms, bytes). Every input is
taken without raising: a float is rounded, a value below 0 counts as 0, one
above `highest` as `highest`, and NaN is skipped (counted in `skipped`).

- `percentile(fraction)` is the nearest-rank percentile (the smallest recorded
  value with at least that share of the values at or below it), as
  `asimov_cli.model.link_stats.percentile` computes on a sorted list, to within
  the histogram's precision. The exact value's bucket is found, and its top
  reported, or the exact max or min when the bucket holds it (so a steady
  stream reads exactly): with 3 significant figures that is within 1/1000 of
  the exact value, and never outside min..max. Values below 2048 are exact.
- `count`, `min`, `max`, `mean` and `stddev` (population) are exact (kept aside
  from the buckets).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from hdrh.histogram import HdrHistogram  # type: ignore[import-untyped]

DEFAULT_HIGHEST = 3_600_000_000
"""The largest value told apart: an hour in µs (about 42 days in ms)."""


class StreamingHistogram:
    """Values in one unit, recorded one at a time; see the module docstring."""

    def __init__(self, highest: int = DEFAULT_HIGHEST, significant_figures: int = 3) -> None:
        self.highest = highest
        self._buckets = HdrHistogram(1, highest, significant_figures)
        self.count = 0
        self.skipped = 0
        self._min = 0
        self._max = 0
        self._mean = 0.0
        self._squares = 0.0  # Welford's sum of squared deviations from the mean

    def record(self, value: float) -> None:
        """Count one value (clamped into 0..highest; NaN is skipped)."""
        if math.isnan(value):
            self.skipped += 1
            return
        if value <= 0:
            number = 0
        elif value >= self.highest:
            number = self.highest
        else:
            number = round(value)
        self._buckets.record_value(number)
        if self.count == 0:
            self._min = self._max = number
        else:
            self._min = min(self._min, number)
            self._max = max(self._max, number)
        self.count += 1
        delta = number - self._mean
        self._mean += delta / self.count
        self._squares += delta * (number - self._mean)

    @property
    def min(self) -> int | None:
        """The smallest value recorded, None before any."""
        return self._min if self.count else None

    @property
    def max(self) -> int | None:
        """The largest value recorded, None before any."""
        return self._max if self.count else None

    @property
    def mean(self) -> float | None:
        """The mean of the values recorded, None before any."""
        return self._mean if self.count else None

    @property
    def stddev(self) -> float | None:
        """The population standard deviation of the values recorded, None before any."""
        return math.sqrt(max(0.0, self._squares / self.count)) if self.count else None

    def percentile(self, fraction: float) -> int | None:
        """The nearest-rank percentile, `fraction` in 0..1 (clamped); None before any value."""
        return self.percentiles([fraction])[fraction]

    def percentiles(self, fractions: Iterable[float]) -> dict[float, int | None]:
        """Several percentiles in one pass over the buckets, keyed by the fractions given."""
        wanted = list(fractions)
        if not self.count:
            return dict.fromkeys(wanted)
        targets = sorted((self._rank(fraction), fraction) for fraction in wanted)
        found: dict[float, int | None] = {}
        buckets = self._buckets
        seen = 0
        next_target = 0
        for index, count in enumerate(buckets.counts):
            if not count:
                continue
            seen += count
            while next_target < len(targets) and seen >= targets[next_target][0]:
                found[targets[next_target][1]] = self._bucket_value(index)
                next_target += 1
            if next_target == len(targets):
                break
        return {fraction: found.get(fraction, self._max) for fraction in wanted}

    def _bucket_value(self, index: int) -> int:
        """The value reported for the bucket at `index`: its top, or the exact max or min in it."""
        buckets = self._buckets
        value = buckets.get_value_from_index(index)
        low = int(buckets.get_lowest_equivalent_value(value))
        top = int(buckets.get_highest_equivalent_value(value))
        if low <= self._max <= top:
            return self._max
        if low <= self._min <= top:
            return self._min
        return top

    def _rank(self, fraction: float) -> int:
        share = 0.0 if math.isnan(fraction) else min(1.0, max(0.0, fraction))
        # The epsilon keeps 0.07 × 100 (7.000000000000001 in floats) at rank 7.
        return max(1, math.ceil(share * self.count - 1e-9))
