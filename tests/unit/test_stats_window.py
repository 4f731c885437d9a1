"""LinkWindow: one `asimov stats` window measured from hand-made telemetry frames."""

from __future__ import annotations

import json
import math
from dataclasses import replace

from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model.state import TelemetryFrame
from asimov_cli.stats.link_window import MAX_TRANSITIONS, LinkWindow
from asimov_cli.wire import edge_cloud_pb2 as pb

WALL_US = 1_700_000_000_000_000


def frame(
    sequence: int,
    at_s: float,
    *,
    size: int = 100,
    fw_age_ms: int = 2,
    fw_us: int | None = None,
    **fields: object,
) -> TelemetryFrame:
    """A frame received at `at_s` (wall clock, from WALL_US); `size` bytes on the wire."""
    message = pb.EdgeTelemetry(
        sequence=sequence,
        fw_age_ms=fw_age_ms,
        fw_timestamp_us=fw_us if fw_us is not None else 42_000_000 + round(at_s * 1e6),
        **fields,  # type: ignore[arg-type]
    )
    # received_mono is deliberately unrelated: the window reads received_us only.
    return TelemetryFrame(message, WALL_US + round(at_s * 1e6), 99.0 - at_s, size)


def window_of(*frames: TelemetryFrame) -> LinkWindow:
    window = LinkWindow()
    for item in frames:
        window.add(item)
    return window


def at(seconds: float) -> int:
    return WALL_US + round(seconds * 1e6)


def states(summary: dict[str, object]) -> list[tuple[float, str, float | None]]:
    health = summary["health"]
    assert isinstance(health, list)
    return [(item["at_s"], item["state"], item["gap_s"]) for item in health]


def test_rate_intervals_and_jitter_are_exact() -> None:
    # Intervals 100, 200 and 100 ms: 3 intervals over 0.4 s.
    summary = window_of(frame(1, 0.0), frame(2, 0.1), frame(3, 0.3), frame(4, 0.4)).summary()
    assert summary["frames"] == 4
    assert summary["window_s"] == 0.4 and summary["span_s"] == 0.4
    assert summary["rate_hz"] == 7.5
    jitter = round(math.sqrt(((100 - 400 / 3) ** 2 * 2 + (200 - 400 / 3) ** 2) / 3), 3)
    assert summary["interval_ms"] == {
        "min": 100.0,
        "mean": 133.333,
        "max": 200.0,
        "p50": 100.0,
        "p99": 200.0,
        "jitter": jitter,  # the population standard deviation: 47.14 ms
    }
    assert summary["loss"] == 0.0 and summary["health"] == []


def test_a_steady_stream_has_no_jitter() -> None:
    summary = window_of(*(frame(i + 1, i * 0.02) for i in range(51))).summary()
    assert summary["rate_hz"] == 50.0
    interval = summary["interval_ms"]
    assert isinstance(interval, dict)
    assert interval["jitter"] == 0.0 and interval["p50"] == interval["p99"] == 20.0


def test_loss_is_lost_over_expected() -> None:
    # 1..8 expected, 3 and 7 lost.
    summary = window_of(*(frame(s, i * 0.1) for i, s in enumerate([1, 2, 4, 5, 6, 8]))).summary()
    assert summary["loss"] == 0.25
    assert summary["sequence"] == {
        "first": 1,
        "last": 8,
        "lost": 2,
        "reordered": 0,
        "duplicates": 0,
        "restarts": 0,
        "expected": 8,
    }


def test_a_late_frame_is_reordered_not_lost_and_a_repeat_is_a_duplicate() -> None:
    summary = window_of(
        frame(1, 0.0), frame(2, 0.1), frame(4, 0.2), frame(3, 0.3), frame(4, 0.4)
    ).summary()
    sequence = summary["sequence"]
    assert isinstance(sequence, dict)
    assert (sequence["lost"], sequence["reordered"], sequence["duplicates"]) == (0, 1, 1)
    assert sequence["expected"] == 4  # 5 frames, one of them a duplicate
    assert summary["loss"] == 0.0


def test_a_restart_is_neither_loss_nor_reordering() -> None:
    window = window_of(frame(5000, 0.0), frame(5001, 0.1), frame(1, 0.2), frame(3, 0.3))
    summary = window.summary()
    sequence = summary["sequence"]
    assert isinstance(sequence, dict)
    assert (sequence["restarts"], sequence["lost"], sequence["reordered"]) == (1, 1, 0)
    assert (sequence["first"], sequence["last"]) == (5000, 3)
    assert summary["loss"] == 0.2  # 2 of the restarted robot's frames lost: 1 of 5 expected


def test_bytes_per_second_come_from_the_wire_sizes() -> None:
    summary = window_of(
        frame(1, 0.0, size=100), frame(2, 0.5, size=200), frame(3, 1.0, size=300)
    ).summary()
    assert summary["bytes"] == 600
    # The first frame opens the span: 500 bytes arrived over the 1 s after it.
    assert summary["bytes_per_s"] == 500.0


def test_fw_age_percentiles() -> None:
    summary = window_of(*(frame(i + 1, i * 0.1, fw_age_ms=i + 1) for i in range(100))).summary()
    assert summary["fw_age_ms"] == {"p50": 50, "p90": 90, "p99": 99, "max": 100}


