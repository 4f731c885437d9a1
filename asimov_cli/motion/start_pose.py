"""The measured pose a trajectory starts from, made safe to use as a PD target.

Every joint the file does not name is held at this pose, and the ramp starts
from it, so it must be inside the joint limits. A robot resting at a hard stop
can read a little past a published limit (calibration, sensor noise): up to
`START_POSE_SLACK_RAD` past it, the joint is taken at the limit and named in
the plan; further out, the trajectory is refused.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    ANKLE_PITCH_LIMIT,
    ANKLE_ROLL_LIMIT,
    DEFAULT_LIMITS,
    JOINT_COUNT,
    JOINT_NAMES,
    JointLimit,
    ankle_motors,
    ankle_name,
    ankle_pitch_roll,
    check_positions,
)
from asimov_cli.motion.joint_arrays import FloatArray
from asimov_cli.session.errors import UsageError

START_POSE_SLACK_RAD = 0.05
"""How far past a limit a measured joint may read and still be taken at the limit."""


class StartPoseError(UsageError):
    """The robot's measured pose cannot start a trajectory (outside a limit, malformed)."""


def _clamp(name: str, value: float, limit: JointLimit) -> float:
    if limit.contains(value):
        return value
    if not limit.low - START_POSE_SLACK_RAD <= value <= limit.high + START_POSE_SLACK_RAD:
        raise StartPoseError(
            f"the robot's measured {name}={value:.3f} rad is outside its limit "
            f"{limit.describe()} by more than {START_POSE_SLACK_RAD:g} rad; bring it back into "
            "range (e.g. asimov stand) before playing a trajectory"
        )
    return min(limit.high, max(limit.low, value))


def settled_start_pose(
    pose: Sequence[float], limits: Mapping[str, JointLimit | None] | None = None
) -> tuple[FloatArray, tuple[str, ...]]:
    """The pose inside every limit, and the names of the joints moved into range."""
    if len(pose) != JOINT_COUNT:
        raise StartPoseError(f"the measured pose has {len(pose)} joints, not {JOINT_COUNT}")
    table = DEFAULT_LIMITS if limits is None else limits
    values = [float(v) for v in pose]
    clamped: list[str] = []
    for i, (name, value) in enumerate(zip(JOINT_NAMES, values, strict=True)):
        if not math.isfinite(value):
            raise StartPoseError(f"the robot's measured {name} is not a finite number")
        limit = table.get(name)
        if limit is not None:
            values[i] = _clamp(name, value, limit)
            if values[i] != value:
                clamped.append(name)
    for pair in ANKLE_PAIRS:
        a, b = values[pair[0]], values[pair[1]]
        pitch, roll = ankle_pitch_roll(a, b)
        name = ankle_name(pair)
        new_pitch = _clamp(f"{name} pitch", pitch, ANKLE_PITCH_LIMIT)
        new_roll = _clamp(f"{name} roll", roll, ANKLE_ROLL_LIMIT)
        if (new_pitch, new_roll) != (pitch, roll):
            values[pair[0]], values[pair[1]] = ankle_motors(new_pitch, new_roll)
            clamped.append(name)
    check_positions(values, table)  # the mapping back into motor space stays in range
    return np.array(values, dtype=np.float64), tuple(clamped)
