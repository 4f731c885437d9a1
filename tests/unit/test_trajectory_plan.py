"""Trajectory plans: interpolation, speed checks, the ramp, held joints and the summary."""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asimov_cli.model.joints import (
    DEFAULT_LIMITS,
    JOINT_INDEX,
    JOINT_NAMES,
    ankle_motors,
    ankle_pitch_roll,
    check_positions,
)
from asimov_cli.motion.start_pose import StartPoseError
from asimov_cli.motion.trajectory_file import Keyframes, TrajectoryFileError
from asimov_cli.motion.trajectory_plan import (
    RAMP_MIN_S,
    Interp,
    TrajectoryPlan,
    plan_trajectory,
)
from asimov_cli.motion.trajectory_speed import SpeedChannels, speed_channels
from asimov_cli.session.errors import UsageError

ELBOW = JOINT_INDEX["R_Elbow"]
L_A, L_B = JOINT_INDEX["L_Ankle_A"], JOINT_INDEX["L_Ankle_B"]


def keyframes(
    times: Sequence[float],
    columns: dict[str, Sequence[float]],
    lines: Sequence[int] | None = None,
) -> Keyframes:
    """Keyframes as the loader makes them (columns in firmware order)."""
    names = sorted(columns, key=JOINT_INDEX.__getitem__)
    return Keyframes(
        source=Path("test.json" if lines is None else "test.csv"),
        joints=tuple(JOINT_INDEX[n] for n in names),
        times=np.array(times, dtype=float),
        positions=np.array([columns[n] for n in names], dtype=float).T.copy(),
        kp=None,
        kd=None,
        upper_only=False,
        lines=None if lines is None else tuple(lines),
    )


def pose(**values: float) -> list[float]:
    result = [0.0] * 25
    for name, value in values.items():
        result[JOINT_INDEX[name]] = value
    return result


START = pose(R_Elbow=-0.3, L_Knee=0.5, R_Knee=-0.5)


def max_steps(plan: TrajectoryPlan) -> tuple[np.ndarray, SpeedChannels]:
    """Largest change between consecutive samples per speed channel (all 25 joints)."""
    channels = speed_channels(range(25))
    values = channels.values(np.asarray(plan.segments))
    return np.abs(np.diff(values, axis=0)).max(axis=0, initial=0.0), channels


# ------------------------------------------------------------ interpolation


def test_linear_interpolation_is_a_straight_line_between_keyframes() -> None:
    frames = keyframes([0.0, 1.0], {"R_Elbow": [-0.3, -1.3]})
    plan = plan_trajectory(frames, None, rate_hz=10, interp=Interp.LINEAR)
    assert plan.segment_count == 11 and plan.duration_s == 1.0
    assert plan.segments[:, ELBOW] == pytest.approx(np.linspace(-0.3, -1.3, 11))
    assert plan.peak is not None and plan.peak.speed == pytest.approx(1.0)


def test_minimum_jerk_starts_and_ends_exactly_and_is_halfway_at_the_middle() -> None:
    frames = keyframes([0.0, 2.0], {"R_Elbow": [-0.3, -1.3]})
    plan = plan_trajectory(frames, None, rate_hz=10, interp=Interp.MINJERK)
    elbow = plan.segments[:, ELBOW]
    assert elbow[0] == -0.3 and elbow[-1] == -1.3
    assert elbow[10] == pytest.approx(-0.8)
    share = 10 * 0.25**3 - 15 * 0.25**4 + 6 * 0.25**5  # a quarter of the way in time
    assert elbow[5] == pytest.approx(-0.3 - share)
    assert np.all(np.diff(elbow) <= 0)  # no overshoot: monotonic between keyframes
    peak = plan.peak
    assert peak is not None
    assert (peak.joint, peak.at_s, peak.span) == ("R_Elbow", 1.0, "keyframes 1-2")
    assert peak.speed == pytest.approx(1.875 * 1.0 / 2.0)
    assert (peak.limit, peak.allowed) == (9.32, pytest.approx(4.66))


def test_the_last_segment_is_the_final_keyframe_even_off_the_sample_grid() -> None:
    frames = keyframes([0.0, 0.55], {"R_Elbow": [-0.3, -0.5]})
    plan = plan_trajectory(frames, None, rate_hz=10)
    assert plan.segment_count == 7  # 0.0 .. 0.5 and then 0.55
    assert plan.segments[-1, ELBOW] == -0.5
    assert plan.segment_duration_s == pytest.approx(0.1)


