"""Arming as a client sees it: whether the firmware would take MOVE now, from the state stream.

The firmware enters MOVE from STAND only once it is *armed*: STAND held
upright (projected gravity z below ARM_GRAVITY_Z, a tilt under about 30°)
for ARM_HOLD_S (facts §3). The robot does not report it, so `ArmingWatch`
follows it from the frames it is shown:

- in STAND, the hold runs while gravity z stays below the threshold; a frame
  at or above it, a frame without a gravity vector (or with NaN in it), or a
  gap between frames longer than ARM_MAX_GAP_S starts it again, since the
  robot may have tilted unseen. The first frame starts the hold: how long the
  robot stood before this client looked is unknown. Unlike the vendor SDK,
  which keeps a robot armed once seen so until its mode changes, a tilt past
  the threshold disarms here (as the simulator's firmware does);
- MOVE is armed by definition, and MOVE -> STAND keeps it armed (the vendor
  SDK's reading of the firmware: every mode change but that one disarms);
- DAMP and FAULT_DAMP are never armed; an unknown mode is unknown (None).

Pure: times are seconds on any monotonic clock the caller picks
(`TelemetryFrame.received_mono` for live frames).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import TelemetryFrame

ARM_GRAVITY_Z = -0.87
"""Projected gravity z below this counts as upright (the firmware's arming test)."""
ARM_HOLD_S = 0.5
"""How long STAND must be held upright before the firmware takes MOVE."""
ARM_MAX_GAP_S = 0.25
"""A longer gap between frames restarts the hold (half the 0.5 s staleness limit)."""


def gravity_z(gravity: Sequence[float]) -> float | None:
    """The z of a projected gravity vector; None unless it has three finite components."""
    if len(gravity) != 3 or not all(math.isfinite(g) for g in gravity):
        return None
    return float(gravity[2])


def is_upright(z: float | None) -> bool:
    """True when gravity z is below the arming threshold (False for None or NaN)."""
    return z is not None and z < ARM_GRAVITY_Z


class ArmingWatch:
    """Follows arming from successive frames (see the module docstring); `armed` is the answer."""

    def __init__(self) -> None:
        self._mode: RobotMode | None = None
        self._last_at: float | None = None
        self._upright_since: float | None = None
        self._armed: bool | None = None
        self.armed_at: float | None = None  # when it last became armed (None: not armed)

    @property
    def armed(self) -> bool | None:
        """True armed, False not (yet), None unknown (no frame, no gravity, an unknown mode)."""
        return self._armed

    def upright_for_s(self, now: float) -> float:
        """How long the current upright hold has lasted at `now` (0 when none runs)."""
        return 0.0 if self._upright_since is None else max(0.0, now - self._upright_since)

    def reset(self) -> None:
        """Forget everything seen (a firmware restart, a new link): the next frame starts over."""
        self._mode = None
        self._last_at = None
        self._upright_since = None
        self._set(None, 0.0)

    def observe_frame(self, frame: TelemetryFrame) -> bool | None:
        """`observe` one telemetry frame, at its monotonic receive time."""
        return self.observe(frame.received_mono, gravity_z(frame.message.imu_gravity), frame.mode)

    def observe(self, at_s: float, z: float | None, mode: RobotMode) -> bool | None:
        """Take one frame: its time (s), its gravity z (None: not reported) and mode; `armed`."""
        previous_mode, last_at = self._mode, self._last_at
        self._mode, self._last_at = mode, at_s
        if mode is not previous_mode:
            self._upright_since = None
        if mode is RobotMode.MOVE:
            self._set(True, at_s)
        elif mode is not RobotMode.STAND:
            self._upright_since = None
            self._set(None if mode is RobotMode.UNKNOWN else False, at_s)
        elif z is None or math.isnan(z):
            self._upright_since = None
            self._set(None, at_s)
        elif not is_upright(z):
            self._upright_since = None
            self._set(False, at_s)
        else:
            # A clock that went back counts as a gap too.
            gap = last_at is not None and not 0.0 <= at_s - last_at <= ARM_MAX_GAP_S
            if gap or self._upright_since is None:
                self._upright_since = at_s
            held = at_s - self._upright_since >= ARM_HOLD_S
            # Armed stays armed while upright and watched (MOVE -> STAND included).
            self._set(held or (self._armed is True and not gap), at_s)
        return self._armed

    def _set(self, armed: bool | None, at_s: float) -> None:
        if armed is not True:
            self.armed_at = None
        elif self._armed is not True:
            self.armed_at = at_s
        self._armed = armed
