"""LinkStats: link health from hand-made telemetry frames."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model.link_stats import LinkStats, percentile
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.wire import edge_cloud_pb2 as pb


def frame(
    sequence: int, at_s: float, fw_age_ms: int = 2, fw_us: int | None = None, **fields: object
) -> TelemetryFrame:
    message = pb.EdgeTelemetry(
        sequence=sequence,
        fw_age_ms=fw_age_ms,
        fw_timestamp_us=fw_us if fw_us is not None else 42_000_000 + round(at_s * 1e6),
        **fields,  # type: ignore[arg-type]
    )
    return TelemetryFrame(message, round(at_s * 1e6), at_s)


def stats_of(*frames: TelemetryFrame) -> LinkStats:
    stats = LinkStats()
    for item in frames:
        stats.add(item)
    return stats


def test_nothing_measured_is_none_not_a_crash() -> None:
    summary = LinkStats().summary()
    assert summary["frames"] == 0
    assert summary["rate_hz"] is None
    assert summary["interval_ms"] is None and summary["fw_age_ms"] is None
    assert summary["applied_cmd"] is None
    one = stats_of(frame(5, 1.0)).summary()
    assert one["frames"] == 1 and one["rate_hz"] is None and one["interval_ms"] is None
    assert one["fw_age_ms"] == {"p50": 2, "p95": 2, "max": 2}


def test_rate_intervals_and_fw_age_of_a_steady_10_hz_stream() -> None:
    ages = [1, 2, 2, 3, 2, 2, 9, 2, 2, 2, 2]
    stats = stats_of(*(frame(i + 1, i * 0.1, age) for i, age in enumerate(ages)))
    summary = stats.summary()
    assert summary["frames"] == 11
    assert summary["span_s"] == 1.0
    assert summary["rate_hz"] == 10.0
    assert summary["interval_ms"] == {"min": 100.0, "p50": 100.0, "max": 100.0}
    assert summary["fw_age_ms"] == {"p50": 2, "p95": 9, "max": 9}
    assert summary["sequence"] == {
        "first": 1,
        "last": 11,
        "lost": 0,
        "reordered": 0,
        "duplicates": 0,
        "restarts": 0,
    }


def test_uneven_arrivals_give_min_and_max_interval() -> None:
    summary = stats_of(frame(1, 0.0), frame(2, 0.05), frame(3, 0.35)).summary()
    assert summary["interval_ms"] == {"min": 50.0, "p50": 50.0, "max": 300.0}


def test_gaps_are_lost_until_a_late_frame_fills_them() -> None:
    stats = stats_of(frame(1, 0.0), frame(2, 0.1), frame(5, 0.2))  # 3 and 4 missing
    assert (stats.lost, stats.reordered) == (2, 0)
    stats.add(frame(3, 0.3))  # 3 arrives late
    stats.add(frame(5, 0.4))  # a repeat
    summary = stats.summary()["sequence"]
    assert summary == {
        "first": 1,
        "last": 5,
        "lost": 1,
        "reordered": 1,
        "duplicates": 1,
        "restarts": 0,
    }


def test_the_sequence_wraps_at_uint32() -> None:
    stats = stats_of(frame(2**32 - 2, 0.0), frame(2**32 - 1, 0.1), frame(1, 0.2))
    assert (stats.lost, stats.reordered, stats.restarts) == (1, 0, 0)  # 0 was skipped


def test_a_restart_is_counted_not_taken_for_loss_or_reordering() -> None:
    # The sequence falls back by more than 1000: a restarted robot.
    stats = stats_of(frame(5000, 0.0), frame(5001, 0.1), frame(1, 0.2), frame(2, 0.3))
    assert (stats.lost, stats.reordered, stats.duplicates, stats.restarts) == (0, 0, 0, 1)
    # The firmware clock falls back by more than 1 s, whatever the sequence says.
    clock = stats_of(frame(10, 0.0, fw_us=90_000_000), frame(9, 0.1, fw_us=1_000_000))
    assert (clock.restarts, clock.duplicates) == (1, 0)


def test_the_latest_applied_cmd_is_reported() -> None:
    applied = pb.AppliedCommandTiming(seq=7, recv_us=123, proc_us=250, age_us=4000)
    later = pb.AppliedCommandTiming(seq=8, recv_us=456, proc_us=300, age_us=1000)
    stats = stats_of(frame(1, 0.0, applied_cmd=applied), frame(2, 0.1))
    assert stats.summary()["applied_cmd"] == {
        "seq": 7,
        "recv_us": 123,
        "proc_us": 250,
        "age_us": 4000,
    }
    stats.add(frame(3, 0.2, applied_cmd=later))
    assert stats.summary()["applied_cmd"] == {
        "seq": 8,
        "recv_us": 456,
        "proc_us": 300,
        "age_us": 1000,
    }


def test_memory_is_bounded() -> None:
    stats = LinkStats(max_samples=16)
    for i in range(1000):
        stats.add(frame(1 + i * 3, i * 0.1, fw_age_ms=i))  # two lost before each frame
    assert len(stats._ages) == 16 and len(stats._intervals) == 16
    assert len(stats._missing) <= 16
    summary = stats.summary()
    assert summary["frames"] == 1000
    assert summary["sequence"]["lost"] == 2 * 999  # type: ignore[index]
    assert summary["fw_age_ms"]["max"] == 999  # type: ignore[index]


@given(st.lists(st.integers(0, 10_000), min_size=1), st.floats(0.0, 1.0))
def test_percentile_is_an_element_at_or_above_that_share(values: list[int], share: float) -> None:
    ordered = sorted(values)
    result = percentile(ordered, share)
    assert result in ordered
    assert sum(v <= result for v in ordered) >= share * len(ordered)


@given(st.lists(st.integers(1, 200), max_size=60))
def test_lost_plus_received_covers_the_sequence_range(steps: list[int]) -> None:
    sequences = [1]
    for step in steps:
        sequences.append(sequences[-1] + step)
    stats = stats_of(*(frame(s, i * 0.1) for i, s in enumerate(sequences)))
    assert stats.frames + stats.lost == sequences[-1] - sequences[0] + 1


def test_the_rate_is_read_from_receive_times_so_a_replay_measures_the_recorded_link() -> None:
    # A replay as fast as possible: delivered in the same instant, received 100 ms apart.
    frames = [
        TelemetryFrame(pb.EdgeTelemetry(sequence=i), 1_700_000_000_000_000 + i * 100_000, 5.0)
        for i in range(11)
    ]
    summary = stats_of(*frames).summary()
    assert summary["rate_hz"] == 10.0
    assert summary["interval_ms"] == {"min": 100.0, "p50": 100.0, "max": 100.0}
