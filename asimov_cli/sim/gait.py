"""Poses, gait shape and motor loads of the simulated body, per joint in firmware order.

Right-side pitch joints are mirrored (their published ranges are the left
ones negated), so the same bend has the opposite sign on the right. Every
pose and gait excursion stays inside the published leg limits.
"""

from __future__ import annotations

import math

from asimov_cli.model.joints import JOINT_COUNT, JOINT_INDEX


def _pose(values: dict[str, float]) -> tuple[float, ...]:
    pose = [0.0] * JOINT_COUNT
    for name, value in values.items():
        pose[JOINT_INDEX[name]] = value
    return tuple(pose)


STAND_POSE = _pose(
    {
        "L_Hip_Pitch": -0.25, "L_Knee": 0.5, "L_Ankle_A": -0.2, "L_Ankle_B": -0.2,
        "R_Hip_Pitch": 0.25, "R_Knee": -0.5, "R_Ankle_A": 0.2, "R_Ankle_B": 0.2,
        "L_Shoulder_Roll": 0.15, "L_Elbow": 0.3, "R_Shoulder_Roll": -0.15, "R_Elbow": -0.3,
    }
)  # fmt: skip
"""Joint positions (rad) of the stiff stand the STAND ramp ends in."""

LIMP_POSE = _pose(
    {
        "L_Knee": 0.1, "R_Knee": -0.1, "L_Elbow": 0.1, "R_Elbow": -0.1, "Neck_Pitch": 0.2,
    }
)  # fmt: skip
"""Where compliant joints sag to once the robot lies on the floor."""

_PI = math.pi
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
    "L_Ankle_A": (0.10, -_PI / 2, 0.0),
    "L_Ankle_B": (0.10, -_PI / 2, 0.0),
    "R_Ankle_A": (-0.10, _PI / 2, 0.0),
    "R_Ankle_B": (-0.10, _PI / 2, 0.0),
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
