"""Robot state as the client sees it: decoded frames and the link's freshness."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from asimov_cli.model.modes import RobotMode, mode_from_control, mode_from_telemetry
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol

# The vendor SDK's thresholds (facts §3).
STALE_AFTER_S = 0.5
LOST_AFTER_S = 2.0


@dataclass(frozen=True, slots=True)
class TelemetryFrame:
    """One decoded robot state frame with the time it was received.

    `message` is an EdgeTelemetry: as received from a cloud-protocol robot, or
    filled from the RobotState of an SDK-protocol robot (`state`, kept whole
    for what EdgeTelemetry has no place for: battery, diagnostics, protocol
    version, epoch; see `robot_io.state_as_telemetry`). `received_us` is
    wall-clock µs since the epoch (for output; in a replay, when the recording
    received it); `received_mono` is the monotonic clock in seconds (for
    freshness); `size` is its length on the wire in bytes.
    """

    message: pb.EdgeTelemetry
    received_us: int
    received_mono: float
    size: int = 0
    state: io.RobotState | None = None

    @property
    def protocol(self) -> WireProtocol:
        """Which protocol the frame came in."""
        return WireProtocol.CLOUD if self.state is None else WireProtocol.SDK

    @property
    def mode(self) -> RobotMode:
        """The firmware mode this frame reports, by name."""
        if self.state is not None:
            return mode_from_control(self.state.current_mode)
        return mode_from_telemetry(self.message.fw_mode)

    @property
    def sequence(self) -> int:
        """The robot's telemetry counter."""
        return self.message.sequence

    @property
    def joint_temp_c(self) -> list[float]:
        """Motor temperatures in °C, firmware order."""
        return list(self.message.joint_temp)


@dataclass(frozen=True, slots=True)
class EventFrame:
    """One decoded EdgeEvent with the time it was received (µs since the epoch)."""

    message: pb.EdgeEvent
    received_us: int

    @property
    def kind(self) -> str:
        """The event kind: error, diagnostics, controller, or empty when none is set."""
        return self.message.WhichOneof("event") or ""


class LinkHealth(StrEnum):
    """How fresh the robot's state is."""

    WAITING = "waiting"  # no telemetry yet
    FRESH = "fresh"
    STALE = "stale"  # nothing for more than STALE_AFTER_S
    LOST = "lost"  # nothing for more than LOST_AFTER_S


def link_health(
    last_received_mono: float | None,
    now_mono: float,
    stale_after: float = STALE_AFTER_S,
    lost_after: float = LOST_AFTER_S,
) -> LinkHealth:
    """Freshness from the time of the last telemetry frame."""
    if last_received_mono is None:
        return LinkHealth.WAITING
    age = now_mono - last_received_mono
    if age > lost_after:
        return LinkHealth.LOST
    if age > stale_after:
        return LinkHealth.STALE
    return LinkHealth.FRESH
