"""The mode state machine and what each decoded command does to it.

Modes are decoded by name (`mode_from_command`), never by number: the command
enum and the telemetry enum number them differently.

Trajectories: a `full` trajectory is a list of instantaneous PD targets, each
held for its `duration` (seconds) and then replaced by the next; the last one
is held until the mode changes or STAND is sent again. The robot does not
interpolate, so the joints jump toward each target at the PD tracking rate.
Applied in STAND; in MOVE only an `upper_only` trajectory is applied (the
policy owns the legs); never in DAMP. Targets outside a published joint limit
are clamped to it, a segment without exactly 25 finite positions rejects the
whole request, and `kp`/`kd` are recorded but not simulated. Stored
trajectories (`id`) are recorded and ignored: the simulator stores none.

Velocities outside the published ranges are clamped to them, as a firmware
limit would; non-finite velocities are ignored.
"""

from __future__ import annotations

import math
import random

from asimov_cli.model.alerts import MOTOR_OVERTEMP
from asimov_cli.model.joints import DEFAULT_LIMITS, JOINT_COUNT, JOINT_NAMES
from asimov_cli.model.modes import RobotMode, mode_from_command
from asimov_cli.sim.body import Body, Velocity
from asimov_cli.sim.config import ARM_HOLD_S, SimConfig
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.sim.thermal import Thermal
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

Outcome = tuple[bool, str]


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


class ModeMachine:
    """DAMP/STAND/MOVE, arming, and the effect of each command (base of SimRobot)."""

    config: SimConfig
    body: Body
    thermal: Thermal
    world_rng: random.Random
    sim_time: float
    _mode: RobotMode
    _ramp_elapsed: float | None
    _upright_s: float
    _velocity: Velocity
    _last_velocity_link_s: float
    _targets: list[float]
    _trajectory: list[tuple[float, list[float], bool]]
    _trajectory_start: float
    _collapse_from_move: bool
    _fall_direction: float
    _fall_alert_us: int | None

    # ---------------------------------------------------------------- state
    @property
    def mode(self) -> RobotMode:
        """The mode telemetry reports (DAMP during the STAND ramp)."""
        return self._mode

    @property
    def ramping(self) -> bool:
        """True during the STAND ramp out of DAMP."""
        return self._ramp_elapsed is not None

    @property
    def armed(self) -> bool:
        """True once the robot has stood upright for the arming hold."""
        return self._mode is not RobotMode.DAMP and self._upright_s >= ARM_HOLD_S - 1e-9

    @property
    def link_time(self) -> float:
        """Sim time in real seconds: what client-paced timeouts are measured in."""
        return self.sim_time / self.config.time_scale

    @property
    def walking_velocity(self) -> Velocity:
        """The velocity the policy tracks now (zero outside MOVE or after the watchdog)."""
        if self._mode is not RobotMode.MOVE:
            return Velocity()
        if self.link_time - self._last_velocity_link_s > self.config.velocity_timeout_s:
            return Velocity()
        return self._velocity

    @property
    def fall_detected(self) -> bool:
        """True while FALL_DETECTED is set."""
        return self._fall_alert_us is not None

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
        if self._mode is RobotMode.STAND and not self.armed:
            return False, "ignored: velocity before the robot is armed"
        clamped = Velocity(
            _clamp(v.vx, codec.VX_LIMIT), _clamp(v.vy, codec.VY_LIMIT),
            _clamp(v.vyaw, codec.VYAW_LIMIT),
        )  # fmt: skip
        if self._mode is RobotMode.STAND:
            self._mode = RobotMode.MOVE
            self._trajectory = [seg for seg in self._trajectory if seg[2]]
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
        self._trajectory = []
        self._targets = list(STAND_POSE)
        if self._mode is RobotMode.DAMP:
            if self._ramp_elapsed is not None:
                return True, "STAND ramp already running"
            self._ramp_elapsed = 0.0
            self.body.begin_rise()
            return True, "STAND ramp started"
        self._mode = RobotMode.STAND
        self._velocity = Velocity()
        return True, ""

    def _enter_damp(self) -> None:
        if self._mode is RobotMode.MOVE:
            self._collapse_from_move = True
        self._fall_direction = self.world_rng.uniform(-math.pi, math.pi)
        self._mode = RobotMode.DAMP
        self._ramp_elapsed = None
        self._velocity = Velocity()
        self._trajectory = []
        self._upright_s = 0.0

    def _on_trajectory(self, request: pb.TrajectoryRequest) -> Outcome:
        source = request.WhichOneof("source")
        if source == "id":
            return False, f"ignored: stored trajectory {request.id!r} (the simulator has none)"
        segments = list(request.full.segments) if source == "full" else []
        if not segments:
            return False, "ignored: trajectory without segments"
        for k, segment in enumerate(segments):
            if len(segment.positions) != JOINT_COUNT:
                return False, f"rejected: segment {k} has {len(segment.positions)} positions"
            if not all(math.isfinite(p) for p in segment.positions):
                return False, f"rejected: segment {k} has a non-finite position"
        if self._mode is RobotMode.DAMP:
            return False, "ignored: trajectory in DAMP"
        if self._mode is RobotMode.MOVE and not request.upper_only:
            return False, "ignored: full-body trajectory in MOVE (the policy owns the legs)"
        schedule, start, clamped = [], 0.0, False
        for segment in segments:
            positions = []
            for name, value in zip(JOINT_NAMES, segment.positions, strict=True):
                limit = DEFAULT_LIMITS[name]
                bounded = value if limit is None else max(limit.low, min(limit.high, value))
                clamped = clamped or bounded != value
                positions.append(bounded)
            schedule.append((start, positions, request.upper_only))
            duration = segment.duration
            start += duration if math.isfinite(duration) and duration > 0 else 0.0
        self._trajectory = schedule
        self._trajectory_start = self.sim_time
        return True, "clamped to the joint limits" if clamped else ""