def test_a_dry_run_marks_the_joints_it_cannot_know_and_cannot_be_sent() -> None:
    plan = plan_trajectory(keyframes([0.0, 1.0], {"R_Elbow": [-0.3, -0.5]}), None)
    assert not plan.sendable and plan.ramp_s is None
    assert np.isnan(plan.segments[:, JOINT_INDEX["L_Knee"]]).all()
    summary = plan.summary()
    assert summary["ramp_s"] == "computed at start from the measured pose"
    ranges = summary["ranges"]
    assert isinstance(ranges, dict)
    assert ranges["L_Knee"] == {"min": None, "max": None, "moved": False}
    assert ranges["R_Elbow"] == {"min": -0.5, "max": -0.3, "moved": True}


# ------------------------------------------------------------- speed checks


def test_a_span_too_fast_names_file_span_joint_speed_and_how_to_override() -> None:
    frames = keyframes([0.0, 0.5, 0.7], {"R_Elbow": [-0.3, -0.3, -1.2]}, lines=[2, 3, 5])
    with pytest.raises(TrajectoryFileError) as caught:
        plan_trajectory(frames, None)
    message = str(caught.value)
    assert re.fullmatch(
        r"test\.csv: lines 3-5: R_Elbow would move at 8\.44 rad/s \(minjerk peak\), over the "
        r"allowed 4\.66 rad/s \(0\.5 of its 9\.32 rad/s limit\); space the keyframes further "
        r"apart or raise --speed-fraction \(at most 1\)",
        message,
    )
    assert caught.value.exit_code == 2


def test_the_speed_fraction_and_interp_decide_what_is_too_fast() -> None:
    frames = keyframes([0.0, 0.2], {"R_Elbow": [-0.3, -1.2]})  # Δ 0.9 rad in 0.2 s
    plan_trajectory(frames, None, speed_fraction=1.0)  # 8.44 ≤ 9.32
    plan_trajectory(frames, None, interp=Interp.LINEAR)  # 4.5 ≤ 4.66
    with pytest.raises(TrajectoryFileError, match=r"keyframes 1-2: R_Elbow would move at 8\.44"):
        plan_trajectory(frames, None, speed_fraction=0.5)


def test_a_joint_without_a_published_limit_uses_the_lowest_published_one() -> None:
    frames = keyframes([0.0, 0.3], {"Neck_Yaw": [0.0, 0.5]})
    expected = (
        r"Neck_Yaw would move at 3\.12 rad/s .* 1\.99 rad/s \(0\.5 of 3\.98 rad/s, the lowest"
    )
    with pytest.raises(TrajectoryFileError, match=expected):
        plan_trajectory(frames, None)


def test_ankles_are_speed_checked_in_pitch_roll_space() -> None:
    start, end = ankle_motors(0.0, 0.0), ankle_motors(0.3, 0.0)
    frames = keyframes(
        [0.0, 0.1], {"L_Ankle_A": [start[0], end[0]], "L_Ankle_B": [start[1], end[1]]}
    )
    with pytest.raises(TrajectoryFileError, match=r"L_Ankle pitch would move at 5\.62 rad/s"):
        plan_trajectory(frames, None)
    plan = plan_trajectory(frames, None, speed_fraction=1.0)
    assert plan.peak is not None and plan.peak.joint == "L_Ankle pitch"
    summary = plan.summary()["ranges"]
    assert isinstance(summary, dict)
    assert summary["L_Ankle pitch"]["max"] == pytest.approx(0.3)
    assert summary["L_Ankle roll"] == {"min": 0.0, "max": 0.0, "moved": True}


@pytest.mark.parametrize(("rate", "fraction"), [(5.0, 0.5), (1000.0, 0.5), (50.0, 0.0),
                                                 (50.0, 1.5), (float("nan"), 0.5)])  # fmt: skip
def test_bad_rate_or_speed_fraction_is_a_usage_error(rate: float, fraction: float) -> None:
    frames = keyframes([0.0], {"R_Elbow": [-0.3]})
    with pytest.raises(UsageError, match=r"^(rate|speed fraction) must be"):
        plan_trajectory(frames, None, rate_hz=rate, speed_fraction=fraction)


