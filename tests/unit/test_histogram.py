"""StreamingHistogram: percentiles within its precision, exact moments, any input taken."""

from __future__ import annotations

import math
import statistics

from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.stats.histogram import DEFAULT_HIGHEST, StreamingHistogram

PRECISION = 1 / 1000  # 3 significant figures


def histogram_of(values: list[float]) -> StreamingHistogram:
    histogram = StreamingHistogram()
    for value in values:
        histogram.record(value)
    return histogram


def nearest_rank(ordered: list[int], percent: int) -> int:
    """The exact nearest-rank percentile, in integer arithmetic."""
    rank = max(1, -(-percent * len(ordered) // 100))
    return ordered[rank - 1]


@given(
    st.lists(st.integers(0, 10_000_000), min_size=1, max_size=400),
    st.lists(st.integers(0, 100), min_size=1, max_size=6),
)
def test_percentiles_are_the_exact_ones_within_the_precision(
    values: list[int], percents: list[int]
) -> None:
    histogram = histogram_of([float(v) for v in values])
    ordered = sorted(values)
    found = histogram.percentiles([p / 100 for p in percents])
    for percent in percents:
        exact = nearest_rank(ordered, percent)
        value = found[percent / 100]
        assert value is not None
        assert abs(value - exact) <= exact * PRECISION
        assert ordered[0] <= value <= ordered[-1]
        assert histogram.percentile(percent / 100) == value


@given(st.lists(st.integers(0, 10_000_000), min_size=1, max_size=400))
def test_count_min_max_mean_and_stddev_are_exact(values: list[int]) -> None:
    histogram = histogram_of([float(v) for v in values])
    assert histogram.count == len(values)
    assert (histogram.min, histogram.max) == (min(values), max(values))
    assert histogram.mean is not None and histogram.stddev is not None
    assert math.isclose(histogram.mean, statistics.fmean(values), rel_tol=1e-9, abs_tol=1e-6)
    assert math.isclose(histogram.stddev, statistics.pstdev(values), rel_tol=1e-6, abs_tol=1e-3)


def test_small_values_are_exact() -> None:
    histogram = histogram_of([float(v) for v in range(1, 101)])  # 1..100
    assert histogram.percentiles([0.0, 0.5, 0.9, 0.99, 1.0]) == {
        0.0: 1,
        0.5: 50,
        0.9: 90,
        0.99: 99,
        1.0: 100,
    }
    assert histogram.percentile(0.07) == 7  # 0.07 × 100 is 7.000000000000001 in floats


def test_empty_is_none() -> None:
    histogram = StreamingHistogram()
    assert histogram.count == 0
    assert (histogram.min, histogram.max, histogram.mean, histogram.stddev) == (None,) * 4
    assert histogram.percentiles([0.5, 0.99]) == {0.5: None, 0.99: None}


def test_odd_input_is_clamped_or_skipped_never_raised() -> None:
    histogram = histogram_of(
        [math.nan, -5.0, -math.inf, math.inf, 1e30, 2.4, float(DEFAULT_HIGHEST + 1)]
    )
    assert histogram.skipped == 1  # NaN
    assert histogram.count == 6
    assert histogram.min == 0 and histogram.max == DEFAULT_HIGHEST
    assert histogram.percentile(0.0) == 0
    assert histogram.percentile(0.5) == 2  # 0, 0, 2, ...
    assert histogram.percentile(1.0) == DEFAULT_HIGHEST
    assert histogram.percentile(math.nan) == 0  # a NaN share is read as 0
    assert histogram.percentile(7.0) == DEFAULT_HIGHEST  # beyond 1 is read as 1


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=50))
def test_any_float_is_taken(values: list[float]) -> None:
    histogram = histogram_of(values)
    assert histogram.count + histogram.skipped == len(values)
    for value in histogram.percentiles([0.0, 0.5, 1.0]).values():
        assert value is None or 0 <= value <= DEFAULT_HIGHEST
    if histogram.count:
        assert histogram.mean is not None and math.isfinite(histogram.mean)
        assert histogram.stddev is not None and math.isfinite(histogram.stddev)