def test_applied_cmd_counts_each_command_once_from_its_first_report() -> None:
    first = pb.AppliedCommandTiming(seq=7, recv_us=1, proc_us=250, age_us=4000)
    again = pb.AppliedCommandTiming(seq=7, recv_us=1, proc_us=250, age_us=104_000)
    second = pb.AppliedCommandTiming(seq=8, recv_us=2, proc_us=300, age_us=1000)
    summary = window_of(
        frame(1, 0.0),
        frame(2, 0.1, applied_cmd=first),
        frame(3, 0.2, applied_cmd=again),
        frame(4, 0.3, applied_cmd=second),
        frame(5, 0.4, applied_cmd=second),
    ).summary()
    assert summary["applied_cmd"] == {
        "frames": 4,
        "commands": 2,
        "last_seq": 8,
        "proc_us": {"p50": 250, "p99": 300, "max": 300},
        "age_us": {"p50": 1000, "p99": 4000, "max": 4000},
    }


def test_health_transitions_from_a_short_and_a_long_gap() -> None:
    window = window_of(
        frame(1, 0.0),
        frame(2, 0.1),
        frame(3, 0.8),  # 0.7 s gap: stale 0.5 s after frame 2
        frame(4, 0.9),
        frame(5, 3.4),  # 2.5 s gap: stale, then lost 2 s after frame 4
        frame(6, 3.5),
    )
    assert states(window.summary()) == [
        (0.6, "stale", None),
        (0.8, "fresh", 0.7),
        (1.4, "stale", None),
        (2.9, "lost", None),
        (3.4, "fresh", 2.5),
    ]


def test_a_gap_of_exactly_the_threshold_is_not_stale() -> None:
    assert window_of(frame(1, 0.0), frame(2, 0.5)).summary()["health"] == []


def test_trailing_silence_counts_when_the_window_end_is_given() -> None:
    window = window_of(frame(1, 0.0), frame(2, 0.1))
    assert window.summary()["health"] == []  # ends at the last frame
    summary = window.summary(at(3.1))
    assert summary["window_s"] == 3.1 and summary["span_s"] == 0.1
    assert states(summary) == [(0.6, "stale", None), (2.1, "lost", None)]
    assert summary["rate_hz"] == 10.0  # measured between frames
    assert states(window.summary(at(0.7))) == [(0.6, "stale", None)]
    assert window.summary(at(3.1))["health"] == summary["health"]  # asking twice is the same


def test_interruptions_are_kept_in_time_order() -> None:
    window = window_of(frame(1, 0.0), frame(2, 0.1))
    window.note_interruption("reconnecting: \x1b[2J", at(1.5))  # during a silence
    window.add(frame(3, 3.1))
    summary = window.summary()
    health = summary["health"]
    assert isinstance(health, list)
    assert [(item["at_s"], item["state"]) for item in health] == [
        (0.6, "stale"),
        (1.5, "interrupted"),
        (2.1, "lost"),
        (3.1, "fresh"),
    ]
    assert health[1]["reason"] == "reconnecting: \x1b[2J"  # exact in JSON; escaped on screen


def test_a_clock_that_runs_back_counts_as_no_time() -> None:
    # A replay that starts over: received_us falls back to the start.
    window = window_of(frame(1, 0.0), frame(2, 0.1), frame(3, 0.0), frame(4, 0.1))
    summary = window.summary()
    assert summary["span_s"] == 0.2
    interval = summary["interval_ms"]
    assert isinstance(interval, dict) and interval["min"] == 0.0


def test_nothing_measured_is_null_never_nan() -> None:
    empty = LinkWindow().summary(at(5.0), source="recording", undecodable=3)
    assert empty["source"] == "recording" and empty["undecodable"] == 3
    assert empty["frames"] == 0 and empty["window_s"] == 0.0
    assert empty["rate_hz"] is None and empty["interval_ms"] is None
    assert empty["fw_age_ms"] is None and empty["applied_cmd"] is None
    assert empty["bytes_per_s"] is None and empty["loss"] == 0.0
    assert empty["sequence"] == {
        "first": None,
        "last": None,
        "lost": 0,
        "reordered": 0,
        "duplicates": 0,
        "restarts": 0,
        "expected": 0,
    }
    assert empty["health"] == []
    one = window_of(frame(9, 0.0)).summary()
    assert one["frames"] == 1 and one["rate_hz"] is None and one["interval_ms"] is None
    assert one["fw_age_ms"] == {"p50": 2, "p90": 2, "p99": 2, "max": 2}
    json.dumps(empty, allow_nan=False)
    json.dumps(one, allow_nan=False)


def test_the_health_list_is_bounded_and_keeps_the_latest() -> None:
    window = LinkWindow()
    for i in range(MAX_TRANSITIONS):  # each 1 s gap: stale, then fresh
        window.add(frame(i + 1, float(i)))
    summary = window.summary()
    health = summary["health"]
    assert isinstance(health, list) and len(health) == MAX_TRANSITIONS
    assert summary["health_dropped"] == 2 * (MAX_TRANSITIONS - 1) - MAX_TRANSITIONS
    assert health[-1]["at_s"] == float(MAX_TRANSITIONS - 1)


@given(
    st.lists(
        st.tuples(st.integers(0, 2**32 - 1), st.integers(0, 5_000_000), st.integers(0, 70_000)),
        max_size=60,
    )
)
def test_any_stream_gives_a_finite_summary(items: list[tuple[int, int, int]]) -> None:
    window = LinkWindow()
    at_us = WALL_US
    for sequence, gap_us, size in items:
        at_us += gap_us
        window.add(replace(frame(sequence, 0.0, size=size), received_us=at_us))
    summary = window.summary(at_us + 1_000_000)
    json.dumps(summary, allow_nan=False)
    loss = summary["loss"]
    assert isinstance(loss, float) and 0.0 <= loss <= 1.0
    sequence = summary["sequence"]
    assert isinstance(sequence, dict)
    assert sequence["expected"] == len(items) - sequence["duplicates"] + sequence["lost"]
