"""What a dry run shows about a trajectory plan: its peak speed and joint ranges, as JSON too.

The plan (`trajectory_plan.TrajectoryPlan`) holds these and builds its own
summary from them; nothing here knows the plan, so the dependency points one way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from asimov_cli.model.joints import JOINT_COUNT, JOINT_NAMES, ankle_name
from asimov_cli.motion.joint_arrays import FloatArray, named_ankles, pitch_roll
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


def json_number(value: float | None) -> float | None:
    """`value` rounded to 1e-6 for JSON (1 µrad, 1 µs); None for None, NaN or infinity."""
    return None if value is None or not math.isfinite(value) else round(value, 6)


def peak_summary(peak: PeakSpeed | None) -> dict[str, object] | None:
    """A plan's peak speed as JSON-ready data (None when nothing moves)."""
    if peak is None:
        return None
    return {
        "joint": peak.joint,
        "rad_s": json_number(peak.speed),
        "allowed_rad_s": json_number(peak.allowed),
        "limit_rad_s": peak.limit,
        "limit_published": peak.published,
        "at_s": json_number(peak.at_s),
        "span": peak.span,
        "interp": str(peak.interp),
    }


def ranges_summary(ranges: Sequence[JointRange]) -> dict[str, dict[str, object]]:
    """A plan's joint ranges as JSON-ready data, by joint or ankle-axis name."""
    return {
        r.name: {"min": json_number(r.low), "max": json_number(r.high), "moved": r.moved}
        for r in ranges
    }
