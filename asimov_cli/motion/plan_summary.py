"""What a dry run shows about a trajectory plan: peak speed, joint ranges, a JSON summary."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from asimov_cli.model.joints import JOINT_COUNT, JOINT_NAMES, ankle_name
from asimov_cli.motion.joint_arrays import FloatArray, named_ankles, pitch_roll

if TYPE_CHECKING:
    from asimov_cli.motion.trajectory_plan import TrajectoryPlan
    from asimov_cli.motion.trajectory_speed import Interp

RAMP_AT_START = "computed at start from the measured pose"
"""What a dry run says of the ramp it cannot know without the robot."""


@dataclass(frozen=True)
class PeakSpeed:
    """The fastest joint of a plan relative to its limit, and where it peaks."""

    joint: str  # a joint name, or an ankle axis such as "L_Ankle pitch"
    speed: float  # rad/s
    limit: float  # published rad/s (or the fallback for an unpublished one)
    allowed: float  # limit × speed fraction
    at_s: float  # time in the plan where the peak is reached
    span: str  # "ramp", "lines 4-5" or "keyframes 2-3"
    published: bool
    interp: Interp


@dataclass(frozen=True)
class JointRange:
    """Lowest and highest planned target of one joint or ankle axis (rad).

    For a joint the file does not name, `moved` is False; in a dry run its
    targets (the measured pose) are unknown and `low`/`high` are None.
    """

    name: str
    low: float | None
    high: float | None
    moved: bool


def _range(name: str, column: FloatArray, moved: bool) -> JointRange:
    if column.size == 0 or np.isnan(column).any():
        return JointRange(name, None, None, moved)
    return JointRange(name, float(column.min()), float(column.max()), moved)


def joint_ranges(segments: FloatArray, named: Sequence[int]) -> tuple[JointRange, ...]:
    """Ranges of all 25 joints in firmware order, then pitch and roll of each ankle."""
    ranges = [_range(JOINT_NAMES[j], segments[:, j], j in named) for j in range(JOINT_COUNT)]
    for pair, _, _ in named_ankles(range(JOINT_COUNT)):
        pitch, roll = pitch_roll(segments[:, pair[0]], segments[:, pair[1]])
        moved = pair[0] in named
        ranges.append(_range(f"{ankle_name(pair)} pitch", pitch, moved))
        ranges.append(_range(f"{ankle_name(pair)} roll", roll, moved))
    return tuple(ranges)


def _num(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else round(value, 6)


def summary(plan: TrajectoryPlan) -> dict[str, object]:
    """The plan as JSON-ready data (floats rounded to 1 µrad / 1 µs)."""
    peak = plan.peak
    return {
        "file": str(plan.source),
        "keyframes": plan.keyframe_count,
        "joints": [JOINT_NAMES[j] for j in plan.named],
        "interp": str(plan.interp),
        "rate_hz": plan.rate_hz,
        "segment_count": plan.segment_count,
        "segment_duration_s": _num(plan.segment_duration_s),
        "duration_s": _num(plan.duration_s),
        "ramp_s": RAMP_AT_START if plan.ramp_s is None else _num(plan.ramp_s),
        "speed_fraction": plan.speed_fraction,
        "upper_only": plan.upper_only,
        "ankle_space": plan.ankle_space,
        "kp": None if plan.kp is None else list(plan.kp),
        "kd": None if plan.kd is None else list(plan.kd),
        "start_clamped": list(plan.start_clamped),
        "peak_speed": None
        if peak is None
        else {
            "joint": peak.joint,
            "rad_s": _num(peak.speed),
            "allowed_rad_s": _num(peak.allowed),
            "limit_rad_s": peak.limit,
            "limit_published": peak.published,
            "at_s": _num(peak.at_s),
            "span": peak.span,
            "interp": str(peak.interp),
        },
        "ranges": {
            r.name: {"min": _num(r.low), "max": _num(r.high), "moved": r.moved} for r in plan.ranges
        },
    }
