"""The pieces `Board` is folded from: bounded rings and small read-only notes.

Pure Python over the model and the wire: no Textual, no Rich. Each ring has a
fixed size, so a dashboard left open for days holds as much as one open for a
minute, and a 200 Hz stream costs no more memory than a 10 Hz one.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from asimov_cli.model.active_alerts import ActiveAlert
from asimov_cli.wire import edge_cloud_pb2 as pb

Vector3 = tuple[float, float, float]


class TempHistory:
    """One temperature ring per joint, sampled at most `sample_hz` times a second.

    `offer(at_mono, temps)` is called for every frame but records only when a
    sample is due, so the cost follows `sample_hz`, not the telemetry rate. A
    frame whose temperature array is missing or of the wrong length records
    NaN for every joint, so the rings stay aligned in time.
    """

    def __init__(self, joints: int, span_s: float, sample_hz: float) -> None:
        self.period_s = 1.0 / sample_hz
        self.capacity = max(1, round(span_s * sample_hz))
        self.rings: tuple[deque[float], ...] = tuple(
            deque(maxlen=self.capacity) for _ in range(joints)
        )
        self.samples = 0  # recorded so far, ever: bumps once per sample
        self._next_due: float | None = None

    def due(self, at_mono: float) -> bool:
        """True when a frame received at `at_mono` should be recorded."""
        return self._next_due is None or at_mono >= self._next_due

    def record(self, at_mono: float, temps: Sequence[float] | None) -> None:
        """Append one sample per joint (NaN for each when `temps` is None)."""
        for index, ring in enumerate(self.rings):
            ring.append(temps[index] if temps is not None else math.nan)
        self.samples += 1
        due = self._next_due
        # Keep a steady cadence; after a gap (or at the start) restart it from now.
        if due is None or at_mono >= due + self.period_s:
            self._next_due = at_mono + self.period_s
        else:
            self._next_due = due + self.period_s

    def offer(self, at_mono: float, temps: Sequence[float] | None) -> bool:
        """Record when due; True when a sample was recorded."""
        if not self.due(at_mono):
            return False
        self.record(at_mono, temps)
        return True


class RateMeter:
    """Frames per second over the last `window_s`, from a bounded ring of receive times."""

    def __init__(self, window_s: float = 2.0, capacity: int = 1024) -> None:
        self.window_s = window_s
        self._times: deque[float] = deque(maxlen=capacity)
        self._first: float | None = None

    def add(self, at_mono: float) -> None:
        """Note one frame received at `at_mono`."""
        if self._first is None:
            self._first = at_mono
        self._times.append(at_mono)

    def rate_hz(self, now_mono: float) -> float | None:
        """The rate now: None before any frame, 0.0 once none came within the window."""
        if self._first is None:
            return None
        start = now_mono - self.window_s
        times = self._times
        recent = 0
        for at in reversed(times):  # newest first; stop at the window's edge
            if at <= start:
                break
            recent += 1
        if recent == 0:
            return 0.0
        if recent == 1:
            return None if self._first > start else 1 / self.window_s
        # Intervals between the frames, not frames per window: counting whole
        # frames in a window makes a steady 10 Hz read 9.5 or 10 at random.
        oldest, newest = times[len(times) - recent], times[-1]
        intervals = recent - 1
        span = newest - oldest
        if span <= 0:
            return None
        # Once frames stop, the silence since the last one counts too, so the
        # rate falls towards 0 instead of holding the last stream's value.
        span = max(span, now_mono - oldest - span / intervals)
        return intervals / span


def roll_pitch_yaw_deg(quat: Sequence[float]) -> Vector3 | None:
    """Roll, pitch and yaw in degrees from an `imu_quat` in [w, x, y, z] order.

    The order is the simulator's (`sim.body.Body.quaternion`) and the vendor
    SDK's `base_quat`. Angles are the usual Z-Y-X (yaw, then pitch, then roll)
    decomposition, of the quaternion normalised first. None for an array that
    is not 4 finite numbers of a usable length.
    """
    if len(quat) != 4:
        return None
    w, x, y, z = quat
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not math.isfinite(norm) or norm < 1e-6:
        return None
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return (math.degrees(roll), math.degrees(pitch), math.degrees(yaw))


def vector3(values: Sequence[float]) -> Vector3 | None:
    """Three numbers as a tuple; None for an array of another length."""
    if len(values) != 3:
        return None
    return (values[0], values[1], values[2])


@dataclass(frozen=True, slots=True)
class JointArrays:
    """The latest frame's per-joint arrays, firmware order; None where missing or mis-sized."""

    pos: tuple[float, ...] | None
    vel: tuple[float, ...] | None
    current: tuple[float, ...] | None
    temp: tuple[float, ...] | None


@dataclass(frozen=True, slots=True)
class ImuReading:
    """The latest frame's IMU: orientation (deg) from imu_quat, gravity and gyro (rad/s)."""

    roll_pitch_yaw_deg: Vector3 | None
    quat: tuple[float, ...]  # as sent, for showing a bad one
    gravity: Vector3 | None
    gyro: Vector3 | None


@dataclass(frozen=True, slots=True)
class ClearedAlert:
    """An alert that cleared, and when (this machine's monotonic clock)."""

    alert: ActiveAlert
    cleared_mono: float


@dataclass(frozen=True, slots=True)
class ModeCommandNote:
    """The last mode command this client sent."""

    mode: str
    sequence: int
    at_mono: float


@dataclass(frozen=True, slots=True)
class ControllerNote:
    """The last ControllerEvent: which controller took over from which, and why."""

    previous: str
    current: str
    reason: str
    at_mono: float


@dataclass(frozen=True, slots=True)
class DiagnosticsNote:
    """The latest EdgeDiagnostics event and when it arrived."""

    diagnostics: pb.EdgeDiagnostics
    sequence: int
    received_us: int
    at_mono: float


@dataclass(frozen=True, slots=True)
class ErrorNote:
    """The last EdgeError: subsystem by name (`SUBSYSTEM_<n>` when unknown), code, message."""

    subsystem: str
    code: str
    message: str
    at_mono: float


@dataclass(frozen=True, slots=True)
class AppliedTiming:
    """The robot's timing of the last command it applied (`EdgeTelemetry.applied_cmd`)."""

    seq: int
    recv_us: int
    proc_us: int
    age_us: int


def subsystem_name(number: int) -> str:
    """`CAMERA`, `FW_LINK`, ... for a Subsystem number; `SUBSYSTEM_<n>` for a newer one."""
    try:
        return pb.Subsystem.Name(number).removeprefix("SUBSYSTEM_")
    except ValueError:
        return f"SUBSYSTEM_{number}"
