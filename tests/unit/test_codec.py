"""Command builders refuse every bad value with one clear sentence; envelopes count up."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire.codec import CommandError

LIMITS = {"vx": 2.0, "vy": 1.0, "vyaw": 2.0}
ZEROS = [0.0] * 25
NOT_NUMBERS: list[Any] = [True, False, "0.5", None, [0.1], b"1"]


def rejects(build: Callable[[], object], *words: str) -> str:
    """Run `build`, expect CommandError, and check its message names `words`."""
    with pytest.raises(CommandError) as caught:
        build()
    message = str(caught.value)
    assert "\n" not in message and message
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"
    return message


@pytest.mark.parametrize("axis", LIMITS)
@given(data=st.data())
def test_velocity_inside_the_range_is_sent_as_given(axis: str, data: st.DataObject) -> None:
    limit = LIMITS[axis]
    value = data.draw(st.floats(-limit, limit, width=32))
    cmd = codec.velocity(**{axis: value})
    assert getattr(cmd, axis) == value


@pytest.mark.parametrize("axis", LIMITS)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_velocity_boundary_is_accepted(axis: str, sign: float) -> None:
    cmd = codec.velocity(**{axis: sign * LIMITS[axis]})
    assert getattr(cmd, axis) == sign * LIMITS[axis]


@pytest.mark.parametrize("axis", LIMITS)
@given(data=st.data())
def test_velocity_outside_the_range_is_refused(axis: str, data: st.DataObject) -> None:
    limit = LIMITS[axis]
    value = data.draw(
        st.one_of(
            st.floats(min_value=limit, exclude_min=True),
            st.floats(max_value=-limit, exclude_max=True),
        ).filter(math.isfinite)
    )
    message = rejects(lambda: codec.velocity(**{axis: value}), axis, "outside")
    assert re.search(rf"{-limit:g}\.\.{limit:g}", message)


@pytest.mark.parametrize("axis", LIMITS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_velocity_non_finite_is_refused(axis: str, value: float) -> None:
    rejects(lambda: codec.velocity(**{axis: value}), axis, "finite")


@pytest.mark.parametrize("axis", LIMITS)
@pytest.mark.parametrize("value", NOT_NUMBERS, ids=repr)
def test_velocity_that_is_not_a_number_is_refused(axis: str, value: Any) -> None:
    rejects(lambda: codec.velocity(**{axis: value}), axis, "must be a number")


def test_integers_are_numbers_and_zero_velocity_is_all_zero() -> None:
    assert codec.velocity(vx=1, vy=-1, vyaw=2).vx == 1.0
    stop = codec.zero_velocity()
    assert (stop.vx, stop.vy, stop.vyaw) == (0.0, 0.0, 0.0)


def test_modes_by_name() -> None:
    assert codec.mode("STAND").mode == pb.MODE_STAND
    assert codec.mode("DAMP").mode == pb.MODE_DAMP
    rejects(lambda: codec.mode("MOVE"), "STAND or DAMP", "MOVE")  # type: ignore[arg-type]


# ------------------------------------------------------------------ segments


@given(
    positions=st.lists(st.floats(-3.0, 3.0, width=32), min_size=25, max_size=25),
    kp=st.one_of(st.none(), st.lists(st.floats(0.0, 500.0, width=32), min_size=25, max_size=25)),
    kd=st.one_of(st.none(), st.lists(st.floats(0.0, 5.0, width=32), min_size=25, max_size=25)),
    duration=st.floats(0.0, 10.0, width=32),
)
def test_a_valid_segment_keeps_every_value(
    positions: list[float], kp: list[float] | None, kd: list[float] | None, duration: float
) -> None:
    seg = codec.joint_segment(positions, kp, kd, duration)
    assert list(seg.positions) == positions
    assert list(seg.kp) == (kp or [])
    assert list(seg.kd) == (kd or [])
    assert seg.duration == duration


@pytest.mark.parametrize("count", [0, 1, 24, 26, 50])
def test_segment_needs_exactly_25_positions(count: int) -> None:
    rejects(lambda: codec.joint_segment([0.0] * count), "25 positions", f"got {count}")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("index", [0, 13, 24])
def test_segment_refuses_a_non_finite_position(bad: float, index: int) -> None:
    positions = list(ZEROS)
    positions[index] = bad
    rejects(lambda: codec.joint_segment(positions), f"positions[{index}]", "finite")


@given(st.floats(min_value=3.4028236e38, allow_infinity=False), st.sampled_from([1.0, -1.0]))
def test_finite_values_too_big_for_float32_are_refused(big: float, sign: float) -> None:
    # Such a value passes isfinite() but would reach the robot as infinity.
    positions = list(ZEROS)
    positions[3] = sign * big
    rejects(lambda: codec.joint_segment(positions), "positions[3]", "32-bit float")
    rejects(lambda: codec.joint_segment(ZEROS, duration=big), "duration", "32-bit float")


def test_the_largest_float32_position_is_sent_as_is() -> None:
    seg = codec.joint_segment([codec.FLOAT32_MAX, *ZEROS[1:]])
    assert pb.JointSegment.FromString(seg.SerializeToString()).positions[0] == codec.FLOAT32_MAX


@pytest.mark.parametrize("gain", ["kp", "kd"])
@pytest.mark.parametrize("count", [1, 24, 26])
def test_gains_are_all_25_or_none(gain: str, count: int) -> None:
    rejects(lambda: codec.joint_segment(ZEROS, **{gain: [1.0] * count}), gain, "25 values")
    assert list(getattr(codec.joint_segment(ZEROS, **{gain: []}), gain)) == []


@pytest.mark.parametrize(
    ("gain", "value", "limit"),
    [
        ("kp", 500.001, "0..500"),
        ("kp", -0.001, "0..500"),
        ("kd", 5.0001, "0..5"),
        ("kd", -1.0, "0..5"),
    ],
)
def test_gains_outside_their_range_are_refused(gain: str, value: float, limit: str) -> None:
    gains = [1.0] * 25
    gains[7] = value
    rejects(lambda: codec.joint_segment(ZEROS, **{gain: gains}), f"{gain}[7]", limit)


@pytest.mark.parametrize(("gain", "top"), [("kp", 500.0), ("kd", 5.0)])
def test_gains_at_their_limits_are_accepted(gain: str, top: float) -> None:
    seg = codec.joint_segment(ZEROS, **{gain: [0.0] * 12 + [top] * 13})
    assert max(getattr(seg, gain)) == top


@given(st.floats(max_value=0.0, exclude_max=True, allow_infinity=False))
def test_negative_duration_is_refused(duration: float) -> None:
    rejects(lambda: codec.joint_segment(ZEROS, duration=duration), "duration", "negative")


def test_trajectories() -> None:
    seg = codec.joint_segment(ZEROS)
    full = codec.full_trajectory([seg, seg], upper_only=True)
    assert full.WhichOneof("source") == "full" and len(full.full.segments) == 2
    assert full.upper_only
    stored = codec.stored_trajectory("wave")
    assert stored.WhichOneof("source") == "id" and stored.id == "wave"
    rejects(lambda: codec.full_trajectory([]), "at least one segment")
    for empty in ("", "   ", "\t\n"):
        rejects(lambda empty=empty: codec.stored_trajectory(empty), "id", "empty")


# ----------------------------------------------------------------- envelopes


def ticking(start: int = 1_700_000_000_000_000, step: int = 1_234) -> Callable[[], int]:
    times: Iterator[int] = iter(range(start, start + 10**9, step))
    return lambda: next(times)


@given(st.lists(st.sampled_from(["velocity", "mode", "trajectory"]), min_size=1, max_size=30))
def test_sequence_counts_up_by_one_and_time_comes_from_the_clock(kinds: list[str]) -> None:
    bodies = {
        "velocity": codec.velocity(0.3),
        "mode": codec.mode("DAMP"),
        "trajectory": codec.stored_trajectory("wave"),
    }
    encoder = codec.CommandEncoder(ticking(), first_sequence=41)
    sent = [encoder.envelope(bodies[kind]) for kind in kinds]
    assert [c.sequence for c in sent] == list(range(41, 41 + len(kinds)))
    assert [c.timestamp_us for c in sent] == [
        1_700_000_000_000_000 + 1_234 * i for i in range(len(kinds))
    ]
    assert [c.WhichOneof("command") for c in sent] == kinds
    assert encoder.next_sequence == 41 + len(kinds)


def test_sequence_wraps_like_the_uint32_it_travels_in_and_skips_0() -> None:
    encoder = codec.CommandEncoder(ticking(), first_sequence=2**32 - 1)
    assert encoder.envelope(codec.zero_velocity()).sequence == 2**32 - 1
    assert encoder.envelope(codec.zero_velocity()).sequence == 1
    assert codec.CommandEncoder(ticking(), first_sequence=0).next_sequence == 1


def test_default_clock_is_wall_time_in_microseconds() -> None:
    before = codec.now_us()
    cmd = codec.CommandEncoder().envelope(codec.zero_velocity())
    assert before <= cmd.timestamp_us <= codec.now_us()
    assert cmd.sequence == 1


def test_oversize_envelope_is_refused_and_uses_no_sequence_number() -> None:
    seg = codec.joint_segment([0.123] * 25, kp=[100.5] * 25, kd=[1.5] * 25, duration=0.02)
    encoder = codec.CommandEncoder(lambda: 1_700_000_000_000_000)

    def size(count: int) -> int:
        body = codec.full_trajectory([seg] * count)
        return pb.CloudCommand(timestamp_us=1, sequence=1, trajectory=body).ByteSize()

    most = max(n for n in range(1, 200) if size(n) <= 15 * 1024)
    assert 10 < most < 199
    accepted = encoder.envelope(codec.full_trajectory([seg] * most))
    assert accepted.ByteSize() <= 15 * 1024
    sequence = encoder.next_sequence
    rejects(
        lambda: encoder.envelope(codec.full_trajectory([seg] * (most + 1))),
        "bytes",
        str(15 * 1024),
    )
    assert encoder.next_sequence == sequence


def test_envelope_refuses_what_is_not_a_command_body() -> None:
    encoder = codec.CommandEncoder(ticking())
    rejects(lambda: encoder.envelope(pb.EdgeTelemetry()), "EdgeTelemetry")  # type: ignore[arg-type]
    assert encoder.next_sequence == 1


# ------------------------------------------------ sequence across processes
def test_clock_seeded_sequence_starts_at_the_clock_in_10ms_units() -> None:
    now = [1_700_000_000_123_456]
    encoder = codec.CommandEncoder(lambda: now[0], clock_seeded=True)
    first = encoder.envelope(codec.zero_velocity()).sequence
    assert first == (1_700_000_000_123_456 // 10_000) & 0xFFFFFFFF
    # Faster than the clock: one up per command.
    assert encoder.envelope(codec.zero_velocity()).sequence == first + 1
    now[0] += 1_000_000  # a second later: the clock is ahead again, and wins
    assert encoder.envelope(codec.zero_velocity()).sequence == first + 100


@given(
    start_us=st.integers(0, 2**63),
    gap_us=st.integers(0, 10**9),
    commands=st.integers(1, 50),
)
def test_a_process_started_later_never_sends_a_lower_sequence(
    start_us: int, gap_us: int, commands: int
) -> None:
    # The earlier process sends at 10 Hz, under the 100/s the rule allows.
    clock = [start_us]
    earlier = codec.CommandEncoder(lambda: clock[0], clock_seeded=True)
    sent = []
    for _ in range(commands):
        sent.append(earlier.envelope(codec.velocity(0.3)).sequence)
        clock[0] += 100_000
    clock[0] += gap_us
    later = codec.CommandEncoder(lambda: clock[0], clock_seeded=True)
    first_later = later.envelope(codec.zero_velocity()).sequence
    for previous in sent:
        assert previous == first_later or codec.serial_ahead(first_later, previous)
    assert 0 not in sent and first_later != 0


def test_clock_seeded_sequence_skips_zero_on_wrap() -> None:
    wrap_us = 2**32 * 10_000
    encoder = codec.CommandEncoder(lambda: wrap_us - 10_000, clock_seeded=True)
    assert encoder.envelope(codec.zero_velocity()).sequence == 2**32 - 1
    assert encoder.envelope(codec.zero_velocity()).sequence == 1
