"""The mode state machine and what each decoded command does to it.

Modes are decoded by name (`mode_from_command`), never by number: the command
enum and the telemetry enum number them differently. `SimRobot`'s docstring
states the rules; trajectory schedules and sessions are in `sim.trajectory`.

Velocities outside the published ranges are clamped to them, as a firmware
limit would; non-finite velocities are ignored.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from asimov_cli.model.alerts import MOTOR_OVERTEMP
from asimov_cli.model.modes import RobotMode, mode_from_command
from asimov_cli.sim.body import Body, Velocity
from asimov_cli.sim.config import ARM_HOLD_S, STAND_RAMP_S, UPRIGHT_GRAVITY_Z, SimConfig
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.sim.thermal import Thermal
from asimov_cli.sim.trajectory import Schedule, TrajectorySession, schedule_from
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

Outcome = tuple[bool, str]


@dataclass(frozen=True)
class AutoDamp:
    """A DAMP the firmware chose by itself: when (link and sim seconds) and why."""

    link_s: float
    sim_s: float
    reason: str


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


class ModeMachine:
    """DAMP/STAND/MOVE, arming, the STAND ramp and trajectory sessions (base of SimRobot)."""

    config: SimConfig
    body: Body
    thermal: Thermal
    world_rng: random.Random
    sim_time: float
    auto_damps: list[AutoDamp]
    _mode: RobotMode
    _ramp_elapsed: float | None
    _upright_s: float
    _velocity: Velocity
    _last_velocity_link_s: float
    _session: TrajectorySession | None
    _overlay: tuple[Schedule, float] | None
    _collapse_is_fall: bool
    _fall_direction: float
    _fault_damp: bool

    # ---------------------------------------------------------------- state
    @property
    def mode(self) -> RobotMode:
        """The mode telemetry reports (STAND from the start of the STAND ramp)."""
        return self._mode

    @property
    def reported_mode(self) -> RobotMode:
        """The mode RobotState reports: FAULT_DAMP while a latched fault holds it in DAMP."""
        if self._mode is RobotMode.DAMP and self._fault_damp:
            return RobotMode.FAULT_DAMP
        return self._mode

    @property
    def ramping(self) -> bool:
        """True during a STAND ramp (out of DAMP or MOVE) toward the stand pose."""
        return self._ramp_elapsed is not None

    @property
    def in_trajectory_session(self) -> bool:
        """True in MOVE/TRAJECTORY, False in MOVE/POLICY and the other modes."""
        return self._session is not None

    @property
    def armed(self) -> bool:
        """True once the robot has stood upright for the arming hold."""
        return self._mode is not RobotMode.DAMP and self._upright_s >= ARM_HOLD_S - 1e-9

    @property
    def link_time(self) -> float:
        """Sim time in real seconds: what client-paced timeouts are measured in."""
        return self.sim_time / self.config.time_scale

    @property
    def session_time_left(self) -> float | None:
        """Link seconds until the trajectory session times out; None outside one."""
        if self._session is None:
            return None
        return self._session.time_left(self.link_time)

    @property
    def walking_velocity(self) -> Velocity:
        """The velocity the policy tracks now (zero outside MOVE/POLICY or after the watchdog)."""
        if self._mode is not RobotMode.MOVE or self._session is not None:
            return Velocity()
        if self.link_time - self._last_velocity_link_s > self.config.velocity_timeout_s:
            return Velocity()
        return self._velocity

    def _targets(self) -> list[float]:
        """PD targets of the posture in effect (STAND pose, policy pose, or the session's)."""
        if self._session is not None:
            return self._session.targets(self.sim_time)
        if self._overlay is not None:
            schedule, started = self._overlay
            return schedule.overlay(STAND_POSE, self.sim_time - started)
        return list(STAND_POSE)

    def _upright(self) -> bool:
        return self.body.gravity()[2] < UPRIGHT_GRAVITY_Z

    def _ramp_progress(self, h: float) -> float:
        """Advance the STAND ramp by `h` sim seconds; its progress 0..1 (1 ends it)."""
        assert self._ramp_elapsed is not None
        self._ramp_elapsed += h
        progress = min(1.0, self._ramp_elapsed / STAND_RAMP_S)
        if progress >= 1.0:
            self._ramp_elapsed = None
        return progress

    # ------------------------------------------------------------- commands
    def _dispatch(self, command: pb.CloudCommand) -> Outcome:
        kind = command.WhichOneof("command")
        if kind == "velocity":
            return self._on_velocity(command.velocity)
        if kind == "mode":
            return self._on_mode(command.mode.mode)
        if kind == "trajectory":
            return self._on_trajectory(command.trajectory)
        return False, "ignored: envelope without a command"

    def _on_velocity(self, v: pb.VelocityCommand) -> Outcome:
        values = (v.vx, v.vy, v.vyaw)
        if not all(math.isfinite(x) for x in values):
            return False, "ignored: non-finite velocity"
        if self._mode is RobotMode.DAMP:
            return False, "ignored: velocity in DAMP"
        if self._session is not None:
            return False, "ignored: velocity during a trajectory session (send STAND first)"
        if self._mode is RobotMode.STAND and not self.armed:
            return False, "ignored: velocity before the robot is armed"
        clamped = Velocity(
            _clamp(v.vx, codec.VX_LIMIT), _clamp(v.vy, codec.VY_LIMIT),
            _clamp(v.vyaw, codec.VYAW_LIMIT),
        )  # fmt: skip
        if self._mode is RobotMode.STAND:
            self._mode = RobotMode.MOVE
            self._ramp_elapsed = None  # the ramp is advisory: the policy takes over
        self._velocity = clamped
        self._last_velocity_link_s = self.link_time
        changed = (clamped.vx, clamped.vy, clamped.vyaw) != values
        return True, "clamped to the velocity limits" if changed else ""

    def _on_mode(self, value: int) -> Outcome:
        wanted = mode_from_command(value)
        if wanted is RobotMode.DAMP:
            self._enter_damp()
            return True, ""
        if wanted is not RobotMode.STAND:
            return False, f"ignored: unknown mode number {value}"
        if self.thermal.has(MOTOR_OVERTEMP):
            return False, "refused: a motor is over temperature"
        if self._mode is RobotMode.STAND:
            return True, "STAND ramp already running" if self.ramping else "already in STAND"
        self._mode = RobotMode.STAND
        self._session = None
        self._overlay = None
        self._velocity = Velocity()
        self._ramp_elapsed = 0.0
        self.body.begin_rise()
        return True, "STAND ramp started"

    def _enter_damp(self, reason: str | None = None, *, fault: bool = False) -> None:
        """DAMP now; `reason` is given when the firmware chose it (an auto-DAMP).

        `fault`: a latched fault forced it (FAULT_DAMP until the robot stands
        again; a DAMP command on a faulted robot leaves it so).
        """
        self._fault_damp = fault or (self._mode is RobotMode.DAMP and self._fault_damp)
        if self._mode is RobotMode.MOVE and self._upright():
            self._collapse_is_fall = True
        if reason is not None:
            self.auto_damps.append(AutoDamp(self.link_time, self.sim_time, reason))
        self._fall_direction = self.world_rng.uniform(-math.pi, math.pi)
        self._mode = RobotMode.DAMP
        self._ramp_elapsed = None
        self._velocity = Velocity()
        self._session = None
        self._overlay = None
        self._upright_s = 0.0

    def _expire_session(self) -> None:
        """Auto-DAMP once the trajectory session has gone without packets for too long."""
        left = self.session_time_left
        if left is not None and left <= 1e-9:
            self._enter_damp("trajectory session timeout")

    def _on_trajectory(self, request: pb.TrajectoryRequest) -> Outcome:
        if request.WhichOneof("source") == "id":
            return False, f"ignored: stored trajectory {request.id!r} (the simulator has none)"
        schedule = schedule_from(request)
        if isinstance(schedule, str):
            return False, schedule
        note = "clamped to the joint limits" if schedule.clamped else ""
        if self._mode is RobotMode.MOVE and self._session is None:
            if not schedule.upper_only:
                return False, "ignored: full-body trajectory in MOVE (the policy owns the legs)"
            self._overlay = (schedule, self.sim_time)
            return True, note
        if self._session is None:
            # From STAND or straight from DAMP: PD engages on this first packet.
            self._session = TrajectorySession(self.body.pos, self.config.trajectory_timeout_s)
            self._mode = RobotMode.MOVE
            self._ramp_elapsed = None
            self._velocity = Velocity()
        self._session.replace(schedule, self.sim_time, self.link_time)
        return True, note
