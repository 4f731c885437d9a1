"""The 25 joints in firmware order, their published limits and the ankle geometry.

Ranges and velocity limits are the maker's (facts §4): legs from the joint
design page, arms, waist and neck from the maker's robot model. Users can
narrow or widen a range with their own table (`merged_limits`).

Positions are in the space telemetry reports. For every joint but the ankles
that is the joint angle. Each ankle is driven by two motors, A and B, which
move pitch and roll together; telemetry reports the motors, the published
limits are for pitch and roll, so an ankle is checked in both spaces.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Final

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

LIMBS: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("Left leg", tuple(range(0, 6))),
    ("Right leg", tuple(range(6, 12))),
    ("Left arm", tuple(range(12, 17))),
    ("Right arm", tuple(range(17, 22))),
    ("Waist & neck", tuple(range(22, 25))),
)
"""Joint indices grouped by limb, in display order; together they cover all 25 once."""

CLOUD_ANKLE_SPACE: Final = "motor"
"""The space of the ankle entries (4/5, 10/11) of a cloud-protocol JointSegment.

"motor": the ankle motors A and B, the same space as `EdgeTelemetry.joint_pos`.
No page says which space the cloud protocol uses; its docs advise sending
`joint_pos` back as a hold target, which only works if both are one space.
Trajectory files (columns L_Ankle_A/B, R_Ankle_A/B), the plan and
`check_positions` all use this space; a dry run shows it. (The vendor SDK's
other protocol takes pitch/roll instead: see `ankle_pitch_roll`.)
"""

ANKLE_PAIRS: tuple[tuple[int, int], ...] = ((4, 5), (10, 11))
"""Indices of the (A, B) motors of the left and the right ankle."""

FLOAT32_SLACK = 1e-6
"""Slack (rad) of every limit check: well above float32 rounding below ±4 rad (1.2e-7)."""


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
        return self.low - FLOAT32_SLACK <= value <= self.high + FLOAT32_SLACK

    def describe(self) -> str:
        """The range as `low..high` in rad, as error messages show it."""
        return f"{self.low:g}..{self.high:g}"


ANKLE_PITCH_LIMIT = JointLimit(-0.35, 0.35)
"""Published ankle pitch range (rad), both ankles."""
ANKLE_ROLL_LIMIT = JointLimit(-0.10, 0.10)
"""Published ankle roll range (rad), both ankles (the docs' and SDK's ±0.10)."""
ANKLE_VELOCITY_LIMIT = 9.32
"""Published ankle pitch and roll velocity limit (rad/s)."""

ANKLE_PITCH_GAIN = 2.02
"""Motor radians per radian of ankle pitch: A = 2.02·pitch − 0.8·roll."""
ANKLE_ROLL_GAIN = 0.8
"""Motor radians per radian of ankle roll: B = −2.02·pitch − 0.8·roll."""


def ankle_motors(pitch: float, roll: float) -> tuple[float, float]:
    """Motor positions (A, B) in rad for an ankle pitch and roll in rad."""
    return (
        ANKLE_PITCH_GAIN * pitch - ANKLE_ROLL_GAIN * roll,
        -ANKLE_PITCH_GAIN * pitch - ANKLE_ROLL_GAIN * roll,
    )


def ankle_pitch_roll(a: float, b: float) -> tuple[float, float]:
    """Ankle (pitch, roll) in rad for motor positions A and B in rad."""
    return (a - b) / (2 * ANKLE_PITCH_GAIN), -(a + b) / (2 * ANKLE_ROLL_GAIN)


def firmware_space(positions: Sequence[float]) -> list[float]:
    """25 positions with each ankle's motors A/B turned into the pitch/roll the SDK protocol's
    firmware reads at those entries (4/5, 10/11) of a trajectory command."""
    firmware = list(positions)
    for a, b in ANKLE_PAIRS:
        firmware[a], firmware[b] = ankle_pitch_roll(positions[a], positions[b])
    return firmware


def motor_space(positions: Sequence[float]) -> list[float]:
    """The inverse of `firmware_space`: each ankle's pitch/roll entries turned into motors A/B."""
    motors = list(positions)
    for a, b in ANKLE_PAIRS:
        motors[a], motors[b] = ankle_motors(positions[a], positions[b])
    return motors


# The widest motor travel the pitch and roll ranges allow: |A|, |B| <= 0.787.
_MOTOR = ANKLE_PITCH_GAIN * ANKLE_PITCH_LIMIT.high + ANKLE_ROLL_GAIN * ANKLE_ROLL_LIMIT.high
_ANKLE_MOTOR = JointLimit(-round(_MOTOR, 6), round(_MOTOR, 6))

