"""The alerts a telemetry frame reports as active, and what changed between frames.

`active_alerts(message)` describes each FirmwareAlert of one frame (catalog
name, the severity to act on, the joint, how long it has been active) in the
order an operator reads them: critical first. `AlertTracker` compares
consecutive frames and reports alerts raised and cleared, and changes of the
sticky `error_flags` word.

How long an alert has been active is measured on the firmware clock:
`fw_timestamp_us - first_set_us` of the frame. A `first_set_us` of 0 (unset,
in proto3) or later than the frame's own firmware time is *unknown* (None).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from asimov_cli.model.alerts import (
    FaultSummary,
    Severity,
    alert_joint,
    catalog_severity,
    describe_alert,
    describe_error_flags,
    severity_name,
    severity_of,
)
from asimov_cli.wire import edge_cloud_pb2 as pb

RESTART_SEQUENCE_DROP = 1000
"""A telemetry sequence that falls back by more than this is a restarted robot (the SDK's rule)."""


@dataclass(frozen=True)
class ActiveAlert:
    """One active FirmwareAlert, described through the maker's catalog."""

    id: int
    name: str
    description: str
    severity: int  # as the robot sent it
    level: Severity  # what to act on: `severity` when the catalog knows it, else the id's class
    source_id: int
    joint: str | None  # the joint, for motor alerts
    value: int
    threshold: int
    first_set_us: int
    active_us: int | None  # None when unknown

    @property
    def key(self) -> tuple[int, int]:
        """What identifies one alert across frames: its id and source."""
        return (self.id, self.source_id)

    @property
    def critical(self) -> bool:
        """True when this alert is to be treated as critical."""
        return self.level is Severity.CRITICAL

    @property
    def source(self) -> str:
        """The joint name, or `src <n>`."""
        return self.joint or f"src {self.source_id}"

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready dict: the wire's fields plus what the catalog says about them."""
        return {
            "id": self.id,
            "name": self.name,
            "severity": self.severity,
            "severity_name": severity_name(self.severity),
            "catalog_severity": catalog_severity(self.id).name,
            "critical": self.critical,
            "source_id": self.source_id,
            "joint": self.joint,
            "value": self.value,
            "threshold": self.threshold,
            "first_set_us": self.first_set_us,
            "active_us": self.active_us,
            "description": self.description,
        }


def active_for_us(fw_now_us: int, first_set_us: int) -> int | None:
    """How long an alert set at `first_set_us` has been active at `fw_now_us`; None if unknown."""
    if first_set_us <= 0 or first_set_us > fw_now_us:
        return None
    return fw_now_us - first_set_us


def describe_active(alert: pb.FirmwareAlert, fw_now_us: int) -> ActiveAlert:
    """One wire alert, described, as of the firmware time `fw_now_us`."""
    info = describe_alert(alert.id)
    return ActiveAlert(
        id=alert.id,
        name=info.name,
        description=info.description,
        severity=alert.severity,
        level=severity_of(alert.severity, alert.id),
        source_id=alert.source_id,
        joint=alert_joint(alert.id, alert.source_id),
        value=alert.value,
        threshold=alert.threshold,
        first_set_us=alert.first_set_us,
        active_us=active_for_us(fw_now_us, alert.first_set_us),
    )


def active_alerts(message: pb.EdgeTelemetry) -> list[ActiveAlert]:
    """The frame's alerts, critical first, then warnings, then info; by id and source within."""
    alerts = [describe_active(alert, message.fw_timestamp_us) for alert in message.active_alerts]
    return sorted(alerts, key=lambda a: (int(a.level), a.id, a.source_id))


def any_critical(alerts: list[ActiveAlert]) -> bool:
    """True when one of `alerts` is critical."""
    return any(alert.critical for alert in alerts)


@dataclass(frozen=True)
class AlertChange:
    """One change seen by `AlertTracker`.

    kind: `active` (already set in the first frame), `raised`, `cleared`, or
    `error_flags` (the sticky word changed; `faults` holds the new value).
    """

    kind: str
    alert: ActiveAlert | None = None
    faults: FaultSummary | None = None


class AlertTracker:
    """Turns consecutive telemetry frames into alert changes.

    An alert is one (id, source_id). One that is cleared and set again between
    two frames (a new `first_set_us`) is reported as cleared, then raised. A
    frame older than the last one (a reordered frame) is skipped; a sequence
    that falls back by more than RESTART_SEQUENCE_DROP is a restarted robot.
    """

    def __init__(self) -> None:
        self.alerts: dict[tuple[int, int], ActiveAlert] = {}
        self.error_flags: int | None = None
        self._sequence: int | None = None

    @property
    def critical(self) -> bool:
        """True while a critical alert is active (as of the last frame)."""
        return any(alert.critical for alert in self.alerts.values())

    def update(self, message: pb.EdgeTelemetry) -> list[AlertChange]:
        """The changes since the previous frame: cleared first, then raised, then error_flags."""
        if self._is_stale(message.sequence):
            return []
        first = self.error_flags is None
        now: dict[tuple[int, int], ActiveAlert] = {}
        for alert in active_alerts(message):
            now.setdefault(alert.key, alert)
        changes: list[AlertChange] = []
        for key, before in self.alerts.items():
            after = now.get(key)
            if after is None or after.first_set_us != before.first_set_us:
                ended = active_for_us(message.fw_timestamp_us, before.first_set_us)
                changes.append(AlertChange("cleared", dataclasses.replace(before, active_us=ended)))
        for key, current in now.items():
            previous = self.alerts.get(key)
            if previous is None or current.first_set_us != previous.first_set_us:
                changes.append(AlertChange("active" if first else "raised", current))
        self.alerts = now
        if message.error_flags != (self.error_flags or 0):
            changes.append(
                AlertChange("error_flags", faults=describe_error_flags(message.error_flags))
            )
        self.error_flags = message.error_flags
        return changes

    def _is_stale(self, sequence: int) -> bool:
        previous, self._sequence = self._sequence, sequence
        if previous is None:
            return False
        back = (previous - sequence) & 0xFFFFFFFF
        if back <= RESTART_SEQUENCE_DROP:  # a repeat or an older frame, not a restart
            self._sequence = previous
            return True
        return False
