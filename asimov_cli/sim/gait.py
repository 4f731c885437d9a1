"""Poses, gait shape and motor loads of the simulated body, per joint in firmware order.

Right-side joints whose published range is the left one negated (hip pitch,
knee, shoulder roll, elbow) are mirrored, so the same bend has the opposite
sign on the right. The ankles are given as pitch and roll and stored as the
motors A/B that telemetry reports (`model.joints.ankle_motors`), so ankle pitch
moves A and B in opposite directions. Every pose, and every pose plus any gait excursion,
keeps a small margin inside the published limits (facts §4): sensor noise on a
pose at a limit must not read as outside it.
"""

from __future__ import annotations

import math

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    ANKLE_PITCH_GAIN,
    ANKLE_PITCH_LIMIT,
    ANKLE_ROLL_LIMIT,
    JOINT_COUNT,
    JOINT_INDEX,
    ankle_motors,
    ankle_pitch_roll,
)


def clamp_ankle(a: float, b: float) -> tuple[float, float]:
    """Motors A/B moved to the nearest pair whose pitch and roll are within their limits."""
    pitch, roll = ankle_pitch_roll(a, b)
    pitch = max(ANKLE_PITCH_LIMIT.low, min(ANKLE_PITCH_LIMIT.high, pitch))
    roll = max(ANKLE_ROLL_LIMIT.low, min(ANKLE_ROLL_LIMIT.high, roll))
    return ankle_motors(pitch, roll)


def _pose(values: dict[str, float], ankles: tuple[float, float] = (0.0, 0.0)) -> tuple[float, ...]:
    """A pose from named joints; `ankles` is the (left, right) ankle pitch, roll 0."""
    pose = [0.0] * JOINT_COUNT
    for name, value in values.items():
        pose[JOINT_INDEX[name]] = value
    for (a, b), pitch in zip(ANKLE_PAIRS, ankles, strict=True):
        pose[a], pose[b] = ankle_motors(pitch, 0.0)
    return tuple(pose)


STAND_PITCH_RAD = -0.1
"""Left ankle pitch of the stand pose (the right one is mirrored)."""

STAND_POSE = _pose(
    {
        "L_Hip_Pitch": -0.25, "L_Knee": 0.5, "R_Hip_Pitch": 0.25, "R_Knee": -0.5,
        "L_Shoulder_Roll": -0.15, "L_Elbow": 0.3, "R_Shoulder_Roll": 0.15, "R_Elbow": -0.3,
    },
    ankles=(STAND_PITCH_RAD, -STAND_PITCH_RAD),
)  # fmt: skip
"""Joint positions (rad) of the stiff stand the STAND ramp ends in."""

LIMP_POSE = _pose(
    {
        "L_Knee": 0.1, "R_Knee": -0.1, "L_Shoulder_Roll": -0.05, "R_Shoulder_Roll": 0.05,
        "L_Elbow": 0.1, "R_Elbow": -0.1, "Neck_Pitch": 0.2,
    }
)  # fmt: skip
"""Where compliant joints sag to once the robot lies on the floor."""

_PI = math.pi
_ANKLE_SWING = ANKLE_PITCH_GAIN * 0.08  # 0.08 rad of ankle pitch at full stride
# joint name -> (amplitude rad at full stride, phase offset rad, extra amplitude per rad/s of yaw)
_GAIT_BY_NAME: dict[str, tuple[float, float, float]] = {
    "L_Hip_Pitch": (-0.30, 0.0, 0.0),
    "R_Hip_Pitch": (-0.30, _PI, 0.0),
    "L_Hip_Roll": (0.04, 0.0, 0.0),
    "R_Hip_Roll": (0.04, _PI, 0.0),
    "L_Hip_Yaw": (0.0, 0.0, 0.08),
    "R_Hip_Yaw": (0.0, _PI, 0.08),
    "L_Knee": (0.25, _PI / 2, 0.0),
    "R_Knee": (-0.25, _PI / 2 + _PI, 0.0),
    # Ankle pitch: motors A and B swing in opposite directions, so roll stays 0.
    "L_Ankle_A": (_ANKLE_SWING, -_PI / 2, 0.0),
    "L_Ankle_B": (-_ANKLE_SWING, -_PI / 2, 0.0),
    "R_Ankle_A": (-_ANKLE_SWING, _PI / 2, 0.0),
    "R_Ankle_B": (_ANKLE_SWING, _PI / 2, 0.0),
    "L_Shoulder_Pitch": (0.20, _PI, 0.0),
    "R_Shoulder_Pitch": (-0.20, 0.0, 0.0),
    "Waist_Yaw": (0.0, 0.0, 0.05),
}
GAIT: dict[int, tuple[float, float, float]] = {
    JOINT_INDEX[name]: shape for name, shape in _GAIT_BY_NAME.items()
}
"""Gait excursions per joint index, scaled by min(1, speed) in m/s."""

_LEG_LOAD = {"Hip_Pitch": 1.5, "Hip_Roll": 0.6, "Hip_Yaw": 0.6, "Knee": 2.0, "Ankle": 1.0}
_LEG_WALK = {"Hip_Pitch": 6.0, "Hip_Roll": 3.0, "Hip_Yaw": 3.0, "Knee": 7.0, "Ankle": 5.0}


def _leg_table(table: dict[str, float]) -> tuple[float, ...]:
    values = []
    for i in range(12):
        name = next(n for n, j in JOINT_INDEX.items() if j == i)
        part = "Ankle" if "Ankle" in name else name.split("_", 1)[1]
        values.append(table[part])
    return tuple(values)


HOLD_CURRENT_A = _leg_table(_LEG_LOAD)
"""Current (A) each leg motor draws holding the stand against gravity."""

WALK_CURRENT_A = _leg_table(_LEG_WALK)
"""Extra current (A) per m/s of walking speed for each leg motor."""
