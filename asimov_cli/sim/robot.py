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
from asimov_cli.sim.battery import Battery
from asimov_cli.sim.body import Body, Velocity
from asimov_cli.sim.config import ARM_HOLD_S, FALLEN_GRAVITY_Z, UPRIGHT_GRAVITY_Z, SimConfig
from asimov_cli.sim.events import EdgeEvents
from asimov_cli.sim.handling import AutoDamp
from asimov_cli.sim.record import DATAGRAM, LOSSY, RELIABLE, ReceivedCommand
from asimov_cli.sim.sdk_robot import SdkFirmware
from asimov_cli.sim.sdk_state import StateBuilder
from asimov_cli.sim.speaker_log import HeardTrack
from asimov_cli.sim.telemetry import TelemetryBuilder
from asimov_cli.sim.thermal import ActiveAlert, Thermal
from asimov_cli.sim.trajectory import Schedule, TrajectorySession
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol

MAX_SUBSTEP_S = 0.02


class SimRobot(SdkFirmware):
    """The simulated robot: a DAMP/STAND/MOVE state machine over a body, motors and an edge.

    Feed it command bytes with `handle_command`, advance it with `step(dt_s)`
    (sim seconds), read it with `make_telemetry()` / `make_state()` /
    `telemetry_frame()` and collect system events with `pop_events()`. It
    speaks `config.protocol`: the cloud protocol's CloudCommand, EdgeTelemetry
    and events, or the SDK's RobotCommand and RobotState with no events
    (`sim.sdk_wire` for how commands are read, `sim.sdk_state` for the state).
    Everything random comes from generators seeded by `config.seed`, so the
    same seed and the same calls give the same bytes; pass `clock_us` to make
    the wall-clock timestamps repeatable too. `commands` records every decoded
    packet as it arrived (`ReceivedCommand`), applied or not; `auto_damps`
    every DAMP the firmware chose by itself; `heard` every client audio track
    its speaker heard (`sim.speaker_log`, filled by `SimRunner`'s media loop).

    The rules follow the maker's "Robot Control" page (facts §3):

    - STAND from DAMP or MOVE: telemetry reports STAND at once, and the joints
      ramp on a straight line from where they are to the stand pose over
      `STAND_RAMP_S` sim seconds (`ramping` is True meanwhile). A lying body is
      brought upright during the ramp, as if a handler lifted it, so a
      simulated session can always stand again. STAND in STAND changes nothing
      (the joints are at, or ramping to, the stand pose). STAND is refused
      while any motor has MOTOR_OVERTEMP.
    - Arming: the robot is armed once upright (gravity z < -0.87) for
      `ARM_HOLD_S` sim seconds outside DAMP; after a ramp from DAMP that is
      about 1.8 s in. A velocity in armed STAND enters MOVE/POLICY at once (the
      ramp is advisory and ends); in DAMP or un-armed STAND it is ignored.
    - MOVE/POLICY walks at the last velocity. A full-body trajectory is
      ignored; an `upper_only` one drives the arms, waist and neck while the
      policy keeps the legs.
    - MOVE/TRAJECTORY: a `full` TrajectoryRequest in STAND, or straight in DAMP,
      starts a trajectory session (telemetry reports MOVE, `in_trajectory_session`).
      PD engages on the first packet: from DAMP the joints are driven at once
      even though the body lies limp, and it does not stand up by itself; there
      is no balance. Each request replaces the schedule (see `sim.trajectory`).
      A velocity during a session is ignored (the simulator's choice: the page
      names no trajectory-to-policy switch; send STAND first). When no
      trajectory packet has arrived for `config.trajectory_timeout_s` (200 ms;
      2 s on the UDP lane) of link time, the robot auto-DAMPs; `step` splits
      itself at that instant, so the DAMP happens exactly that long after the
      last packet whatever the step size.
    - DAMP from anywhere goes limp, and a standing body collapses. A collapse
      from MOVE (policy or trajectory) of a body that was upright is a fall:
      FALL_DETECTED is set once gravity z rises above -0.5 and clears when the
      robot is upright again. A robot that was lying already does not fall.
    - Stored trajectories (`id`) are recorded and ignored: the simulator has none.

    Velocity watchdog: the vendor SDK re-sends a held velocity at 10 Hz, so in
    MOVE a velocity older than `config.velocity_timeout_s` link seconds is
    treated as zero: the robot keeps balancing in MOVE but stops walking. This
    is the simulator's safety choice; the real firmware's timeout is not published.

    Overtemperature: when MOTOR_OVERTEMP is set in STAND or MOVE the firmware
    safety layer forces DAMP and sets error_flags bit 0 (DAMP latched) with the
    alert's bit; both bits stay until restart (a new SimRobot). `hot_joint`
    in the config starts one motor hot, so this can happen on the first frame.
    RobotState reports that DAMP as FAULT_DAMP.

    Restart (`restart()`, or once `config.restart_after_s` link seconds in): the
    firmware reboots into DAMP with a new firmware_epoch_id, state and
    telemetry sequences from 1, its clock from `RESTART_BOOT_US`, and the
    sticky error flags cleared (those of critical alerts still active come
    back at once).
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
        self.auto_damps: list[AutoDamp] = []
        self.heard: list[HeardTrack] = []
        self.undecodable = 0
        self.error_flags = 0
        start = self.config.start_mode
        self.body = Body(lying=start is RobotMode.DAMP, lean_rad=math.radians(self.config.lean_deg))
        hot = self.config.hot_joint
        self.thermal = Thermal(
            self.config.ambient_c,
            JOINT_COUNT,
            random.Random(f"{seed}:heat"),
            None if hot is None else (hot, self.config.hot_joint_c),
        )
        self.events = EdgeEvents(self.config, random.Random(f"{seed}:events"), clock_us)
        self.telemetry = TelemetryBuilder(self, random.Random(f"{seed}:noise"))
        self.state = StateBuilder(
            self, random.Random(f"{seed}:state"), random.Random(f"{seed}:epoch")
        )
        self.battery = Battery(random.Random(f"{seed}:battery"), self.config.ambient_c)
        self.restarts = 0
        self._drop_rng = random.Random(f"{seed}:drop")
        self._corrupt_rng = random.Random(f"{seed}:corrupt")
        self._mode = start
        self._ramp_elapsed: float | None = None
        self._upright_s = ARM_HOLD_S if self.config.armed and self._upright() else 0.0
        self._velocity = Velocity()
        self._last_velocity_link_s = -math.inf
        self._session: TrajectorySession | None = None
        self._overlay: tuple[Schedule, float] | None = None
        self._collapse_is_fall = False
        self._fall_direction = 0.0
        self._fault_damp = False
        self._fall_alert_us: int | None = None
        self._on_new_alerts(self.thermal.check(self.fw_time_us))

    @property
    def fw_time_us(self) -> int:
        """The firmware clock now: µs since the firmware booted, not since the epoch."""
        return self.telemetry.fw_origin_us + round(self.sim_time * 1e6)

    # ---------------------------------------------------------------- input
    def handle_command(
        self, payload: bytes, received_us: int, *, lossy: bool = False, sender: str = ""
    ) -> ReceivedCommand | None:
        """Decode and apply one command packet (`lossy`: it came on the commands track).

        `sender`: the source address of a UDP datagram (recorded; path `udp`).
        Cloud protocol: undecodable bytes are only counted. SDK protocol: every
        packet is recorded, a rejected one with its reason (`sim.sdk_wire`).
        """
        if self.config.protocol is WireProtocol.SDK:
            path = LOSSY if lossy else DATAGRAM if sender else RELIABLE
            return self._handle_robot_command(payload, received_us, path, sender)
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

    def restart(self) -> None:
        """The firmware reboots now (see the class docstring)."""
        self.restarts += 1
        self.state.restart()
        self.telemetry.restart(round(self.sim_time * 1e6))
        self._enter_damp("firmware restart")
        self._fault_damp = False
        self._upright_s = 0.0
        self.error_flags = 0
        for alert in self.thermal.active.values():
            if alert.rule.severity is Severity.CRITICAL:
                self.error_flags |= error_flag_for_alert(alert.rule.alert_id)
        if self._fall_alert_us is not None:
            self.error_flags |= error_flag_for_alert(FALL_DETECTED)

    def inject_error(self, subsystem: pb.Subsystem, code: str, message: str) -> pb.EdgeEvent:
        """Queue an EdgeError event, as the edge reports a failing subsystem."""
        return self.events.error(subsystem, code, message)

    def pop_events(self) -> list[pb.EdgeEvent]:
        """The system events that became due since the last call, oldest first."""
        return self.events.pop()

    # ----------------------------------------------------------------- time
    def step(self, dt_s: float) -> None:
        """Advance the robot by `dt_s` sim seconds (in sub-steps of at most 20 ms).

        A trajectory session that times out within the step ends at its exact
        deadline: the step is split there, so the auto-DAMP is not late by up to
        a step (`SimRunner` steps at telemetry rate, on every command, and at
        a session's deadline).
        """
        if dt_s <= 0:
            return
        left = self.session_time_left
        if left is not None and 0 < left * self.config.time_scale < dt_s:
            until = left * self.config.time_scale
            self._advance(until)
            self._advance(dt_s - until)
        else:
            self._advance(dt_s)

    def _advance(self, dt_s: float) -> None:
        steps = max(1, math.ceil(dt_s / MAX_SUBSTEP_S - 1e-9))
        for _ in range(steps):
            self._substep(dt_s / steps)

    def _substep(self, h: float) -> None:
        self.sim_time += h
        restart_after = self.config.restart_after_s
        if restart_after is not None and not self.restarts and self.link_time >= restart_after:
            self.restart()
        body = self.body
        if self._mode is RobotMode.DAMP:
            body.limp(h, self._fall_direction)
        elif self._ramp_elapsed is not None:
            body.rise(h, self._ramp_progress(h))
        elif self._session is not None:
            body.drive(h, self._targets(), self._fall_direction)
        else:
            body.hold(h, self._targets(), self.walking_velocity)
        if self._mode is not RobotMode.DAMP:
            self._upright_s = self._upright_s + h if self._upright() else 0.0
        self.battery.step(h, body.current)
        self._on_new_alerts(self.thermal.step(h, body.current, self.fw_time_us))
        self._expire_session()
        self._update_fall()
        policy_running = self._mode is RobotMode.MOVE and self._session is None
        self.events.step(h, self.sim_time, self.link_time, policy_running)

    def _on_new_alerts(self, raised: list[ActiveAlert]) -> None:
        for alert in raised:
            if alert.rule.severity is Severity.CRITICAL:
                self.error_flags |= error_flag_for_alert(alert.rule.alert_id)
            if alert.rule.alert_id == MOTOR_OVERTEMP and self._mode is not RobotMode.DAMP:
                self.error_flags |= DAMP_LATCHED_FLAG
                self._enter_damp(f"motor {alert.source_id} over temperature", fault=True)

    def _update_fall(self) -> None:
        gravity_z = self.body.gravity()[2]
        if self._fall_alert_us is None:
            if self._collapse_is_fall and gravity_z > FALLEN_GRAVITY_Z:
                self._fall_alert_us = self.fw_time_us
                self.error_flags |= error_flag_for_alert(FALL_DETECTED)
        elif gravity_z < UPRIGHT_GRAVITY_Z:
            self._fall_alert_us = None
            self._collapse_is_fall = False

    # ------------------------------------------------------------ telemetry
    def make_telemetry(self) -> pb.EdgeTelemetry:
        """The next telemetry frame (advances the telemetry sequence)."""
        return self.telemetry.build()

    def make_state(self) -> io.RobotState:
        """The next RobotState frame (advances the state sequence; SDK protocol)."""
        return self.state.build()

    def telemetry_frame(self) -> bytes | None:
        """The next frame's bytes in the robot's protocol (EdgeTelemetry or RobotState).

        None when `drop_fraction` loses it on the way. A dropped frame still
        used its sequence number, as a frame lost on the link would: the client
        sees the gap.
        """
        if self.config.protocol is WireProtocol.SDK:
            payload = self.make_state().SerializeToString()
        else:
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
