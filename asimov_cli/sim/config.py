"""The simulated robot's knobs and the constants its models share.

Two clocks run in the simulator. *Sim time* drives physics: the STAND ramp,
the arming hold, gait, heating, diagnostics and periodic errors. *Link time*
(sim time divided by `time_scale`, i.e. real seconds under `SimRunner`) drives
what is about the client's sending rate: the velocity watchdog, the
trajectory session timeout (`trajectory_timeout_s`, 200 ms) and the controller timeout, because a
client re-sends at 10 Hz (streams at 50 Hz) of real time however fast the
physics runs. With `time_scale=1` the two are the same.
"""

from __future__ import annotations

from dataclasses import dataclass

from asimov_cli.media.stamp import band_height
from asimov_cli.model.joints import JOINT_COUNT
from asimov_cli.model.modes import RobotMode
from asimov_cli.wire.protocols import WireProtocol

STAND_RAMP_S = 2.0
"""Sim seconds the STAND ramp takes from the current pose to the stand pose (facts §3)."""

ARM_HOLD_S = 0.5
"""Sim seconds the body must stay upright in STAND before it is armed (facts §3)."""

UPRIGHT_GRAVITY_Z = -0.87
"""Projected gravity z below this counts as upright (facts §3)."""

FALLEN_GRAVITY_Z = -0.5
"""Projected gravity z above this, after a collapse from MOVE, is a detected fall."""

OVERTEMP_TRIP_C = 80.0
OVERTEMP_CLEAR_C = 70.0
TEMP_HIGH_TRIP_C = 60.0
TEMP_HIGH_CLEAR_C = 55.0

CAN_BUS_MOTORS = (7, 6, 6, 6)
"""Motors on each of the four CAN buses (25 in all)."""

UINT32_MAX = 0xFFFFFFFF
UINT64_MAX = 0xFFFFFFFFFFFFFFFF

ROBOT_MODEL = "asimov_1"
"""The `robot_model` the simulated robot reports unless told: the one the vendor SDK supports."""

ROBOT_OS_VERSION = "0.2.3"
"""The `robot_os_version` it reports unless told: the vendor SDK supports 0.2.x from 0.2.3 on."""

MAX_CAMERA_FPS = 60.0
MIN_CAMERA_WIDTH, MAX_CAMERA_WIDTH = 192, 1920  # 192: the time stamp's blocks stay 8 px
MIN_CAMERA_HEIGHT, MAX_CAMERA_HEIGHT = 48, 1080
MIN_MIC_RATE, MAX_MIC_RATE = 8000, 48000

CONTROL_LOOP_HZ = 500.0
POLICY_HZ = 50.0


