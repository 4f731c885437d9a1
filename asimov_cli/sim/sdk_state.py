"""Building the simulated robot's RobotState frames (SDK protocol).

Each frame carries the same simulated state, with the same seeded sensor
noise, as the EdgeTelemetry frame the cloud protocol would send at that
instant (it is built from one): joints in motor space, `base_quat` (w, x, y,
z) from `imu_quat`, `base_ang_vel`, `projected_gravity`, `error_flags` and
the active alerts. Beyond that:

- `sequence` counts frames from 1 per boot and skips 0 on wrap;
- `timestamp_us` is the firmware clock (µs since the firmware booted);
- `current_mode` is FAULT_DAMP while the latched over-temperature fault
  holds the robot in DAMP;
- `last_cmd_sequence` is the sequence of the last command the robot applied
  (0 before any in this boot; the maker does not publish its meaning);
- `protocol_version` is the config's (1 unless a skew test asks otherwise)
  and `firmware_epoch_id` the boot's epoch: the config's `firmware_epoch`, or
  one drawn from the seed; a restart draws a new one;
- `battery` from `sim.battery`; `onnx_metrics` and `can_health` are the edge
  diagnostics' counters (`EdgeEvents.health`); `policy_timing` is the 50 Hz
  policy loop, late by about the network's worst inference of the window.
"""

from __future__ import annotations

import random
from typing import Protocol

from asimov_cli.model.modes import RobotMode
from asimov_cli.sim.battery import Battery
from asimov_cli.sim.config import POLICY_HZ, UINT32_MAX, UINT64_MAX, SimConfig
from asimov_cli.sim.events import EdgeEvents
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io
from asimov_cli.wire import robot_io_pb2 as io

_CONTROL_MODE: dict[RobotMode, io.ControlMode] = {
    RobotMode.DAMP: io.CONTROL_MODE_DAMP,
    RobotMode.STAND: io.CONTROL_MODE_STAND,
    RobotMode.MOVE: io.CONTROL_MODE_MOVE,
    RobotMode.FAULT_DAMP: io.CONTROL_MODE_FAULT_DAMP,
}

POLICY_PERIOD_US = round(1e6 / POLICY_HZ)


class StateSource(Protocol):
    """What a StateBuilder reads of the robot (`SimRobot` is one, never imported here)."""

    @property
    def config(self) -> SimConfig: ...
    @property
    def events(self) -> EdgeEvents: ...
    @property
    def battery(self) -> Battery: ...
    @property
    def reported_mode(self) -> RobotMode: ...
    @property
    def fw_time_us(self) -> int: ...
    def make_telemetry(self) -> pb.EdgeTelemetry: ...


class StateBuilder:
    """Turns the robot's state into RobotState frames; keeps the boot's epoch and sequences."""

    def __init__(self, robot: StateSource, rng: random.Random, epoch_rng: random.Random) -> None:
        self._robot = robot
        self._rng = rng
        self._epoch_rng = epoch_rng
        configured = robot.config.firmware_epoch
        self.firmware_epoch_id = configured if configured is not None else self._new_epoch()
        self.sequence = 0
        self.last_cmd_sequence = 0

    def _new_epoch(self, old: int = 0) -> int:
        while True:
            epoch = self._epoch_rng.getrandbits(64) & UINT64_MAX
            if epoch not in (0, old):
                return epoch

    def command_applied(self, sequence: int) -> None:
        """Remember the last command that took effect."""
        self.last_cmd_sequence = sequence

    def restart(self) -> None:
        """A new boot: a new epoch, frames from sequence 1, no command applied yet."""
        self.firmware_epoch_id = self._new_epoch(self.firmware_epoch_id)
        self.sequence = 0
        self.last_cmd_sequence = 0

    def build(self) -> io.RobotState:
        """The next frame: sequence + 1 (never 0), the state now."""
        robot = self._robot
        self.sequence = (self.sequence + 1) & UINT32_MAX or 1
        telemetry = robot.make_telemetry()
        health = robot.events.health()
        battery = robot.battery
        late_us = round(health.onnx_max_ms * 1000 * 0.1)
        state = io.RobotState(
            timestamp_us=robot.fw_time_us,
            sequence=self.sequence,
            current_mode=_CONTROL_MODE[robot.reported_mode],
            joint_pos=telemetry.joint_pos,
            joint_vel=telemetry.joint_vel,
            joint_current=telemetry.joint_current,
            joint_temp=telemetry.joint_temp,
            base_ang_vel=telemetry.imu_gyro,
            projected_gravity=telemetry.imu_gravity,
            base_quat=telemetry.imu_quat,
            error_flags=telemetry.error_flags,
            last_cmd_sequence=self.last_cmd_sequence,
            policy_timing=io.ThreadMetrics(
                avg_cycle_us=POLICY_PERIOD_US + self._rng.randint(0, 20),
                max_cycle_us=POLICY_PERIOD_US + late_us,
                jitter_us=late_us,
            ),
            onnx_metrics=io.OnnxMetrics(
                avg_inference_ms=health.onnx_avg_ms,
                max_inference_ms=health.onnx_max_ms,
                inference_count=health.onnx_count,
            ),
            can_health=[
                io.CanMetrics(
                    frames_sent=bus.frames_sent,
                    frames_received=bus.frames_received,
                    errors=bus.errors,
                    bus_offs=bus.bus_offs,
                )
                for bus in health.can
            ],
            protocol_version=robot.config.protocol_version,
            battery=io.BatteryState(
                voltage_v=battery.voltage_v,
                current_a=battery.current_a,
                soc_percent=battery.soc_percent,
                max_cell_temp_c=battery.max_cell_temp_c,
                protection_flags=battery.protection_flags,
            ),
            firmware_epoch_id=self.firmware_epoch_id,
        )
        robot_io.copy_alerts(telemetry.active_alerts, state.active_alerts)
        return state