# --------------------------------------------------------------------- ramp


def test_the_ramp_starts_at_the_measured_pose_and_holds_unnamed_joints() -> None:
    frames = keyframes([0.0, 1.0], {"R_Elbow": [-1.5, -1.0]})
    plan = plan_trajectory(frames, START, rate_hz=50)
    assert plan.sendable and plan.ramp_s == RAMP_MIN_S
    assert plan.segments[0].tolist() == START  # exactly the measured pose, no jump
    assert plan.segments[50, ELBOW] == -1.5  # the first keyframe at the end of the ramp
    assert plan.duration_s == pytest.approx(RAMP_MIN_S + 1.0)
    others = [i for i in range(25) if i != ELBOW]
    assert (plan.segments[:, others] == np.array(START)[others]).all()


def test_the_ramp_lasts_at_least_the_first_keyframes_time() -> None:
    plan = plan_trajectory(keyframes([3.0, 4.0], {"R_Elbow": [-0.5, -0.6]}), START)
    assert plan.ramp_s == 3.0 and plan.duration_s == pytest.approx(4.0)


def test_a_long_ramp_keeps_every_joint_within_its_speed() -> None:
    frames = keyframes([0.0], {"R_Shoulder_Pitch": [3.0]})  # 3 rad at 0.5 × 3.98 rad/s
    plan = plan_trajectory(frames, START, rate_hz=50)
    assert plan.ramp_s == pytest.approx(1.875 * 3.0 / 1.99)
    assert plan.peak is not None and plan.peak.span == "ramp"
    assert plan.peak.speed == pytest.approx(1.99)
    steps, channels = max_steps(plan)
    assert np.all(steps <= channels.limits * 0.5 / 50 + 1e-9)
    shoulder = plan.segments[:, JOINT_INDEX["R_Shoulder_Pitch"]]
    assert shoulder[1] - shoulder[0] < 1e-4  # minimum jerk: it starts from rest, gently


def test_the_peak_is_placed_in_plan_time() -> None:
    frames = keyframes([2.0, 4.0], {"R_Elbow": [-0.5, -1.0]})
    dry = plan_trajectory(frames, None)
    assert dry.peak is not None and dry.peak.at_s == 1.0 and dry.duration_s == 2.0
    live = plan_trajectory(frames, START)
    assert live.ramp_s == 2.0 and live.peak is not None and live.peak.at_s == 3.0


def test_no_ramp_is_needed_when_the_robot_is_already_there() -> None:
    start = pose(R_Elbow=-0.3)
    plan = plan_trajectory(keyframes([0.0, 1.0], {"R_Elbow": [-0.3, -0.5]}), start)
    assert plan.ramp_s == 0.0 and plan.segments[0].tolist() == start
    assert plan.duration_s == 1.0


def test_a_tiny_offset_gets_a_ramp_only_as_long_as_its_speed_needs() -> None:
    start = pose(R_Elbow=-0.3)
    plan = plan_trajectory(keyframes([0.0, 1.0], {"R_Elbow": [-0.305, -0.5]}), start)
    assert plan.ramp_s == pytest.approx(1.875 * 0.005 / 4.66)  # under the 1 s minimum
    assert plan.segments[0].tolist() == start


def test_a_start_pose_far_outside_a_limit_is_refused() -> None:
    frames = keyframes([0.0], {"R_Elbow": [-0.3]})
    with pytest.raises(StartPoseError, match=r"measured L_Knee=-0\.200 rad is outside its limit"):
        plan_trajectory(frames, pose(L_Knee=-0.2))
    with pytest.raises(StartPoseError, match="measured pose has 24 joints"):
        plan_trajectory(frames, [0.0] * 24)
    with pytest.raises(StartPoseError, match="measured Waist_Yaw is not a finite number"):
        plan_trajectory(frames, pose(Waist_Yaw=float("nan")))
    a, b = ankle_motors(0.0, 0.2)
    with pytest.raises(StartPoseError, match=r"measured L_Ankle roll=0\.200 rad"):
        plan_trajectory(frames, pose(L_Ankle_A=a, L_Ankle_B=b))