@dataclass
class SimConfig:
    """How the simulated robot behaves: its seed, speed, start state and fault knobs.

    seed: makes every random choice (sensor noise, drops, fall direction) repeatable.
    time_scale: sim seconds per real second under `SimRunner` (50 heats a motor fast).
    start_mode / armed: the in-process robot starts standing and armed, so a
        velocity moves it at once; `armed=False` starts the arming hold from zero.
    telemetry_hz: frames per real second published by `SimRunner`.
    drop_fraction: share of telemetry frames lost on the way (seeded).
    corrupt_fraction: share of telemetry frames sent truncated (undecodable; seeded).
    stale_fw_ms: firmware data is this much older when forwarded (`fw_age_ms` and a
        lagging `fw_timestamp_us`).
    stop_telemetry_after_s: `SimRunner` stops publishing telemetry after this many
        real seconds (link-lost tests); events keep flowing.
    controller_timeout_s: link seconds without a command before the controller
        times out (a ControllerEvent with reason "timeout").
    error_every_s: sim seconds between periodic EdgeError events (None: never).
    ambient_c: temperature the motors cool toward.
    velocity_timeout_s: link seconds without a velocity in MOVE before the robot
        stops walking (see `SimRobot`; 2 s on the UDP lane).
    trajectory_timeout_s: link seconds without a trajectory packet before a
        trajectory session auto-DAMPs (200 ms, the cloud docs'; 2 s on the UDP lane).
    diagnostics_every_s: sim seconds between EdgeDiagnostics events.
    camera_active / mic_active: reported in diagnostics; they also decide whether
        telemetry carries recent media timestamps.
    hot_joint / hot_joint_c: motor `hot_joint` (0-24, firmware order) starts at
        `hot_joint_c` °C instead of near ambient, then follows the thermal model.
        At 80 °C or more it raises MOTOR_OVERTEMP (which forces DAMP, latched);
        from 60 °C the MOTOR_TEMP_HIGH warning. For alert tests and demos.
    protocol: which protocol the robot speaks: "cloud" (CloudCommand, EdgeTelemetry
        on `telemetry`, EdgeEvents) or "sdk" (RobotCommand, RobotState on `state`,
        no events; see `sim.sdk_wire`).
    commands_track (sdk): the robot takes streamed setpoints on the lossy
        `commands` data track and says so with the attribute asimov.commands_track="1".
    protocol_version (sdk): the version RobotState reports (commands must still
        carry 1); another value is for version-skew tests.
    firmware_epoch (sdk): the firmware_epoch_id of the first boot (None: derived
        from the seed; never 0).
    lean_deg: standing (STAND, MOVE), the body leans this many degrees, as if propped
        on a stand; from 30° on (projected gravity z at or above -0.87) it is never
        armed, so a velocity leaves it in STAND (for arming tests).
    robot_model / robot_os_version (sdk): what the robot answers to edge.getSystemInfo
        (and `asimov sim --udp`'s /api/version), for version-gate tests.
    camera_fps / camera_width / camera_height: the camera the robot publishes on a
        link with media (track `camera`): a test picture of its state (`sim.camera`),
        320x240 at 10 fps; `camera_fps=0`: no camera.
    mic_tone_hz / mic_sample_rate: the microphone it publishes (track `microphone`,
        mono): a quiet tone (-30 dBFS) of 440 Hz at 16 kHz; 0 for either: no microphone.
    restart_after_s: the firmware restarts once, this many real seconds in: a new
        epoch, state and telemetry sequences from 1, the firmware clock from near
        0, DAMP (robot-restarted tests).
    """

    seed: int = 0
    time_scale: float = 1.0
    start_mode: RobotMode = RobotMode.STAND
    armed: bool = True
    telemetry_hz: float = 10.0
    drop_fraction: float = 0.0
    corrupt_fraction: float = 0.0
    stale_fw_ms: int = 0
    stop_telemetry_after_s: float | None = None
    controller_timeout_s: float = 5.0
    error_every_s: float | None = None
    ambient_c: float = 30.0
    velocity_timeout_s: float = 0.5
    trajectory_timeout_s: float = 0.2
    diagnostics_every_s: float = 1.0
    camera_active: bool = True
    mic_active: bool = True
    hot_joint: int | None = None
    hot_joint_c: float = 85.0
    protocol: WireProtocol = WireProtocol.CLOUD
    commands_track: bool = True
    protocol_version: int = 1
    firmware_epoch: int | None = None
    restart_after_s: float | None = None
    lean_deg: float = 0.0
    robot_model: str = ROBOT_MODEL
    robot_os_version: str = ROBOT_OS_VERSION
    camera_fps: float = 10.0
    camera_width: int = 320
    camera_height: int = 240
    mic_tone_hz: float = 440.0
    mic_sample_rate: int = 16000

    def __post_init__(self) -> None:
        _within("time_scale", self.time_scale, 1e-3, 1e3)
        _within("telemetry_hz", self.telemetry_hz, 0.1, 1000.0)
        _within("controller_timeout_s", self.controller_timeout_s, 0.01, 1e6)
        _within("velocity_timeout_s", self.velocity_timeout_s, 0.01, 1e6)
        _within("trajectory_timeout_s", self.trajectory_timeout_s, 0.01, 1e6)
        _within("diagnostics_every_s", self.diagnostics_every_s, 0.01, 1e6)
        _within("ambient_c", self.ambient_c, -40.0, 60.0)
        _within("lean_deg", self.lean_deg, 0.0, 60.0)
        if self.error_every_s is not None:
            _within("error_every_s", self.error_every_s, 0.01, 1e6)
        if self.stop_telemetry_after_s is not None:
            _within("stop_telemetry_after_s", self.stop_telemetry_after_s, 0.0, 1e6)
        if not 0.0 <= self.drop_fraction <= 1.0:
            raise ValueError(f"drop_fraction must be within 0..1, got {self.drop_fraction}")
        if not 0.0 <= self.corrupt_fraction <= 1.0:
            raise ValueError(f"corrupt_fraction must be within 0..1, got {self.corrupt_fraction}")
        if not 0 <= self.stale_fw_ms <= 3_600_000:
            raise ValueError(f"stale_fw_ms must be within 0..3600000, got {self.stale_fw_ms}")
        if self.hot_joint is not None and (
            isinstance(self.hot_joint, bool)
            or not isinstance(self.hot_joint, int)
            or not 0 <= self.hot_joint < JOINT_COUNT
        ):
            raise ValueError(
                f"hot_joint must be a motor index 0..{JOINT_COUNT - 1}, got {self.hot_joint!r}"
            )
        _within("hot_joint_c", self.hot_joint_c, -40.0, 150.0)
        self.start_mode = RobotMode(self.start_mode)  # accepts "DAMP" as well as the enum
        if self.start_mode not in (RobotMode.DAMP, RobotMode.STAND, RobotMode.MOVE):
            raise ValueError("start_mode must be DAMP, STAND or MOVE")
        self.protocol = WireProtocol(self.protocol)  # accepts "sdk" as well as the enum
        if not 0 <= self.protocol_version <= UINT32_MAX:
            raise ValueError(f"protocol_version must be within 0..{UINT32_MAX}")
        if self.firmware_epoch is not None and not 0 < self.firmware_epoch <= UINT64_MAX:
            raise ValueError(
                f"firmware_epoch must be within 1..{UINT64_MAX}, got {self.firmware_epoch}"
            )
        if self.restart_after_s is not None:
            _within("restart_after_s", self.restart_after_s, 0.0, 1e6)
        self._check_media()
        for name in ("robot_model", "robot_os_version"):
            text = getattr(self, name)
            if not isinstance(text, str) or len(text) > 256 or not text.isprintable():
                raise ValueError(f"{name} must be printable text of at most 256 characters")

    def _check_media(self) -> None:
        _within("camera_fps", self.camera_fps, 0.0, MAX_CAMERA_FPS)
        _within("camera_width", self.camera_width, MIN_CAMERA_WIDTH, MAX_CAMERA_WIDTH)
        _within("camera_height", self.camera_height, MIN_CAMERA_HEIGHT, MAX_CAMERA_HEIGHT)
        if band_height(self.camera_width) > self.camera_height // 2:
            raise ValueError(
                f"a {self.camera_width}x{self.camera_height} camera is too flat for its time "
                f"stamp: camera_height must be at least {2 * band_height(self.camera_width)}"
            )
        if self.mic_sample_rate != 0:
            _within("mic_sample_rate", self.mic_sample_rate, MIN_MIC_RATE, MAX_MIC_RATE)
        if self.mic_tone_hz != 0:
            _within("mic_tone_hz", self.mic_tone_hz, 20.0, 20000.0)
            if self.mic_sample_rate and self.mic_tone_hz >= self.mic_sample_rate / 2:
                raise ValueError(
                    f"mic_tone_hz must be below half of mic_sample_rate ({self.mic_sample_rate})"
                )


def _within(name: str, value: float, low: float, high: float) -> None:
    # `not low <= value` also refuses NaN.
    if not low <= value <= high:
        raise ValueError(f"{name} must be within {low:g}..{high:g}, got {value}")
