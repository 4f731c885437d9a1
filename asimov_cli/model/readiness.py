"""Is the robot ready? The problems one state frame shows, and the verdict they add up to.

Each `Problem` has a stable `code` (what a script branches on, the vendor
CLI's codes where it has one), a message for people, and `blocking`. Only
"no live state" blocks, as in the vendor SDK:

    code            blocking  when
    not_connected   yes       the session could not be made, or its link was lost
    no_state        yes       no state frame has arrived
    stale_state     yes       the latest frame is older than STALE_AFTER_S (0.5 s)
    faulted         no        FAULT_DAMP, a sticky error_flags bit or a critical alert
    alerts          no        the firmware reports active alerts (named)
    not_armed       no        STAND not yet held upright for 0.5 s (a velocity is ignored)
    battery_low     no        the battery reports under BATTERY_LOW_PERCENT
    hot_joint       no        the hottest motor is at or over the warning temperature
    version_skew    no        an SDK robot reports another protocol version

The verdict: FAULTED when the robot is faulted, else NOT READY when a
problem blocks, else READY (exit codes 0, 3, 5). FAULTED wins over NOT READY
when both apply (a faulted frame that has since gone stale): a latched fault
stays until the firmware restarts, so it is still true, and it is the one a
person must act on first; `ready` (no blocking problem) still says whether
the state is live. Pure: the caller gives the frame, its age and arming.
Messages and names keep the robot's text as it came (JSON escapes it
exactly); a view for a terminal escapes it (asimov_cli.model.text).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from asimov_cli.model.active_alerts import active_alerts
from asimov_cli.model.alerts import describe_error_flags
from asimov_cli.model.arming import ARM_GRAVITY_Z, ARM_HOLD_S, gravity_z, is_upright
from asimov_cli.model.joints import JOINT_NAMES
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import STALE_AFTER_S, TelemetryFrame
from asimov_cli.model.temperature import PLAUSIBLE_MAX_C, PLAUSIBLE_MIN_C, TempLevel, TempThresholds
from asimov_cli.wire import robot_io

BATTERY_LOW_PERCENT = 20.0
"""A battery under this state of charge is reported (the vendor names no threshold)."""

BLOCKING_CODES = frozenset({"not_connected", "no_state", "stale_state"})


class Verdict(StrEnum):
    """The one-word answer of `asimov status`."""

    READY = "READY"
    NOT_READY = "NOT READY"
    FAULTED = "FAULTED"

    @property
    def exit_code(self) -> int:
        """0 READY, 3 NOT READY, 5 FAULTED."""
        return {Verdict.READY: 0, Verdict.NOT_READY: 3, Verdict.FAULTED: 5}[self]


@dataclass(frozen=True)
class Problem:
    """One fact about the robot's readiness (see the module docstring for the codes)."""

    code: str
    message: str
    blocking: bool

    def as_dict(self) -> dict[str, object]:
        """The JSON shape: {code, message, blocking}."""
        return {"code": self.code, "message": self.message, "blocking": self.blocking}


def verdict_of(problems: list[Problem]) -> Verdict:
    """FAULTED, else NOT READY when one blocks, else READY."""
    if any(p.code == "faulted" for p in problems):
        return Verdict.FAULTED
    if any(p.blocking for p in problems):
        return Verdict.NOT_READY
    return Verdict.READY


def fault_names(frame: TelemetryFrame) -> list[str]:
    """Why the firmware latched DAMP: the critical alerts now, then each fault in error_flags."""
    names = [a.name for a in active_alerts(frame.message) if a.critical]
    names += describe_error_flags(frame.message.error_flags).faults
    return list(dict.fromkeys(names))


def is_faulted(frame: TelemetryFrame) -> bool:
    """FAULT_DAMP, any sticky error_flags bit, or a critical alert (the vendor SDK's rule)."""
    message = frame.message
    return (
        frame.mode is RobotMode.FAULT_DAMP
        or message.error_flags != 0
        or any(a.critical for a in active_alerts(message))
    )


def alert_names(frame: TelemetryFrame) -> list[str]:
    """The names of the frame's active alerts, critical first, each once."""
    return list(dict.fromkeys(a.name for a in active_alerts(frame.message)))


def battery_percent(frame: TelemetryFrame) -> float | None:
    """The battery's state of charge (SDK protocol); None when not reported."""
    battery = robot_io.battery_of(frame.state) if frame.state is not None else None
    return None if battery is None else round(float(battery.soc_percent), 1)


