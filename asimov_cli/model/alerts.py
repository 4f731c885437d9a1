"""Firmware alerts and the sticky fault word, described through the maker's catalog.

`asimov_protocol` (the robot maker's package) owns the alert ids, severities
and descriptions; this module only gives them a stable shape. Ids the catalog
does not know (a newer firmware) are shown by number, never dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import asimov_protocol

from asimov_cli.model.joints import JOINT_NAMES

MOTOR_OVERTEMP = int(asimov_protocol.AlertId.MOTOR_OVERTEMP)
MOTOR_TEMP_HIGH = int(asimov_protocol.AlertId.MOTOR_TEMP_HIGH)
FALL_DETECTED = int(asimov_protocol.AlertId.FALL_DETECTED)


# The maker's catalog owns the severity classes (CRITICAL=0, WARNING=1, INFO=2).
Severity = asimov_protocol.AlertSeverity


@dataclass(frozen=True)
class AlertInfo:
    """What an alert id means: its name, severity class and description."""

    id: int
    name: str
    description: str
    known: bool
    severity: Severity  # the id's class in the catalog; the wire's `severity` may say more


def describe_alert(alert_id: int) -> AlertInfo:
    """The catalog's name, description and severity for `alert_id`; `ALERT_<n>` when unknown."""
    severity = catalog_severity(alert_id)
    try:
        member = asimov_protocol.AlertId(alert_id)
    except ValueError:
        return AlertInfo(
            alert_id, f"ALERT_{alert_id}", "Unrecognized firmware alert ID.", False, severity
        )
    description = asimov_protocol.get_alert_definition(member)
    return AlertInfo(alert_id, member.name, str(description), True, severity)


def catalog_severity(alert_id: int) -> Severity:
    """The catalog's class for an id, by its range: 0–15 critical, 16–31 warning, else info.

    The maker publishes the ranges (a test checks them against every id it
    knows); a range rule also classes ids from a newer firmware.
    """
    if alert_id < 16:
        return Severity.CRITICAL
    if alert_id < 32:
        return Severity.WARNING
    return Severity.INFO


def severity_of(wire_severity: int, alert_id: int) -> Severity:
    """The severity to act on: the one the robot sent, or the id's catalog class when unknown."""
    try:
        return Severity(wire_severity)
    except ValueError:
        return catalog_severity(alert_id)


def severity_name(wire_severity: int) -> str | None:
    """CRITICAL, WARNING or INFO for a severity number the catalog defines; else None."""
    try:
        return Severity(wire_severity).name
    except ValueError:
        return None


def catalog() -> tuple[AlertInfo, ...]:
    """Every alert the maker's catalog defines, by id."""
    return tuple(describe_alert(int(member)) for member in asimov_protocol.AlertId)


_JOINT_ALERTS = frozenset({int(asimov_protocol.AlertId.JOINT_OUT_OF_RANGE)})


def alert_joint(alert_id: int, source_id: int) -> str | None:
    """The joint an alert is about, when its source is a motor index; else None.

    The spec says only that `source_id` is the source, "e.g. motor index". Motor
    alerts (catalog names MOTOR_*) and JOINT_OUT_OF_RANGE are read as motor
    indices in firmware order; any other source is shown by number.
    """
    info = describe_alert(alert_id)
    is_joint_alert = info.name.startswith("MOTOR_") or alert_id in _JOINT_ALERTS
    if is_joint_alert and 0 <= source_id < len(JOINT_NAMES):
        return JOINT_NAMES[source_id]
    return None


def alert_source(alert_id: int, source_id: int) -> str:
    """A short name for an alert's source: the joint name, or `src <n>`."""
    return alert_joint(alert_id, source_id) or f"src {source_id}"


@dataclass(frozen=True)
class FaultSummary:
    """The decoded sticky `error_flags` word."""

    value: int
    damp_latched: bool
    faults: tuple[str, ...]


def describe_error_flags(error_flags: int) -> FaultSummary:
    """Decode `EdgeTelemetry.error_flags` with the maker's `get_error_report`."""
    report = asimov_protocol.get_error_report(error_flags & 0xFFFFFFFF)
    faults = tuple(
        (fault.alert_id.name if fault.alert_id is not None else f"BIT_{fault.bit}")
        for fault in report.faults
    )
    return FaultSummary(report.value, bool(report.latched), faults)


def error_flag_for_alert(alert_id: int) -> int:
    """The `error_flags` bit a critical alert latches (bit 1 + id)."""
    return 1 << (1 + alert_id)


DAMP_LATCHED_FLAG = 1
