"""Control modes, by name.

The command enum `Mode` (STAND=0, DAMP=1) and the telemetry enum
`FirmwareMode` (DAMP=0, STAND=1, MOVE=2) number the same modes differently;
the SDK protocol's `ControlMode` numbers them as FirmwareMode does and adds
FAULT_DAMP (5), limp on a fault. Everything in asimov-cli compares modes by
these names, never by number.
"""

from __future__ import annotations

from enum import StrEnum

from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io


class RobotMode(StrEnum):
    """A firmware mode as reported in telemetry."""

    DAMP = "DAMP"
    STAND = "STAND"
    MOVE = "MOVE"
    FAULT_DAMP = "FAULT_DAMP"  # the SDK protocol's: limp on a fault
    UNKNOWN = "UNKNOWN"

    @property
    def limp(self) -> bool:
        """True for DAMP and FAULT_DAMP: the motors hold nothing."""
        return self in (RobotMode.DAMP, RobotMode.FAULT_DAMP)


_FW_BY_NUMBER: dict[int, RobotMode] = {
    pb.FW_MODE_DAMP: RobotMode.DAMP,
    pb.FW_MODE_STAND: RobotMode.STAND,
    pb.FW_MODE_MOVE: RobotMode.MOVE,
}


def mode_from_telemetry(fw_mode: int) -> RobotMode:
    """The RobotMode for an `EdgeTelemetry.fw_mode` value (UNKNOWN for a newer value)."""
    return _FW_BY_NUMBER.get(int(fw_mode), RobotMode.UNKNOWN)


_CONTROL_BY_NUMBER: dict[int, RobotMode] = {
    io.CONTROL_MODE_DAMP: RobotMode.DAMP,
    io.CONTROL_MODE_STAND: RobotMode.STAND,
    io.CONTROL_MODE_MOVE: RobotMode.MOVE,
    io.CONTROL_MODE_FAULT_DAMP: RobotMode.FAULT_DAMP,
}


def mode_from_control(current_mode: int) -> RobotMode:
    """The RobotMode for a `RobotState.current_mode` value (UNKNOWN for a newer value)."""
    return _CONTROL_BY_NUMBER.get(int(current_mode), RobotMode.UNKNOWN)


def mode_from_command(mode: int) -> RobotMode:
    """The RobotMode a `ModeCommand.mode` value asks for."""
    if mode == pb.MODE_STAND:
        return RobotMode.STAND
    if mode == pb.MODE_DAMP:
        return RobotMode.DAMP
    return RobotMode.UNKNOWN


def parse_mode(text: str) -> RobotMode:
    """A RobotMode from user text ("stand", "DAMP", "move"); ValueError otherwise."""
    try:
        mode = RobotMode(text.strip().upper())
    except ValueError:
        raise ValueError(f"unknown mode {text!r}; expected DAMP, STAND or MOVE") from None
    if mode is RobotMode.UNKNOWN:
        raise ValueError(f"unknown mode {text!r}; expected DAMP, STAND or MOVE")
    return mode
