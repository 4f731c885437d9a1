"""The simulated body: joint positions, velocities and currents, and the IMU.

Not a physics engine: each posture is a small, plausible model.

- `limp` (DAMP): joints sag toward a lying pose and a standing body tips over,
  faster as it leans, until it lies flat (projected gravity z near 0).
- `rise` (the STAND ramp): joints move on a straight line from where they were
  to the stand pose and the body is brought upright, as a handler or gantry
  would lift a lying robot.
- `hold` (STAND after the ramp, and MOVE/POLICY): joints track PD targets (time
  constant `TRACK_TAU_S`); while walking the policy adds a gait proportional to
  speed, the body sways a little and yaw integrates the turn rate. A body
  given a `lean_rad` holds that lean (a robot propped on a stand).
- `drive` (MOVE/TRAJECTORY): joints track PD targets with no balance loop. A
  body within `STATIC_TILT_RAD` of vertical stays as it is; one leaning further
  (or lying, when the session began in DAMP) keeps toppling as in `limp`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from asimov_cli.model.joints import JOINT_COUNT
from asimov_cli.sim.gait import GAIT, HOLD_CURRENT_A, LIMP_POSE, STAND_POSE, WALK_CURRENT_A

TRACK_TAU_S = 0.03
SAG_TAU_S = 0.4
WALK_TAU_S = 0.3
SWAY_TAU_S = 0.1
LYING_TILT_RAD = 1.5
STATIC_TILT_RAD = 0.25
UPPER_HOLD_A = 0.3


@dataclass
class Velocity:
    """A planar walking velocity: vx, vy (m/s) and vyaw (rad/s)."""

    vx: float = 0.0
    vy: float = 0.0
    vyaw: float = 0.0

    @property
    def speed(self) -> float:
        """A single effort number: planar speed plus a share of the turn rate."""
        return math.hypot(self.vx, self.vy) + 0.3 * abs(self.vyaw)


def _approach(value: float, goal: float, dt: float, tau: float) -> float:
    return goal + (value - goal) * math.exp(-dt / tau)


def quat_multiply(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    """Hamilton product of two [w, x, y, z] quaternions."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


