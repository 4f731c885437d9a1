"""`SimRobot`: the simulated Asimov edge and firmware, with no I/O and no asyncio."""

from __future__ import annotations

import math
import random
from collections.abc import Callable

from asimov_cli.model.alerts import (
    DAMP_LATCHED_FLAG,
    FALL_DETECTED,
    MOTOR_OVERTEMP,
    Severity,
    error_flag_for_alert,
)
from asimov_cli.model.joints import JOINT_COUNT
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim.body import Body, Velocity
from asimov_cli.sim.config import (
    ARM_HOLD_S,
    FALLEN_GRAVITY_Z,
    STAND_RAMP_S,
    UPRIGHT_GRAVITY_Z,
    SimConfig,
)
from asimov_cli.sim.events import EdgeEvents
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.sim.handling import ModeMachine
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.sim.telemetry import TelemetryBuilder
from asimov_cli.sim.thermal import Thermal
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

MAX_SUBSTEP_S = 0.02


class SimRobot(ModeMachine):
    """The simulated robot: a DAMP/STAND/MOVE state machine over a body, motors and an edge.

    Feed it command bytes with `handle_command`, advance it with `step(dt_s)`
    (sim seconds), read it with `make_telemetry()` / `telemetry_frame()` and
    collect system events with `pop_events()`. Everything random comes from
    generators seeded by `config.seed`, so the same seed and the same calls give
    the same bytes; pass `clock_us` to make the wall-clock timestamps repeatable too.

    Modes (facts §3): STAND in DAMP starts a `STAND_RAMP_S` ramp (telemetry
    still says DAMP) that ends in STAND. The robot is armed once upright
    (gravity z < -0.87) for `ARM_HOLD_S` in STAND. A velocity in armed STAND
    enters MOVE; in DAMP or un-armed STAND it is ignored. STAND from MOVE
    stands still; DAMP from anywhere goes limp, and a standing body collapses.
    A collapse from MOVE is a fall: FALL_DETECTED is set once gravity z rises
    above -0.5 and clears when the robot is upright again.
    The STAND ramp brings a lying robot upright too, as if a handler lifted
    it, so a simulated session can always stand again after DAMP.

    Velocity watchdog: the vendor SDK re-sends a held velocity at 10 Hz, so in
    MOVE a velocity older than `config.velocity_timeout_s` link seconds is
    treated as zero: the robot keeps balancing in MOVE but stops walking. This
    is the simulator's safety choice; the real firmware's timeout is not published.

    Overtemperature: when MOTOR_OVERTEMP is set in STAND or MOVE the firmware
    safety layer forces DAMP and sets error_flags bit 0 (DAMP latched) with the
    alert's bit; both bits stay until restart (a new SimRobot). STAND is refused
    while any motor still has MOTOR_OVERTEMP (until it cools below 70 °C).
    """

    def __init__(
        self, config: SimConfig | None = None, *, clock_us: Callable[[], int] = codec.now_us
    ) -> None:
        self.config = config if config is not None else SimConfig()
        seed = self.config.seed
        self.clock_us = clock_us
        self.world_rng = random.Random(f"{seed}:world")
        self.sim_time = 0.0
        self.commands: list[ReceivedCommand] = []
        self.undecodable = 0
        self.error_flags = 0
        start = self.config.start_mode
        self.body = Body(lying=start is RobotMode.DAMP)
        self.thermal = Thermal(self.config.ambient_c, JOINT_COUNT, random.Random(f"{seed}:heat"))
        self.events = EdgeEvents(self.config, random.Random(f"{seed}:events"), clock_us)
        self.telemetry = TelemetryBuilder(self, random.Random(f"{seed}:noise"))
        self._drop_rng = random.Random(f"{seed}:drop")
        self._corrupt_rng = random.Random(f"{seed}:corrupt")
        self._mode = start
        self._ramp_elapsed: float | None = None
        self._upright_s = ARM_HOLD_S if self.config.armed else 0.0
        self._velocity = Velocity()
        self._last_velocity_link_s = -math.inf
        self._targets = list(STAND_POSE)
        self._trajectory: list[tuple[float, list[float], bool]] = []
        self._trajectory_start = 0.0
        self._collapse_from_move = False
        self._fall_direction = 0.0
        self._fall_alert_us: int | None = None

    @property
    def fw_time_us(self) -> int:
        """The firmware clock now: µs since the firmware booted, not since the epoch."""
        return self.telemetry.fw_origin_us + round(self.sim_time * 1e6)

    # ---------------------------------------------------------------- input
    def handle_command(self, payload: bytes, received_us: int) -> ReceivedCommand | None:
        """Decode and apply one command packet; undecodable bytes are only counted."""
        command = codec.decode_command(payload)
        if command is None:
            self.undecodable += 1
            return None
        self.events.command_received(self.link_time)
        applied, note = self._dispatch(command)
        record = ReceivedCommand(command, bytes(payload), received_us, applied, note, self._mode)
        self.commands.append(record)
        if applied:
            self.telemetry.command_applied(command.sequence, received_us)
        return record

    def inject_error(self, subsystem: pb.Subsystem, code: str, message: str) -> pb.EdgeEvent:
        """Queue an EdgeError event, as the edge reports a failing subsystem."""
        return self.events.error(subsystem, code, message)

    def pop_events(self) -> list[pb.EdgeEvent]:
        """The system events that became due since the last call, oldest first."""
        return self.events.pop()

    # ----------------------------------------------------------------- time
    def step(self, dt_s: float) -> None:
        """Advance the robot by `dt_s` sim seconds (in sub-steps of at most 20 ms)."""
        if dt_s <= 0:
            return
        steps = max(1, math.ceil(dt_s / MAX_SUBSTEP_S - 1e-9))
        for _ in range(steps):
            self._substep(dt_s / steps)

    def _substep(self, h: float) -> None:
        self.sim_time += h
        body = self.body
        if self._mode is RobotMode.DAMP:
            if self._ramp_elapsed is not None:
                self._ramp_elapsed += h
                progress = min(1.0, self._ramp_elapsed / STAND_RAMP_S)
                body.rise(h, progress)
                if progress >= 1.0:
                    self._ramp_elapsed = None
                    self._mode = RobotMode.STAND
                    self._upright_s = 0.0
            else:
                body.limp(h, self._fall_direction)
        else:
            body.hold(h, self._current_targets(), self.walking_velocity)
            upright = body.gravity()[2] < UPRIGHT_GRAVITY_Z
            self._upright_s = self._upright_s + h if upright else 0.0
        for alert in self.thermal.step(h, body.current, self.fw_time_us):
            if alert.rule.severity is Severity.CRITICAL:
                self.error_flags |= error_flag_for_alert(alert.rule.alert_id)
            if alert.rule.alert_id == MOTOR_OVERTEMP and self._mode is not RobotMode.DAMP:
                self.error_flags |= DAMP_LATCHED_FLAG
                self._enter_damp()
        self._update_fall()
        self.events.step(h, self.sim_time, self.link_time, self._mode is RobotMode.MOVE)

    def _update_fall(self) -> None:
        gravity_z = self.body.gravity()[2]
        if self._fall_alert_us is None:
            if self._collapse_from_move and gravity_z > FALLEN_GRAVITY_Z:
                self._fall_alert_us = self.fw_time_us
                self.error_flags |= error_flag_for_alert(FALL_DETECTED)
        elif gravity_z < UPRIGHT_GRAVITY_Z:
            self._fall_alert_us = None
            self._collapse_from_move = False

    def _current_targets(self) -> list[float]:
        if not self._trajectory:
            return self._targets
        elapsed = self.sim_time - self._trajectory_start
        active = self._trajectory[0]
        for segment in self._trajectory:
            if segment[0] <= elapsed:
                active = segment
        _, positions, upper_only = active
        targets = list(STAND_POSE)
        first = 12 if upper_only else 0
        targets[first:] = positions[first:]
        return targets

    # ------------------------------------------------------------ telemetry
    def make_telemetry(self) -> pb.EdgeTelemetry:
        """The next telemetry frame (advances the telemetry sequence)."""
        return self.telemetry.build()

    def telemetry_frame(self) -> bytes | None:
        """The next frame's bytes, or None when `drop_fraction` loses it on the way.

        A dropped frame still used its sequence number, as a frame lost on the
        link would: the client sees the gap.
        """
        payload = self.make_telemetry().SerializeToString()
        if self._drop_rng.random() < self.config.drop_fraction:
            return None
        if self._corrupt_rng.random() < self.config.corrupt_fraction:
            # Cut inside the packed joint arrays: a truncated frame no parser accepts.
            return payload[: len(payload) // 2]
        return payload

    def fall_alert(self) -> pb.FirmwareAlert | None:
        """FALL_DETECTED as telemetry carries it, while set."""
        if self._fall_alert_us is None:
            return None
        tilt_deg = math.degrees(self.body.tilt)
        return pb.FirmwareAlert(
            id=FALL_DETECTED,
            severity=int(Severity.CRITICAL),
            value=round(tilt_deg),
            threshold=round(math.degrees(math.acos(-FALLEN_GRAVITY_Z))),
            first_set_us=self._fall_alert_us,
            source_id=0,
        )