DEFAULT_LIMITS: dict[str, JointLimit | None] = {
    "L_Hip_Pitch": JointLimit(-2.0944, 1.0),
    "L_Hip_Roll": JointLimit(-0.7854, 0.7854),
    "L_Hip_Yaw": JointLimit(-0.7854, 0.7854),
    "L_Knee": JointLimit(0.0, 1.5),
    "L_Ankle_A": _ANKLE_MOTOR,
    "L_Ankle_B": _ANKLE_MOTOR,
    "R_Hip_Pitch": JointLimit(-1.0, 2.0944),
    "R_Hip_Roll": JointLimit(-0.7854, 0.7854),
    "R_Hip_Yaw": JointLimit(-0.7854, 0.7854),
    "R_Knee": JointLimit(-1.5, 0.0),
    "R_Ankle_A": _ANKLE_MOTOR,
    "R_Ankle_B": _ANKLE_MOTOR,
    "L_Shoulder_Pitch": JointLimit(-3.1416, 0.8727),
    "L_Shoulder_Roll": JointLimit(-1.5708, 0.0),
    "L_Shoulder_Yaw": JointLimit(-1.5708, 1.5708),
    "L_Elbow": JointLimit(0.0, 2.4435),
    "L_Wrist_Yaw": JointLimit(-3.1416, 3.1416),
    "R_Shoulder_Pitch": JointLimit(-0.8727, 3.1416),
    "R_Shoulder_Roll": JointLimit(0.0, 1.5708),
    "R_Shoulder_Yaw": JointLimit(-1.5708, 1.5708),
    "R_Elbow": JointLimit(-2.4435, 0.0),
    "R_Wrist_Yaw": JointLimit(-3.1416, 3.1416),
    "Waist_Yaw": JointLimit(-1.5708, 1.5708),
    "Neck_Yaw": JointLimit(-1.5708, 1.5708),
    "Neck_Pitch": JointLimit(-0.7854, 0.7854),
}
"""Position range (rad) of every joint in the space telemetry reports.

The ankle motors get the range that the pitch and roll limits imply (±0.787);
`check_positions` also checks each ankle's pitch and roll.
"""

VELOCITY_LIMITS: dict[str, float | None] = {
    "L_Hip_Pitch": 12.57, "L_Hip_Roll": 3.98, "L_Hip_Yaw": 5.45, "L_Knee": 12.25,
    "L_Ankle_A": None, "L_Ankle_B": None,
    "R_Hip_Pitch": 12.57, "R_Hip_Roll": 3.98, "R_Hip_Yaw": 5.45, "R_Knee": 12.25,
    "R_Ankle_A": None, "R_Ankle_B": None,
    "L_Shoulder_Pitch": 3.98, "L_Shoulder_Roll": 12.25, "L_Shoulder_Yaw": 5.45,
    "L_Elbow": 9.32, "L_Wrist_Yaw": 9.32,
    "R_Shoulder_Pitch": 3.98, "R_Shoulder_Roll": 12.25, "R_Shoulder_Yaw": 5.45,
    "R_Elbow": 9.32, "R_Wrist_Yaw": 9.32,
    "Waist_Yaw": 12.57, "Neck_Yaw": None, "Neck_Pitch": None,
}  # fmt: skip
"""Published velocity limit (rad/s) per joint, None where none is published.

None for the neck (unknown) and for the ankle motors, whose published limit
is for pitch and roll: `ANKLE_VELOCITY_LIMIT`.
"""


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


def ankle_name(pair: tuple[int, int]) -> str:
    """The ankle a motor pair drives, e.g. "L_Ankle" for (4, 5)."""
    return JOINT_NAMES[pair[0]].removesuffix("_A")


def check_named_positions(
    named: Mapping[str, float], limits: Mapping[str, JointLimit | None] | None = None
) -> None:
    """Raise JointLimitError for the first named position outside its limit.

    Each joint is checked against `limits` (default: DEFAULT_LIMITS) in the
    space telemetry reports; then each ankle whose two motors are both named is
    checked in pitch/roll space against the published ankle limits.
    """
    table = DEFAULT_LIMITS if limits is None else limits
    for name, value in named.items():
        limit = table.get(name)
        if limit is not None and not limit.contains(value):
            raise JointLimitError(f"{name}={value:.3f} rad is outside its limit {limit.describe()}")
    for pair in ANKLE_PAIRS:
        name_a, name_b = JOINT_NAMES[pair[0]], JOINT_NAMES[pair[1]]
        if name_a not in named or name_b not in named:
            continue
        a, b = named[name_a], named[name_b]
        pitch, roll = ankle_pitch_roll(a, b)
        for axis, value, limit in (
            ("pitch", pitch, ANKLE_PITCH_LIMIT),
            ("roll", roll, ANKLE_ROLL_LIMIT),
        ):
            if not limit.contains(value):
                raise JointLimitError(
                    f"{ankle_name(pair)} {axis}={value:.3f} rad is outside its limit "
                    f"{limit.describe()} (from {name_a}={a:.3f}, {name_b}={b:.3f})"
                )


def check_positions(
    positions: Sequence[float], limits: Mapping[str, JointLimit | None] | None = None
) -> None:
    """Raise JointLimitError for the first position (firmware order) outside its limit.

    Motor-space ranges first, then each ankle's pitch and roll (see
    `check_named_positions`).
    """
    check_named_positions(dict(zip(JOINT_NAMES, positions, strict=False)), limits)
