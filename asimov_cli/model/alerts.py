"""Firmware alerts and the sticky fault word, described through the maker's catalog.

`asimov_protocol` (the robot maker's package) owns the alert ids, severities
and descriptions; this module only gives them a stable shape. Ids the catalog
does not know (a newer firmware) are shown by number, never dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import asimov_protocol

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
