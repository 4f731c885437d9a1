"""Loading a trajectory file (JSON or CSV) into checked keyframes.

`load_trajectory` reads and checks the whole file before anything could be
sent: every problem is a `TrajectoryFileError` whose one-line message names
the file, the line (CSV) or keyframe (JSON), and where they apply the joint,
the value and the limit. The formats are described in docs/trajectories.md.

Positions are in the space telemetry reports (`CLOUD_ANKLE_SPACE`): ankles as
the motors L_Ankle_A/B and R_Ankle_A/B, checked both in motor range and as
pitch/roll. An ankle is named with both its motors or not at all.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    JOINT_INDEX,
    JOINT_NAMES,
    LEG_JOINTS,
    JointLimit,
)
from asimov_cli.motion.joint_arrays import FloatArray, first_violation
from asimov_cli.motion.trajectory_formats import (
    FormatProblem,
    RawTrajectory,
    parse_csv,
    parse_json,
)
from asimov_cli.session.errors import UsageError
from asimov_cli.wire.codec import KD_MAX, KP_MAX

MAX_FILE_BYTES = 8 * 1024 * 1024
"""Largest trajectory file read (8 MiB: about an hour of 25 joints at 10 Hz in CSV)."""
MAX_TIME_S = 3600.0
"""Latest keyframe time allowed (s): bounds the plan's memory (an hour at 50 Hz is 36 MB)."""
FORMATS = (".json", ".csv")


class TrajectoryFileError(UsageError):
    """A trajectory file that must not be played; the message names file, place and cause."""