def test_a_start_pose_just_past_a_limit_is_taken_at_the_limit() -> None:
    a, b = ankle_motors(-0.1, 0.12)
    start = pose(L_Knee=-0.01, L_Ankle_A=a, L_Ankle_B=b)
    plan = plan_trajectory(keyframes([0.0], {"R_Elbow": [-0.3]}), start)
    assert plan.start_clamped == ("L_Knee", "L_Ankle")
    assert plan.segments[0, JOINT_INDEX["L_Knee"]] == 0.0
    pitch, roll = ankle_pitch_roll(plan.segments[0, L_A], plan.segments[0, L_B])
    assert (pitch, roll) == (pytest.approx(-0.1), pytest.approx(0.1))


def test_a_long_trajectory_plans_into_one_array() -> None:
    frames = keyframes([0.0, 3600.0], {"Waist_Yaw": [0.0, 1.0]})
    plan = plan_trajectory(frames, pose(), rate_hz=50)
    assert plan.segments.shape == (180_001, 25) and plan.segments.dtype == np.float64
    assert plan.segments[-1, JOINT_INDEX["Waist_Yaw"]] == 1.0


def test_the_summary_is_json_and_shows_the_ankle_space() -> None:
    plan = plan_trajectory(keyframes([0.0, 1.0], {"R_Elbow": [-0.5, -0.7]}), START, rate_hz=20)
    summary = json.loads(json.dumps(plan.summary()))
    assert summary["ankle_space"] == "motor"
    assert summary["segment_count"] == plan.segment_count == 41
    assert summary["ramp_s"] == 1.0 and summary["duration_s"] == 2.0
    assert summary["peak_speed"]["joint"] == "R_Elbow"
    assert summary["interp"] == "minjerk" and summary["rate_hz"] == 20


# --------------------------------------------------------------- any input

_MOVABLE = ["R_Shoulder_Pitch", "R_Elbow", "L_Wrist_Yaw", "Neck_Yaw", "Waist_Yaw", "L_Knee"]


@st.composite
def cases(draw: st.DrawFn) -> tuple[Keyframes, list[float], float, Interp]:
    def value(name: str) -> float:
        limit = DEFAULT_LIMITS[name]
        assert limit is not None
        return draw(st.floats(limit.low, limit.high))

    def ankle() -> tuple[float, float]:
        return ankle_motors(draw(st.floats(-0.35, 0.35)), draw(st.floats(-0.1, 0.1)))

    names = draw(st.lists(st.sampled_from(_MOVABLE), min_size=1, max_size=4, unique=True))
    count = draw(st.integers(1, 4))
    # 5 s apart: even a full-range move of any joint stays within half its limit.
    gaps = [draw(st.floats(5.0, 8.0)) for _ in range(count)]
    first = draw(st.floats(0.0, 3.0))
    times = [first + sum(gaps[:k]) for k in range(count)]
    columns: dict[str, list[float]] = {name: [value(name) for _ in times] for name in names}
    if draw(st.booleans()):
        motors = [ankle() for _ in times]
        columns["L_Ankle_A"], columns["L_Ankle_B"] = [m[0] for m in motors], [m[1] for m in motors]
    start = [value(name) for name in JOINT_NAMES]
    for pair in ((L_A, L_B), (JOINT_INDEX["R_Ankle_A"], JOINT_INDEX["R_Ankle_B"])):
        start[pair[0]], start[pair[1]] = ankle()
    rate = draw(st.sampled_from([10.0, 25.0, 50.0]))
    return keyframes(times, columns), start, rate, draw(st.sampled_from(list(Interp)))


@settings(max_examples=60, deadline=None)
@given(cases())
def test_every_plan_is_in_limits_smooth_and_starts_at_the_measured_pose(
    case: tuple[Keyframes, list[float], float, Interp],
) -> None:
    frames, start, rate, interp = case
    plan = plan_trajectory(frames, start, rate_hz=rate, interp=interp)
    assert plan.segments[0].tolist() == start or plan.ramp_s == 0.0
    for row in plan.segments:
        check_positions(row.tolist())
    steps, channels = max_steps(plan)
    assert np.all(steps <= channels.limits * 0.5 / rate + 1e-9)
    final = plan.segments[-1]
    assert final[list(frames.joints)].tolist() == frames.positions[-1].tolist()
    held = [i for i in range(25) if i not in frames.joints]
    assert (plan.segments[:, held] == np.array(start)[held]).all()
