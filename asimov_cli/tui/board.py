"""The dashboard's state: telemetry frames and edge events folded into what the panels show.

`Board` is pure Python over the model (no Textual, no Rich): the app feeds it
every frame and event and the panels read it at their own pace. Feeding is
cheap (a 200 Hz stream costs about what a 10 Hz one does): a frame is kept as
it came, and what the panels read from it (the joint arrays, the IMU angles,
the sorted alerts) is derived once per frame on first read. Everything it
holds is bounded.

Frames older than the newest one (reordered on the way, or duplicates) count
for the link (rate, sequence gaps, freshness) but do not roll the state back.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

from asimov_cli.model.active_alerts import ActiveAlert, AlertTracker
from asimov_cli.model.alerts import FaultSummary, describe_error_flags
from asimov_cli.model.joints import JOINT_COUNT
from asimov_cli.model.link_stats import RESTART_FW_DROP_US, RESTART_SEQUENCE_DROP, LinkStats
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import (
    LOST_AFTER_S,
    STALE_AFTER_S,
    EventFrame,
    LinkHealth,
    TelemetryFrame,
    link_health,
)
from asimov_cli.tui.camera_state import CameraState
from asimov_cli.tui.readings import (
    AppliedTiming,
    ClearedAlert,
    ControllerNote,
    DiagnosticsNote,
    ErrorNote,
    ImuReading,
    JointArrays,
    ModeCommandNote,
    RateMeter,
    TempHistory,
    roll_pitch_yaw_deg,
    subsystem_name,
    vector3,
)
from asimov_cli.tui.thresholds import TempThresholds

MAX_CLEARED_ALERTS = 32
"""Cleared alerts kept for fading out at most; an alert flapping at 200 Hz must not grow it."""

_UINT32 = 0xFFFFFFFF


@dataclass(frozen=True)
class TeleopView:
    """What the keyboard teleop is doing, as the app reports it for the teleop panel.

    enabled: False with --view-only. speed_scale: the fraction (0..1) of the
    soft limits `limits` (vx m/s, vy m/s, vyaw rad/s) a key drives at. held:
    the velocity being sent now, None when idle. release_mode: how a key's
    release is told ("key repeat" or "kitty release events"). last_sent: the
    last command, e.g. "zero seq 123". banner: a message to show, at
    banner_level "info", "warning" or "error".
    """

    enabled: bool = True
    speed_scale: float = 0.5
    limits: tuple[float, float, float] = (0.4, 0.4, 0.8)
    held: tuple[float, float, float] | None = None
    release_mode: str = "key repeat"
    last_sent: str = ""
    banner: str | None = None
    banner_level: str = "info"


class Board:
    """The dashboard's state, folded from TelemetryFrames and EventFrames.

    What the panels read (all read-only for them):

    - `version`: bumped on every change that alters what is shown;
      `frames` / `events`: how many were folded in.
    - `latest`: the newest frame; `joints` (JointArrays), `temp_history`
      (TempHistory, one ring per joint), `imu` (ImuReading), `fw_age_ms`,
      `applied_cmd` (AppliedTiming or None) derive from it.
    - `mode` (RobotMode, None before a frame), `fw_mode_number` (the raw
      number, for UNKNOWN), `mode_changed_mono` (None until a change is seen:
      the mode is then "since connect"), `mode_command` (ModeCommandNote).
    - `controller` (the active controller: the latest diagnostics' or
      ControllerEvent's, "" for none, None before either), `controller_event`.
    - `alerts` (active, critical first), `cleared_alerts(now)`, `faults`
      (the decoded error_flags, None before a frame).
    - `diagnostics` (DiagnosticsNote), `last_error` (ErrorNote).
    - `link` (LinkStats: lost/reordered/duplicates/restarts), `rate_hz(now)`,
      `health(now)`, `age_s(now)`.
    - `teleop` (TeleopView), set by the app.
    - `camera` (CameraState): the camera panel's newest frame, fed by the app's camera feed.
    """

    def __init__(
        self,
        thresholds: TempThresholds = TempThresholds(),  # noqa: B008 - frozen, so shareable
        *,
        history_s: float = 120.0,
        history_hz: float = 2.0,
        fade_s: float = 10.0,
        stale_after: float = STALE_AFTER_S,
        lost_after: float = LOST_AFTER_S,
    ) -> None:
        for name, value in (("history_s", history_s), ("history_hz", history_hz)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not (math.isfinite(fade_s) and fade_s >= 0):
            raise ValueError(f"fade_s must be zero or more seconds, got {fade_s!r}")
        self.thresholds = thresholds
        self.fade_s = fade_s
        self.stale_after = stale_after
        self.lost_after = lost_after
        self.version = 0
        self.frames = 0
        self.events = 0
        self.latest: TelemetryFrame | None = None
        self.last_received_mono: float | None = None
        self.temp_history = TempHistory(JOINT_COUNT, history_s, history_hz)
        self.mode: RobotMode | None = None
        self.fw_mode_number: int | None = None
        self.mode_changed_mono: float | None = None
        self.mode_command: ModeCommandNote | None = None
        self.controller: str | None = None
        self.controller_event: ControllerNote | None = None
        self.faults: FaultSummary | None = None
        self.diagnostics: DiagnosticsNote | None = None
        self.last_error: ErrorNote | None = None
        self.link = LinkStats(max_samples=256)
        self._rate = RateMeter()
        self._alerts = AlertTracker()
        self._cleared: deque[ClearedAlert] = deque(maxlen=MAX_CLEARED_ALERTS)
        self._teleop = TeleopView()
        self.camera = CameraState()
        self._wall_to_mono: float | None = None  # mono - wall seconds, from the last frame
        self._derived_for = -1
        self._joints = JointArrays(None, None, None, None)
        self._imu: ImuReading | None = None
        self._active: list[ActiveAlert] = []

    # ------------------------------------------------------------ feeding
    def add_telemetry(self, frame: TelemetryFrame) -> None:
        """Fold in one frame; called for every frame, so it does no more than it must."""
        self.version += 1
        self.frames += 1
        at = frame.received_mono
        if self.last_received_mono is None or at > self.last_received_mono:
            self.last_received_mono = at
        self._wall_to_mono = at - frame.received_us / 1e6
        self._rate.add(at)
        self.link.add(frame)
        if self._is_older(frame):
            return
        message = frame.message
        self.latest = frame
        if message.fw_mode != self.fw_mode_number:
            if self.fw_mode_number is not None:
                self.mode_changed_mono = at
            self.fw_mode_number = message.fw_mode
            self.mode = frame.mode
        for change in self._alerts.update(message):
            if change.kind == "cleared" and change.alert is not None:
                self._cleared.append(ClearedAlert(change.alert, at))
            elif change.kind == "raised" and change.alert is not None:
                self._forget_cleared(change.alert.key)
        if self.faults is None or message.error_flags != self.faults.value:
            self.faults = describe_error_flags(message.error_flags)
        if self.temp_history.due(at):
            temps = message.joint_temp
            self.temp_history.record(at, temps if len(temps) == JOINT_COUNT else None)

    def _is_older(self, frame: TelemetryFrame) -> bool:
        latest = self.latest
        if latest is None:
            return False
        back = (latest.sequence - frame.sequence) & _UINT32
        fw_went_back = (
            frame.message.fw_timestamp_us + RESTART_FW_DROP_US < latest.message.fw_timestamp_us
        )
        return back <= RESTART_SEQUENCE_DROP and not fw_went_back

    def _forget_cleared(self, key: tuple[int, int]) -> None:
        if any(item.alert.key == key for item in self._cleared):
            kept = [item for item in self._cleared if item.alert.key != key]
            self._cleared.clear()
            self._cleared.extend(kept)

    def add_event(self, event: EventFrame, at_mono: float | None = None) -> None:
        """Fold in one edge event: diagnostics, an error or a controller change.

        `at_mono` is when it arrived on the monotonic clock; by default it is
        mapped from the event's wall-clock receive time through the last
        frame's pair of clocks (or taken as now, before any frame).
        """
        self.version += 1
        self.events += 1
        at = at_mono if at_mono is not None else self._event_mono(event.received_us)
        message = event.message
        kind = event.kind
        if kind == "diagnostics":
            diagnostics = message.diagnostics
            self.diagnostics = DiagnosticsNote(diagnostics, message.sequence, event.received_us, at)
            self.controller = diagnostics.controller
        elif kind == "error":
            error = message.error
            self.last_error = ErrorNote(
                subsystem_name(error.subsystem), error.code, error.message, at
            )
        elif kind == "controller":
            change = message.controller
            self.controller_event = ControllerNote(
                change.previous, change.current, change.reason, at
            )
            self.controller = change.current

    def _event_mono(self, received_us: int) -> float:
        if self._wall_to_mono is None:
            return time.monotonic()
        return received_us / 1e6 + self._wall_to_mono

    def note_mode_command(self, mode: str, sequence: int, at_mono: float) -> None:
        """Remember the last mode command this client sent ("STAND" or "DAMP")."""
        self.mode_command = ModeCommandNote(mode, sequence, at_mono)
        self.version += 1

    @property
    def teleop(self) -> TeleopView:
        """What the keyboard teleop is doing (set by the app)."""
        return self._teleop

    @teleop.setter
    def teleop(self, view: TeleopView) -> None:
        if view != self._teleop:
            self._teleop = view
            self.version += 1

    # ------------------------------------------------------------ reading
    def health(self, now_mono: float) -> LinkHealth:
        """How fresh the telemetry is: WAITING, FRESH, STALE (> 0.5 s) or LOST (> 2 s)."""
        return link_health(self.last_received_mono, now_mono, self.stale_after, self.lost_after)

    def age_s(self, now_mono: float) -> float | None:
        """Seconds since the last frame arrived; None before the first."""
        if self.last_received_mono is None:
            return None
        return max(0.0, now_mono - self.last_received_mono)

    def rate_hz(self, now_mono: float) -> float | None:
        """Telemetry frames per second over the last 2 s (None before any frame)."""
        return self._rate.rate_hz(now_mono)

    @property
    def joints(self) -> JointArrays:
        """Position (rad), velocity (rad/s), current (A) and temperature (°C) per joint."""
        self._derive()
        return self._joints

    @property
    def imu(self) -> ImuReading | None:
        """Orientation, gravity and gyro of the latest frame; None before the first."""
        self._derive()
        return self._imu

    @property
    def alerts(self) -> list[ActiveAlert]:
        """The active alerts of the latest frame, critical first."""
        self._derive()
        return self._active

    def cleared_alerts(self, now_mono: float) -> list[ClearedAlert]:
        """Alerts cleared within the last `fade_s` seconds, newest first."""
        while self._cleared and now_mono - self._cleared[0].cleared_mono > self.fade_s:
            self._cleared.popleft()
        return list(reversed(self._cleared))

    @property
    def fw_age_ms(self) -> int | None:
        """How old the firmware data of the latest frame was when the edge sent it.

        None before a frame, and for the SDK protocol, whose RobotState has no such field.
        """
        if self.latest is None or self.latest.state is not None:
            return None
        return self.latest.message.fw_age_ms

    @property
    def applied_cmd(self) -> AppliedTiming | None:
        """The robot's timing of the last command it applied, when the latest frame has one."""
        if self.latest is None or not self.latest.message.HasField("applied_cmd"):
            return None
        applied = self.latest.message.applied_cmd
        return AppliedTiming(applied.seq, applied.recv_us, applied.proc_us, applied.age_us)

    def _derive(self) -> None:
        if self._derived_for == self.frames:
            return
        self._derived_for = self.frames
        if self.latest is None:
            return
        message = self.latest.message
        self._joints = JointArrays(
            pos=_joint_array(message.joint_pos),
            vel=_joint_array(message.joint_vel),
            current=_joint_array(message.joint_current),
            temp=_joint_array(message.joint_temp),
        )
        quat = tuple(message.imu_quat)
        self._imu = ImuReading(
            roll_pitch_yaw_deg=roll_pitch_yaw_deg(quat),
            quat=quat,
            gravity=vector3(message.imu_gravity),
            gyro=vector3(message.imu_gyro),
        )
        self._active = list(self._alerts.alerts.values())


def _joint_array(values: Iterable[float]) -> tuple[float, ...] | None:
    array = tuple(values)
    return array if len(array) == JOINT_COUNT else None