@dataclass(frozen=True, eq=False)
class Keyframes:
    """The checked content of a trajectory file.

    `positions` has one row per keyframe and one column per joint in `joints`
    (firmware indices, ascending), in rad, in the command space. `kp`/`kd` are
    25 gains in firmware order or None (the edge fills its defaults).
    """

    source: Path
    joints: tuple[int, ...]
    times: FloatArray
    positions: FloatArray
    kp: tuple[float, ...] | None
    kd: tuple[float, ...] | None
    upper_only: bool
    lines: tuple[int, ...] | None  # the CSV line of each keyframe; None for JSON

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the joints the file moves, in firmware order."""
        return tuple(JOINT_NAMES[j] for j in self.joints)

    @property
    def count(self) -> int:
        """Number of keyframes."""
        return len(self.times)

    def where(self, k: int) -> str:
        """How a message names keyframe `k` (0-based): "line 7" (CSV) or "keyframe 3" (JSON)."""
        return f"line {self.lines[k]}" if self.lines is not None else f"keyframe {k + 1}"

    def error(self, message: str, k: int | None = None) -> TrajectoryFileError:
        """A TrajectoryFileError about keyframe `k` (or the whole file) of this file."""
        place = "" if k is None else f"{self.where(k)}: "
        return TrajectoryFileError(f"{self.source}: {place}{message}")


def _read_text(path: Path) -> str:
    def fail(message: str) -> TrajectoryFileError:
        return TrajectoryFileError(f"{path}: {message}")

    try:
        info = os.stat(path)
        if stat.S_ISDIR(info.st_mode):
            raise fail("is a directory, not a trajectory file")
        if not stat.S_ISREG(info.st_mode):
            raise fail("is not a regular file")
        if info.st_size > MAX_FILE_BYTES:
            raise fail(f"is {info.st_size} bytes, over the {MAX_FILE_BYTES // 2**20} MiB limit")
        with open(path, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise fail("no such file") from None
    except PermissionError:
        raise fail("permission denied") from None
    except OSError as error:
        raise fail(f"cannot be read ({error.strerror or error})") from None
    if len(data) > MAX_FILE_BYTES:
        raise fail(f"is over the {MAX_FILE_BYTES // 2**20} MiB limit")
    if b"\0" in data:
        raise fail("is a binary file, not JSON or CSV text")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise fail(
            f"is not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start})"
        ) from None
    if not text.strip():
        raise fail("is empty")
    return text


def load_trajectory(
    path: Path,
    *,
    upper_only: bool = False,
    limits: Mapping[str, JointLimit | None] | None = None,
) -> Keyframes:
    """Read and check a trajectory file; raise TrajectoryFileError for the first problem.

    `upper_only=True` (the `--upper-only` option) marks the trajectory upper-body
    only, as `"upper_only": true` in a JSON file does; such a file may name no
    leg joint. `limits` replaces the default joint limits (e.g. a profile's).
    """
    suffix = path.suffix.lower()
    if suffix not in FORMATS and not path.is_dir():
        raise TrajectoryFileError(
            f"{path}: unknown trajectory format {suffix or '(no extension)'!r}; "
            "name it .json or .csv"
        )
    text = _read_text(path)
    try:
        raw = parse_json(text) if suffix == ".json" else parse_csv(text)
    except FormatProblem as problem:
        place = f"{problem.where}: " if problem.where else ""
        raise TrajectoryFileError(f"{path}: {place}{problem.message}") from None
    return _checked(path, raw, upper_only or raw.upper_only, limits)


def _checked(
    path: Path,
    raw: RawTrajectory,
    upper_only: bool,
    limits: Mapping[str, JointLimit | None] | None,
) -> Keyframes:
    """Keyframes in firmware column order, after every check on their values."""
    order = sorted(range(len(raw.names)), key=lambda c: JOINT_INDEX[raw.names[c]])
    joints = tuple(JOINT_INDEX[raw.names[c]] for c in order)
    values = np.frombuffer(raw.values, dtype=np.float64).reshape(-1, len(raw.names))
    positions = np.ascontiguousarray(values[:, order])
    times = np.frombuffer(raw.times, dtype=np.float64).copy()
    positions.setflags(write=False)
    times.setflags(write=False)
    frames = Keyframes(
        source=path,
        joints=joints,
        times=times,
        positions=positions,
        kp=None if raw.kp is None else tuple(raw.kp),
        kd=None if raw.kd is None else tuple(raw.kd),
        upper_only=upper_only,
        lines=None if raw.lines is None else tuple(raw.lines),
    )
    if frames.count == 0:
        raise frames.error("has no keyframes")
    _check_joint_set(frames)
    _check_times(frames)
    violation = first_violation(frames.positions, frames.joints, limits)
    if violation is not None:
        raise frames.error(violation[1], violation[0])
    for what, gains, high in (("kp", frames.kp, KP_MAX), ("kd", frames.kd, KD_MAX)):
        for name, value in zip(JOINT_NAMES, gains or (), strict=False):
            if not 0.0 <= value <= high:
                raise frames.error(f"{what} {name}={value:g} is outside 0..{high:g}")
    return frames


def _check_joint_set(frames: Keyframes) -> None:
    named = set(frames.joints)
    for a, b in ANKLE_PAIRS:
        if (a in named) != (b in named):
            have, lack = (a, b) if a in named else (b, a)
            raise frames.error(
                f"names {JOINT_NAMES[have]} without {JOINT_NAMES[lack]}: "
                "an ankle's two motors set its pitch and roll together, name both"
            )
    if frames.upper_only:
        legs = [JOINT_NAMES[j] for j in frames.joints if j in LEG_JOINTS]
        if legs:
            raise frames.error(f"is upper-body only, yet names the leg joint {legs[0]}")


def _check_times(frames: Keyframes) -> None:
    times = frames.times
    for k in np.flatnonzero((times < 0) | (times > MAX_TIME_S)):
        raise frames.error(f"t={times[k]:g} s is outside 0..{MAX_TIME_S:g} s", int(k))
    for k in np.flatnonzero(np.diff(times) <= 0) + 1:
        raise frames.error(
            f"t={times[k]:g} s does not come after t={times[k - 1]:g} s of the keyframe "
            "before (times must increase strictly)",
            int(k),
        )