def hottest_joint(frame: TelemetryFrame) -> tuple[str, float] | None:
    """The hottest motor with a plausible reading and its °C; None when none reports one."""
    readings = [
        (temp, index)
        for index, temp in enumerate(frame.joint_temp_c)
        if math.isfinite(temp) and PLAUSIBLE_MIN_C <= temp <= PLAUSIBLE_MAX_C
    ]
    if not readings:
        return None
    temp, index = max(readings)
    name = JOINT_NAMES[index] if index < len(JOINT_NAMES) else f"motor {index}"
    return name, round(temp, 1)


def not_connected(why: str) -> Problem:
    """The blocking problem of a session that could not be made or was lost."""
    return Problem("not_connected", why, True)


def assess(
    frame: TelemetryFrame | None,
    *,
    age_s: float | None,
    armed: bool | None,
    thresholds: TempThresholds,
    allow_version_skew: bool = False,
) -> list[Problem]:
    """The problems `frame` (the latest, `age_s` old) shows; blocking first, then in table order."""
    if frame is None:
        return [Problem("no_state", "the robot has not reported state", True)]
    problems: list[Problem] = []
    add = problems.append
    if age_s is not None and age_s > STALE_AFTER_S:
        add(
            Problem(
                "stale_state",
                f"the latest state is {age_s:.1f} s old (limit {STALE_AFTER_S:g} s)",
                True,
            )
        )
    if is_faulted(frame):
        names = ", ".join(fault_names(frame)) or (
            "robot mode FAULT_DAMP"
            if frame.mode is RobotMode.FAULT_DAMP
            else f"error_flags={frame.message.error_flags:#x}"
        )
        add(
            Problem(
                "faulted",
                f"the firmware latched DAMP ({names}); it stays so until the firmware restarts",
                False,
            )
        )
    if alerts := alert_names(frame):
        add(Problem("alerts", f"the firmware reports {', '.join(alerts)}", False))
    if frame.mode is RobotMode.STAND and armed is False:
        add(_not_armed(frame))
    percent = battery_percent(frame)
    if percent is not None and percent < BATTERY_LOW_PERCENT:
        add(
            Problem(
                "battery_low",
                f"the battery is at {percent:.0f} % (under {BATTERY_LOW_PERCENT:.0f} %)",
                False,
            )
        )
    if (hot := _hot_joint(frame, thresholds)) is not None:
        add(hot)
    if (skew := _version_skew(frame, allow_version_skew)) is not None:
        add(skew)
    return sorted(problems, key=lambda p: not p.blocking)


_LEVEL_WORDS = {
    TempLevel.WARM: "at or over the warning level {t.warn_c:g} °C",
    TempLevel.HOT: "at or over {t.clear_c:g} °C, the overtemperature clear point",
    TempLevel.TRIP: "at or over the {t.trip_c:g} °C overtemperature trip",
}


def _not_armed(frame: TelemetryFrame) -> Problem:
    z = gravity_z(frame.message.imu_gravity)
    if z is not None and not is_upright(z):
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, -z))))
        why = f"the robot is tilted {tilt:.0f}° (gravity z {z:+.2f})"
    else:
        why = f"STAND has not been seen held upright for {ARM_HOLD_S:g} s yet"
    return Problem(
        "not_armed",
        f"{why}; the firmware takes MOVE once STAND is held with gravity z below "
        f"{ARM_GRAVITY_Z:g} for {ARM_HOLD_S:g} s, and a velocity before then leaves it in STAND",
        False,
    )


def _hot_joint(frame: TelemetryFrame, thresholds: TempThresholds) -> Problem | None:
    hottest = hottest_joint(frame)
    if hottest is None:
        return None
    name, temp = hottest
    level = thresholds.level(temp)
    words = _LEVEL_WORDS.get(level)
    if words is None:
        return None
    return Problem("hot_joint", f"{name} is at {temp:.0f} °C, {words.format(t=thresholds)}", False)


def _version_skew(frame: TelemetryFrame, allowed: bool) -> Problem | None:
    state = frame.state
    if state is None or state.protocol_version == robot_io.PROTOCOL_VERSION:
        return None
    then = (
        "commands go anyway (--allow-version-skew)"
        if allowed
        else "it can be watched but not commanded (--allow-version-skew sends anyway)"
    )
    return Problem(
        "version_skew",
        f"the robot reports protocol_version {state.protocol_version}, this asimov speaks "
        f"{robot_io.PROTOCOL_VERSION}: {then}",
        False,
    )
