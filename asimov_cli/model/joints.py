"""The 25 joints in firmware order and their known position limits.

Leg limits are the maker's published ranges (facts §4). Arm, waist and neck
limits are not published: they are `None` here, and users can supply their own
table (`merged_limits`) so that a target outside a limit they know is rejected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

JOINT_NAMES: tuple[str, ...] = (
    "L_Hip_Pitch", "L_Hip_Roll", "L_Hip_Yaw", "L_Knee", "L_Ankle_A", "L_Ankle_B",
    "R_Hip_Pitch", "R_Hip_Roll", "R_Hip_Yaw", "R_Knee", "R_Ankle_A", "R_Ankle_B",
    "L_Shoulder_Pitch", "L_Shoulder_Roll", "L_Shoulder_Yaw", "L_Elbow", "L_Wrist_Yaw",
    "R_Shoulder_Pitch", "R_Shoulder_Roll", "R_Shoulder_Yaw", "R_Elbow", "R_Wrist_Yaw",
    "Waist_Yaw", "Neck_Yaw", "Neck_Pitch",
)  # fmt: skip
JOINT_COUNT = len(JOINT_NAMES)
JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}
LEG_JOINTS: tuple[int, ...] = tuple(range(12))
UPPER_BODY_JOINTS: tuple[int, ...] = tuple(range(12, JOINT_COUNT))


_FLOAT32_SLACK = 1e-6  # well above float32 rounding near ±2 rad (about 1.2e-7)


@dataclass(frozen=True)
class JointLimit:
    """Allowed position range of one joint in radians."""

    low: float
    high: float

    def contains(self, value: float) -> bool:
        """True when `value` lies inside the range (inclusive, to float32 precision).

        Positions travel as float32: 0.79 arrives as 0.7900000214…, and a target
        exactly at a published limit must not be refused for that.
        """
        return self.low - _FLOAT32_SLACK <= value <= self.high + _FLOAT32_SLACK


# The ankle motors A and B drive pitch and roll together; their published
# ranges are for pitch (±0.35) and roll (±0.10), so the motor range is bounded
# by the wider of the two until the maker publishes per-motor limits.
_ANKLE = JointLimit(-0.35, 0.35)
DEFAULT_LIMITS: dict[str, JointLimit | None] = {
    "L_Hip_Pitch": JointLimit(-2.09, 1.00),
    "R_Hip_Pitch": JointLimit(-1.00, 2.09),
    "L_Hip_Roll": JointLimit(-0.79, 0.79),
    "R_Hip_Roll": JointLimit(-0.79, 0.79),
    "L_Hip_Yaw": JointLimit(-0.79, 0.79),
    "R_Hip_Yaw": JointLimit(-0.79, 0.79),
    "L_Knee": JointLimit(0.00, 1.50),
    "R_Knee": JointLimit(-1.50, 0.00),
    "L_Ankle_A": _ANKLE,
    "L_Ankle_B": _ANKLE,
    "R_Ankle_A": _ANKLE,
    "R_Ankle_B": _ANKLE,
} | {name: None for name in JOINT_NAMES[12:]}


class JointLimitError(ValueError):
    """A joint target outside a known limit; the message names the joint."""


def merged_limits(
    overrides: Mapping[str, tuple[float, float]] | None = None,
) -> dict[str, JointLimit | None]:
    """The default table with user overrides (name -> (low, high)) applied."""
    table = dict(DEFAULT_LIMITS)
    for name, (low, high) in (overrides or {}).items():
        if name not in JOINT_INDEX:
            raise JointLimitError(f"unknown joint {name!r} in limits")
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise JointLimitError(f"limit for {name} must be finite low <= high")
        table[name] = JointLimit(low, high)
    return table


def check_positions(
    positions: Sequence[float], limits: Mapping[str, JointLimit | None] | None = None
) -> None:
    """Raise JointLimitError for the first position outside its joint's known limit."""
    table = DEFAULT_LIMITS if limits is None else limits
    for name, value in zip(JOINT_NAMES, positions, strict=False):
        limit = table.get(name)
        if limit is not None and not limit.contains(value):
            raise JointLimitError(
                f"{name}={value:.3f} rad is outside its limit {limit.low:.2f}..{limit.high:.2f}"
            )