class Body:
    """Joint and IMU state of the robot, advanced by one posture model per step."""

    def __init__(self, lying: bool, lean_rad: float = 0.0) -> None:
        pose = LIMP_POSE if lying else STAND_POSE
        self.pos = list(pose)
        self.vel = [0.0] * JOINT_COUNT
        self.current = [0.0] * JOINT_COUNT
        # How far a held body leans about x, as if propped on a stand (0: upright).
        self.lean_rad = lean_rad
        # Tilt as a small axis-angle vector about body x and y; yaw separately.
        self.tilt_x = 0.0 if lying else lean_rad
        self.tilt_y = LYING_TILT_RAD if lying else 0.0
        self.tilt_rate = (0.0, 0.0)
        self.yaw = 0.0
        self.walk = Velocity()
        self.gait_phase = 0.0
        self._rise_from: tuple[list[float], float, float] = (list(self.pos), 0.0, 0.0)

    # ------------------------------------------------------------- sensors
    @property
    def tilt(self) -> float:
        """Angle between the body's up axis and the vertical, radians."""
        return math.hypot(self.tilt_x, self.tilt_y)

    def quaternion(self) -> tuple[float, float, float, float]:
        """Orientation [w, x, y, z]: yaw about the vertical, then the tilt."""
        yaw_q = (math.cos(self.yaw / 2), 0.0, 0.0, math.sin(self.yaw / 2))
        angle = self.tilt
        if angle < 1e-12:
            return yaw_q
        s = math.sin(angle / 2) / angle
        tilt_q = (math.cos(angle / 2), self.tilt_x * s, self.tilt_y * s, 0.0)
        return quat_multiply(yaw_q, tilt_q)

    def gravity(self) -> tuple[float, float, float]:
        """World gravity (unit, pointing down) seen in the body frame."""
        angle = self.tilt
        if angle < 1e-12:
            return (0.0, 0.0, -1.0)
        ux, uy = self.tilt_x / angle, self.tilt_y / angle
        s, c = math.sin(angle), math.cos(angle)
        # Rotating (0, 0, -1) by -angle about the horizontal axis (ux, uy, 0).
        return (uy * s, -ux * s, -c)

    def gyro(self) -> tuple[float, float, float]:
        """Angular velocity in the body frame, rad/s."""
        return (self.tilt_rate[0], self.tilt_rate[1], self.walk.vyaw)

    # ------------------------------------------------------------ postures
    def _move_joints(self, dt: float, new: Sequence[float]) -> None:
        self.vel = [(n - p) / dt for n, p in zip(new, self.pos, strict=True)]
        self.pos = list(new)

    def _set_tilt(self, dt: float, tx: float, ty: float) -> None:
        self.tilt_rate = ((tx - self.tilt_x) / dt, (ty - self.tilt_y) / dt)
        self.tilt_x, self.tilt_y = tx, ty

    def limp(self, dt: float, fall_direction: float) -> None:
        """DAMP: compliant joints sag, a standing body topples along `fall_direction` (rad)."""
        sagged = [_approach(p, g, dt, SAG_TAU_S) for p, g in zip(self.pos, LIMP_POSE, strict=True)]
        self._move_joints(dt, sagged)
        self.current = [0.0] * JOINT_COUNT
        self._settle_walk(dt)
        self._topple(dt, fall_direction)

    def _settle_walk(self, dt: float) -> None:
        # Without the policy nothing drives the walk: it dies out, the heading drifts to a stop.
        self.walk = Velocity(*(_approach(v, 0.0, dt, 0.1) for v in self._walk_tuple()))
        self.yaw = math.remainder(self.yaw + self.walk.vyaw * dt, 2 * math.pi)

    def _topple(self, dt: float, fall_direction: float) -> None:
        angle = self.tilt
        if angle < LYING_TILT_RAD:
            if angle < 1e-6:
                ux, uy = math.cos(fall_direction), math.sin(fall_direction)
            else:
                ux, uy = self.tilt_x / angle, self.tilt_y / angle
            angle = min(LYING_TILT_RAD, angle + (0.3 + 4.0 * math.sin(angle)) * dt)
            self._set_tilt(dt, ux * angle, uy * angle)
        else:
            self.tilt_rate = (0.0, 0.0)

    def begin_rise(self) -> None:
        """Remember where the STAND ramp starts from."""
        self._rise_from = (list(self.pos), self.tilt_x, self.tilt_y)

    def rise(self, dt: float, progress: float) -> None:
        """The STAND ramp at `progress` (0..1): joints and body on a line to standing."""
        start, tx, ty = self._rise_from
        self._move_joints(
            dt, [s + (g - s) * progress for s, g in zip(start, STAND_POSE, strict=True)]
        )
        self._set_tilt(dt, tx * (1 - progress), ty * (1 - progress))
        self._settle_walk(dt)
        self.current = [
            (3.0 if i < 12 else 0.5) * (0.5 + 0.5 * progress) for i in range(JOINT_COUNT)
        ]

    def drive(self, dt: float, targets: Sequence[float], fall_direction: float) -> None:
        """MOVE/TRAJECTORY: track `targets` with no balance; a leaning body keeps falling."""
        tracked = [_approach(p, g, dt, TRACK_TAU_S) for p, g in zip(self.pos, targets, strict=True)]
        self._move_joints(dt, tracked)
        self._settle_walk(dt)
        if self.tilt <= STATIC_TILT_RAD:
            self.tilt_rate = (0.0, 0.0)
            self.current = self._hold_current(targets, 0.0)
        else:
            self._topple(dt, fall_direction)
            # Lying or falling, the legs carry no weight: only the tracking effort shows.
            self.current = [
                UPPER_HOLD_A + 2.0 * abs(t - p) for t, p in zip(targets, self.pos, strict=True)
            ]

    def hold(self, dt: float, targets: Sequence[float], command: Velocity) -> None:
        """STAND or MOVE: track `targets`, walking at `command` (zero: stand still)."""
        self.walk = Velocity(
            *(
                _approach(v, c, dt, WALK_TAU_S)
                for v, c in zip(self._walk_tuple(), _t(command), strict=True)
            )
        )
        speed = self.walk.speed
        amplitude = min(1.0, speed)
        if speed > 0.01:
            self.gait_phase = (self.gait_phase + 2 * math.pi * (1.6 + 0.5 * speed) * dt) % (
                2 * math.pi
            )
        goal = list(targets)
        for index, (amp, offset, turn) in GAIT.items():
            wave = math.sin(self.gait_phase + offset)
            goal[index] += amp * amplitude * wave + turn * self.walk.vyaw * wave
        tracked = [_approach(p, g, dt, TRACK_TAU_S) for p, g in zip(self.pos, goal, strict=True)]
        self._move_joints(dt, tracked)
        self.yaw = math.remainder(self.yaw + self.walk.vyaw * dt, 2 * math.pi)
        sway_x = 0.02 * amplitude * math.sin(self.gait_phase)
        sway_y = 0.01 * amplitude * math.sin(2 * self.gait_phase)
        self._set_tilt(
            dt,
            _approach(self.tilt_x, self.lean_rad + sway_x, dt, SWAY_TAU_S),
            _approach(self.tilt_y, sway_y, dt, SWAY_TAU_S),
        )
        self.current = self._hold_current(targets, speed)

    def _hold_current(self, targets: Sequence[float], speed: float) -> list[float]:
        walking = speed > 0.01
        currents = []
        for i in range(JOINT_COUNT):
            error = abs(targets[i] - self.pos[i])
            if i < 12:
                base = HOLD_CURRENT_A[i] * (1.3 if walking else 1.0)
                stride = 0.7 + 0.3 * abs(math.sin(self.gait_phase + i))
                currents.append(base + WALK_CURRENT_A[i] * speed * stride + 5.0 * error)
            else:
                currents.append(UPPER_HOLD_A * (1.5 if walking else 1.0) + 2.0 * error)
        return currents

    def _walk_tuple(self) -> tuple[float, float, float]:
        return _t(self.walk)


def _t(v: Velocity) -> tuple[float, float, float]:
    return (v.vx, v.vy, v.vyaw)
