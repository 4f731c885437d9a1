"""Building the simulated robot's EdgeTelemetry frames.

Clocks: `timestamp_us` is the edge's wall clock (the injectable `clock_us`);
`fw_timestamp_us` is the firmware clock, which counts from its own boot
(`FW_BOOT_US` before the simulation started) in sim time. `fw_age_ms` is a
few ms of forwarding delay plus `stale_fw_ms`, and `fw_timestamp_us` is the
firmware time of the sample, so it lags by the same amount.

`alert_count` is the number of active alerts (the field is not described by
the spec). `applied_cmd` times the last command that took effect; ignored
commands (e.g. a velocity in DAMP) do not replace it.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import Protocol

from asimov_cli.model.modes import RobotMode
from asimov_cli.sim.body import Body
from asimov_cli.sim.config import SimConfig
from asimov_cli.sim.thermal import Thermal
from asimov_cli.wire import edge_cloud_pb2 as pb

# By name: FirmwareMode numbers differ from the command enum's (see model.modes).
_FW_MODE: dict[RobotMode, pb.FirmwareMode] = {
    RobotMode.DAMP: pb.FW_MODE_DAMP,
    RobotMode.STAND: pb.FW_MODE_STAND,
    RobotMode.MOVE: pb.FW_MODE_MOVE,
}

FW_BOOT_US = 42_000_000
RESTART_BOOT_US = 1_500_000
"""The firmware clock just after a restart: a reboot takes about this long."""
UINT32_MAX = 0xFFFFFFFF
VIDEO_FRAME_US = 33_333
AUDIO_FRAME_US = 20_000


class TelemetrySource(Protocol):
    """What a TelemetryBuilder reads of the robot (`SimRobot` is one, never imported here)."""

    @property
    def config(self) -> SimConfig: ...
    @property
    def clock_us(self) -> Callable[[], int]: ...
    @property
    def body(self) -> Body: ...
    @property
    def thermal(self) -> Thermal: ...
    @property
    def mode(self) -> RobotMode: ...
    @property
    def fw_time_us(self) -> int: ...
    @property
    def error_flags(self) -> int: ...
    def fall_alert(self) -> pb.FirmwareAlert | None: ...


class TelemetryBuilder:
    """Turns the robot's state into wire frames with seeded sensor noise."""

    def __init__(self, robot: TelemetrySource, rng: random.Random) -> None:
        self._robot = robot
        self._rng = rng
        self.sequence = 0
        self.fw_origin_us = FW_BOOT_US
        self._applied: tuple[int, int, int] | None = None

    def restart(self, sim_us: int) -> None:
        """The firmware rebooted `sim_us` into the simulation: its clock and sequence start over."""
        self.sequence = 0
        self.fw_origin_us = RESTART_BOOT_US - sim_us
        self._applied = None

    def command_applied(self, sequence: int, received_us: int) -> None:
        """Remember the timing of a command that took effect."""
        processing_us = self._rng.randint(80, 400)
        self._applied = (sequence, received_us, processing_us)

    def build(self) -> pb.EdgeTelemetry:
        """The next frame: sequence + 1, the state now, seeded noise on every sensor."""
        robot, rng = self._robot, self._rng
        self.sequence = (self.sequence + 1) & UINT32_MAX
        now_us = robot.clock_us()
        body = robot.body
        age_ms = rng.randint(1, 3) + robot.config.stale_fw_ms
        alerts = robot.thermal.wire_alerts()
        fall = robot.fall_alert()
        if fall is not None:
            alerts.insert(0, fall)
        frame = pb.EdgeTelemetry(
            timestamp_us=now_us,
            fw_timestamp_us=max(0, robot.fw_time_us - age_ms * 1000),
            sequence=self.sequence,
            fw_mode=_FW_MODE[robot.mode],
            joint_pos=[p + rng.gauss(0.0, 2e-4) for p in body.pos],
            joint_vel=[v + rng.gauss(0.0, 5e-3) for v in body.vel],
            joint_current=[max(0.0, a + rng.gauss(0.0, 0.02)) for a in body.current],
            joint_temp=[t + rng.gauss(0.0, 0.05) for t in robot.thermal.temps],
            imu_quat=list(body.quaternion()),
            imu_gyro=[w + rng.gauss(0.0, 2e-3) for w in body.gyro()],
            imu_gravity=[g + rng.gauss(0.0, 1e-3) for g in body.gravity()],
            error_flags=robot.error_flags,
            alert_count=len(alerts),
            active_alerts=alerts,
            fw_age_ms=age_ms,
        )
        if robot.config.camera_active:
            frame.last_video_timestamp_us = max(0, now_us - rng.randint(0, VIDEO_FRAME_US))
        if robot.config.mic_active:
            frame.last_audio_timestamp_us = max(0, now_us - rng.randint(0, AUDIO_FRAME_US))
        if self._applied is not None:
            sequence, received_us, processing_us = self._applied
            frame.applied_cmd.CopyFrom(
                pb.AppliedCommandTiming(
                    seq=sequence,
                    recv_us=received_us,
                    proc_us=processing_us,
                    age_us=min(UINT32_MAX, max(0, now_us - received_us)),
                )
            )
        return frame
