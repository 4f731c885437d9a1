"""The plan of a trajectory: every segment to stream, sampled from the keyframes.

The robot does not interpolate (facts §3), so the plan does: it samples the
keyframes at `rate_hz` into an (N, 25) array of PD targets in the command
space (`CLOUD_ANKLE_SPACE`), one segment every 1/rate s, the last one exactly
the final keyframe. Joints the file does not name hold the measured start
pose throughout. With a start pose, a minimum-jerk ramp from it to the first
keyframe comes first, so a trajectory never jumps.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from asimov_cli.model.joints import CLOUD_ANKLE_SPACE, JOINT_COUNT, JOINT_NAMES, JointLimit
from asimov_cli.motion.joint_arrays import FloatArray, first_violation
from asimov_cli.motion.plan_summary import (
    RAMP_AT_START,
    JointRange,
    PeakSpeed,
    joint_ranges,
    json_number,
    peak_summary,
    ranges_summary,
)
from asimov_cli.motion.start_pose import settled_start_pose
from asimov_cli.motion.trajectory_file import Keyframes
from asimov_cli.motion.trajectory_speed import (
    DEFAULT_SPEED_FRACTION,
    MINJERK_PEAK,
    Interp,
    SpeedChannels,
    describe_limit,
    first_too_fast,
    progress,
    span_speeds,
    speed_channels,
)
from asimov_cli.session.errors import UsageError

__all__ = [
    "DEFAULT_RATE_HZ",
    "DEFAULT_SPEED_FRACTION",
    "MAX_RATE_HZ",
    "MIN_RATE_HZ",
    "RAMP_MIN_S",
    "RAMP_TOLERANCE_RAD",
    "Interp",
    "JointRange",
    "PeakSpeed",
    "TrajectoryPlan",
    "plan_trajectory",
]

DEFAULT_RATE_HZ = 50.0
MIN_RATE_HZ = 10.0  # a 100 ms gap already is half the robot's 200 ms session timeout
MAX_RATE_HZ = 200.0
RAMP_MIN_S = 1.0
"""Shortest ramp to the first keyframe whenever any joint must move more than the tolerance."""
RAMP_TOLERANCE_RAD = 0.01
"""A start pose this close to the first keyframe (every joint) needs no minimum ramp."""
_CHUNK = 4096  # samples interpolated at once: bounds the temporaries for long plans


@dataclass(frozen=True, eq=False)
class TrajectoryPlan:
    """Every segment of a trajectory, and what a dry run shows about them.

    `segments[i]` is the PD target sent at i / rate_hz s, each held
    1 / rate_hz s. Without a start pose (`ramp_s` None: a dry run) the joints
    the file does not name are NaN, so such a plan cannot be sent.
    """

    source: Path
    rate_hz: float
    interp: Interp
    speed_fraction: float
    ramp_s: float | None
    segments: FloatArray
    kp: tuple[float, ...] | None
    kd: tuple[float, ...] | None
    upper_only: bool
    duration_s: float
    peak: PeakSpeed | None
    ranges: tuple[JointRange, ...]
    named: tuple[int, ...]
    keyframe_count: int
    start_clamped: tuple[str, ...] = ()
    ankle_space: str = CLOUD_ANKLE_SPACE

    @property
    def segment_count(self) -> int:
        """Number of segments to stream."""
        return int(self.segments.shape[0])

    @property
    def segment_duration_s(self) -> float:
        """How long each segment is held (the JointSegment `duration`)."""
        return 1.0 / self.rate_hz

    @property
    def sendable(self) -> bool:
        """True when planned from a measured start pose (every target is known)."""
        return self.ramp_s is not None

    def summary(self) -> dict[str, object]:
        """The plan as JSON-ready data, for `--dry-run --json` (floats rounded to 1 µrad / 1 µs)."""
        return {
            "file": str(self.source),
            "keyframes": self.keyframe_count,
            "joints": [JOINT_NAMES[j] for j in self.named],
            "interp": str(self.interp),
            "rate_hz": self.rate_hz,
            "segment_count": self.segment_count,
            "segment_duration_s": json_number(self.segment_duration_s),
            "duration_s": json_number(self.duration_s),
            "ramp_s": RAMP_AT_START if self.ramp_s is None else json_number(self.ramp_s),
            "speed_fraction": self.speed_fraction,
            "upper_only": self.upper_only,
            "ankle_space": self.ankle_space,
            "kp": None if self.kp is None else list(self.kp),
            "kd": None if self.kd is None else list(self.kd),
            "start_clamped": list(self.start_clamped),
            "peak_speed": peak_summary(self.peak),
            "ranges": ranges_summary(self.ranges),
        }


def _check_options(rate_hz: float, speed_fraction: float) -> None:
    if not (math.isfinite(rate_hz) and MIN_RATE_HZ <= rate_hz <= MAX_RATE_HZ):
        raise UsageError(f"rate must be {MIN_RATE_HZ:g}..{MAX_RATE_HZ:g} Hz, got {rate_hz:g}")
    if not (math.isfinite(speed_fraction) and 0.0 < speed_fraction <= 1.0):
        raise UsageError(f"speed fraction must be above 0 and at most 1, got {speed_fraction:g}")


def _span_name(frames: Keyframes, k: int) -> str:
    if frames.lines is not None:
        return f"lines {frames.lines[k]}-{frames.lines[k + 1]}"
    return f"keyframes {k + 1}-{k + 2}"


def _sample(
    knots: FloatArray, poses: FloatArray, rate_hz: float, interp: Interp, ramp: bool
) -> FloatArray:
    """Poses at i / rate_hz for i = 0..N-1, the last at the final knot exactly."""
    total = float(knots[-1])
    count = math.floor(total * rate_hz + 1e-9) + 1
    if (count - 1) / rate_hz < total - 1e-9 or (total > 0 and count < 2):
        count += 1  # a last, shorter step to the final knot
    out = np.empty((count, JOINT_COUNT))
    if len(knots) == 1:
        out[:] = poses[0]
        return out
    for start in range(0, count, _CHUNK):
        stop = min(count, start + _CHUNK)
        t = np.minimum(np.arange(start, stop) / rate_hz, total)
        if stop == count:
            t[-1] = total
        span = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
        u = np.clip((t - knots[span]) / (knots[span + 1] - knots[span]), 0.0, 1.0)
        share = progress(u, interp)
        if ramp:  # the ramp is minimum-jerk whatever `interp` is: it starts from rest
            share = np.where(span == 0, progress(u, Interp.MINJERK), share)
        # A convex mix: each sample lies between its two keyframes, exactly at s = 0 or 1,
        # and a joint that keeps its value (a held joint) keeps it to the last bit.
        before, after = poses[span], poses[span + 1]
        mix = before * (1.0 - share)[:, None] + after * share[:, None]
        out[start:stop] = np.where(before == after, before, mix)
    return out


def _checked_span_speeds(
    frames: Keyframes, channels: SpeedChannels, interp: Interp, speed_fraction: float
) -> FloatArray:
    """Peak speed per span and channel; TrajectoryFileError for the first span too fast."""
    speeds = span_speeds(channels.values(frames.positions), frames.times, interp)
    too_fast = first_too_fast(speeds, channels.limits * speed_fraction)
    if too_fast is not None:
        span, channel = too_fast
        raise frames.error(
            f"{_span_name(frames, span)}: {channels.labels[channel]} would move at "
            f"{speeds[span, channel]:.2f} rad/s ({interp} peak), over the allowed "
            f"{describe_limit(channels, channel, speed_fraction)}; space the keyframes "
            "further apart or raise --speed-fraction (at most 1)"
        )
    return speeds


def plan_trajectory(
    keyframes: Keyframes,
    start_pose: Sequence[float] | None,
    rate_hz: float = DEFAULT_RATE_HZ,
    interp: Interp = Interp.MINJERK,
    speed_fraction: float = DEFAULT_SPEED_FRACTION,
    *,
    limits: Mapping[str, JointLimit | None] | None = None,
) -> TrajectoryPlan:
    """Check the keyframes' speeds and sample them into segments.

    `start_pose` is the measured pose (25 positions, telemetry order), or None
    for a dry run without a robot. Raises TrajectoryFileError for a span too
    fast for `speed_fraction` of a joint's limit, UsageError for bad options
    or a start pose that cannot be used.
    """
    _check_options(rate_hz, speed_fraction)
    frames = keyframes
    channels = speed_channels(frames.joints)
    allowed = channels.limits * speed_fraction
    speeds = _checked_span_speeds(frames, channels, interp, speed_fraction)
    t0 = float(frames.times[0])
    cols = list(frames.joints)
    clamped: tuple[str, ...] = ()
    if start_pose is None:
        poses = np.full((frames.count, JOINT_COUNT), np.nan)
        poses[:, cols] = frames.positions
        knots, ramp_s, ramp_speed = frames.times - t0, None, None
    else:
        start, clamped = settled_start_pose(start_pose, limits)
        poses = np.tile(start, (frames.count, 1))
        poses[:, cols] = frames.positions
        step = frames.positions[0] - start[cols]
        ramp_speed = np.abs(channels.values(step[None, :])[0]) * MINJERK_PEAK
        moves = float(np.max(np.abs(step))) > RAMP_TOLERANCE_RAD
        ramp_s = max(t0, RAMP_MIN_S if moves else 0.0, float(np.max(ramp_speed / allowed)))
        knots = frames.times - t0 + ramp_s
        if ramp_s > 0:
            knots = np.concatenate(([0.0], knots))
            poses = np.vstack((start, poses))
    segments = _sample(knots, poses, rate_hz, interp, ramp=bool(ramp_s))
    checked = list(range(JOINT_COUNT)) if start_pose is not None else cols
    violation = first_violation(segments[:, checked], checked, limits)
    if violation is not None:  # only possible from float rounding: each sample is a mix
        row, message = violation
        raise frames.error(f"the planned target at {row / rate_hz:.2f} s: {message}")
    segments.setflags(write=False)
    peak = _peak(frames, channels, speeds, allowed, ramp_s, ramp_speed, interp)
    return TrajectoryPlan(
        source=frames.source,
        rate_hz=rate_hz,
        interp=interp,
        speed_fraction=speed_fraction,
        ramp_s=ramp_s,
        segments=segments,
        kp=frames.kp,
        kd=frames.kd,
        upper_only=frames.upper_only,
        duration_s=float(knots[-1]),
        peak=peak,
        ranges=joint_ranges(segments, frames.joints),
        named=frames.joints,
        keyframe_count=frames.count,
        start_clamped=clamped,
    )


def _peak(
    frames: Keyframes,
    channels: SpeedChannels,
    speeds: FloatArray,
    allowed: FloatArray,
    ramp_s: float | None,
    ramp_speed: FloatArray | None,
    interp: Interp,
) -> PeakSpeed | None:
    """The channel closest to its allowed speed, over the ramp and every span."""
    table, has_ramp = speeds, bool(ramp_s) and ramp_speed is not None
    if ramp_s and ramp_speed is not None:
        table = np.vstack(((ramp_speed / ramp_s)[None, :], speeds))
    if table.size == 0 or not np.any(table > 0):
        return None
    row, channel = (int(i) for i in np.unravel_index(np.argmax(table / allowed), table.shape))
    if has_ramp and row == 0:
        where, at, kind = "ramp", (ramp_s or 0.0) / 2, Interp.MINJERK
    else:
        k = row - 1 if has_ramp else row
        # Plan time: keyframe k comes at ramp_s + (t_k - t_0), or t_k - t_0 in a dry run.
        offset = (ramp_s or 0.0) - float(frames.times[0])
        where, kind = _span_name(frames, k), interp
        at = offset + float(frames.times[k] + frames.times[k + 1]) / 2
    return PeakSpeed(
        joint=channels.labels[channel],
        speed=float(table[row, channel]),
        limit=float(channels.limits[channel]),
        allowed=float(allowed[channel]),
        at_s=at,
        span=where,
        published=channels.published[channel],
        interp=kind,
    )
