"""Interpolation between keyframes and the peak joint speeds it implies.

Speeds are checked per span between two keyframes, exactly (not from samples):
linear moves at |Δ|/Δt throughout; rest-to-rest minimum jerk peaks at
1.875·|Δ|/Δt halfway. Each joint's peak must stay within its published
velocity limit times a safety fraction. The ankles are checked in pitch/roll
space against their published 9.32 rad/s, and joints with no published limit
(the neck) against the lowest published one.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from asimov_cli.model.joints import (
    ANKLE_PITCH_GAIN,
    ANKLE_ROLL_GAIN,
    ANKLE_VELOCITY_LIMIT,
    JOINT_NAMES,
    VELOCITY_LIMITS,
    ankle_name,
)
from asimov_cli.motion.joint_arrays import FloatArray, named_ankles

DEFAULT_SPEED_FRACTION = 0.5
"""Share of each published velocity limit a trajectory may use, unless the caller says."""
UNPUBLISHED_VELOCITY_LIMIT = min(v for v in VELOCITY_LIMITS.values() if v is not None)
"""Limit (rad/s) used for joints with none published (the neck): the lowest published one."""
MINJERK_PEAK = 1.875
"""Peak speed of a rest-to-rest minimum-jerk move, in units of |Δ|/Δt."""


class Interp(enum.StrEnum):
    """How positions are interpolated between two keyframes."""

    LINEAR = "linear"
    MINJERK = "minjerk"

    @property
    def peak_factor(self) -> float:
        """Peak speed of a span in units of |Δ|/Δt."""
        return 1.0 if self is Interp.LINEAR else MINJERK_PEAK


def minjerk(u: FloatArray) -> FloatArray:
    """Rest-to-rest minimum-jerk progress 10u³ − 15u⁴ + 6u⁵ for u in 0..1."""
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def progress(u: FloatArray, interp: Interp) -> FloatArray:
    """Share of a span covered at `u` (0..1 of its time) under `interp`."""
    return u if interp is Interp.LINEAR else minjerk(u)


@dataclass(frozen=True)
class SpeedChannels:
    """What is speed-checked for a set of joints: one column per joint or ankle axis.

    `weights` maps joint positions (columns: `joints`) to channel values:
    a joint is its own position, an ankle axis is a mix of its two motors.
    """

    joints: tuple[int, ...]
    labels: tuple[str, ...]
    weights: FloatArray  # (len(joints), channels)
    limits: FloatArray  # published (or fallback) rad/s per channel
    published: tuple[bool, ...]

    def values(self, positions: FloatArray) -> FloatArray:
        """Channel values (rows: poses) for positions whose columns are `joints`."""
        result: FloatArray = positions @ self.weights
        return result


def speed_channels(joints: Sequence[int]) -> SpeedChannels:
    """The speed channels of `joints`: each non-ankle joint, and pitch and roll per ankle."""
    joints = tuple(joints)
    ankles = named_ankles(joints)
    motors = {index for pair, _, _ in ankles for index in pair}
    labels: list[str] = []
    columns: list[dict[int, float]] = []
    limits: list[float] = []
    published: list[bool] = []
    for c, joint in enumerate(joints):
        if joint in motors:
            continue
        limit = VELOCITY_LIMITS[JOINT_NAMES[joint]]
        labels.append(JOINT_NAMES[joint])
        columns.append({c: 1.0})
        limits.append(UNPUBLISHED_VELOCITY_LIMIT if limit is None else limit)
        published.append(limit is not None)
    for pair, col_a, col_b in ankles:
        pitch, roll = 1 / (2 * ANKLE_PITCH_GAIN), -1 / (2 * ANKLE_ROLL_GAIN)
        for axis, weights in (
            ("pitch", {col_a: pitch, col_b: -pitch}),
            ("roll", {col_a: roll, col_b: roll}),
        ):
            labels.append(f"{ankle_name(pair)} {axis}")
            columns.append(weights)
            limits.append(ANKLE_VELOCITY_LIMIT)
            published.append(True)
    matrix = np.zeros((len(joints), len(columns)))
    for channel, weights in enumerate(columns):
        for c, w in weights.items():
            matrix[c, channel] = w
    return SpeedChannels(joints, tuple(labels), matrix, np.array(limits), tuple(published))


def span_speeds(values: FloatArray, times: FloatArray, interp: Interp) -> FloatArray:
    """Peak speed (rad/s) of each channel in each span: shape (len(times) − 1, channels)."""
    if len(times) < 2:
        return np.zeros((0, values.shape[1]))
    spans: FloatArray = interp.peak_factor * np.abs(np.diff(values, axis=0))
    spans /= np.diff(times)[:, None]
    return spans


def first_too_fast(speeds: FloatArray, allowed: FloatArray) -> tuple[int, int] | None:
    """(span, channel) of the first span with a channel over `allowed`, its worst channel."""
    ratio = speeds / allowed[None, :]
    over = np.flatnonzero((ratio > 1.0 + 1e-9).any(axis=1))
    if len(over) == 0:
        return None
    span = int(over[0])
    return span, int(np.argmax(ratio[span]))


def describe_limit(channels: SpeedChannels, channel: int, fraction: float) -> str:
    """E.g. "4.66 rad/s (0.5 of its 9.32 rad/s limit)", saying when none is published."""
    limit = float(channels.limits[channel])
    allowed = limit * fraction
    if channels.published[channel]:
        return f"{allowed:.2f} rad/s ({fraction:g} of its {limit:g} rad/s limit)"
    return (
        f"{allowed:.2f} rad/s ({fraction:g} of {limit:g} rad/s, the lowest published limit, "
        "as none is published for this joint)"
    )
