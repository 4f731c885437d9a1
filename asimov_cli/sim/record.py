"""What crossed the wire to the simulated robot, as the robot decoded it, and its log line."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from google.protobuf import json_format
from google.protobuf.internal.enum_type_wrapper import EnumTypeWrapper

from asimov_cli.model.modes import RobotMode
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io

RELIABLE = "reliable"
"""A command that came as a reliable packet on the topic `commands`."""

LOSSY = "lossy"
"""A command that came as a frame of the lossy `commands` data track (SDK protocol)."""

DATAGRAM = "udp"
"""A command that came as a UDP datagram (the UDP lane; `sender` names its source)."""

_KIND_OF_ARM = {"policy": "velocity", "all_trajectory": "trajectory", None: "mode"}


@dataclass(frozen=True)
class ReceivedCommand:
    """One command packet the robot received and decoded.

    `command` is a CloudCommand, or for the SDK protocol a RobotCommand (None
    when the bytes did not parse). `payload` is the exact bytes that arrived,
    `received_us` the edge clock when they did. `applied` says whether the
    command took effect; `note` says why not (e.g. "ignored: velocity in DAMP"),
    and `mode_after` is the mode the robot reported once it had handled it.
    SDK protocol only: `path` is how it came (`RELIABLE`, `LOSSY` or
    `DATAGRAM`), `rejection` why the robot refused to read it at all (empty
    when it did), `eol` whether it carried field 9, the maker's end-of-line
    arm, and `sender` who sent it when the link says (a datagram's source
    address, `ip:port`; UDP is unauthenticated: anyone may).
    """

    command: pb.CloudCommand | io.RobotCommand | None
    payload: bytes
    received_us: int
    applied: bool = True
    note: str = ""
    mode_after: RobotMode = RobotMode.UNKNOWN
    path: str = RELIABLE
    rejection: str = ""
    eol: bool = False
    sender: str = ""

    @property
    def kind(self) -> str:
        """The command kind: velocity, trajectory, mode, or empty when none is set."""
        if self.eol:
            return "eol"
        if isinstance(self.command, io.RobotCommand):
            return _KIND_OF_ARM.get(self.command.WhichOneof("command_data"), "")
        if self.command is None:
            return ""
        return self.command.WhichOneof("command") or ""

    def as_record(self) -> dict[str, Any]:
        """The command as one JSON object (`asimov sim --record`)."""
        if isinstance(self.command, pb.CloudCommand):
            return {
                "received_us": self.received_us,
                "kind": self.kind,
                "applied": self.applied,
                "note": self.note,
                "mode_after": str(self.mode_after),
                "payload_hex": self.payload.hex(),
                "command": _as_dict(self.command),
            }
        return self._sdk_record()

    def _sdk_record(self) -> dict[str, Any]:
        cmd = self.command if isinstance(self.command, io.RobotCommand) else None
        line: dict[str, Any] = {
            "received_us": self.received_us,
            "protocol": "sdk",
            "path": self.path,
            **({"sender": self.sender} if self.sender else {}),
            "kind": self.kind,
            "applied": self.applied,
            "note": self.note,
        }
        if self.rejection:
            line["rejection"] = self.rejection
        line |= {
            "mode_after": str(self.mode_after),
            "mode": None if cmd is None else _enum_name(io.ControlMode, cmd.mode),
            "command_control": (
                None if cmd is None else _enum_name(io.CommandControl, cmd.command_control)
            ),
            "protocol_version": None if cmd is None else cmd.protocol_version,
            "firmware_epoch_id": None if cmd is None else cmd.firmware_epoch_id,
            "sequence": None if cmd is None else cmd.sequence,
            "arm": "eol" if self.eol else None if cmd is None else _arm(cmd),
            "eol": self.eol,
            "payload_hex": self.payload.hex(),
            "command": None if cmd is None else _as_dict(cmd),
        }
        return line


def _arm(cmd: io.RobotCommand) -> str:
    return cmd.WhichOneof("command_data") or "none"


def _as_dict(message: pb.CloudCommand | io.RobotCommand) -> dict[str, Any]:
    return json_format.MessageToDict(message, preserving_proto_field_name=True)


def _enum_name(enum: EnumTypeWrapper, value: int) -> str:
    try:
        return str(enum.Name(value))
    except ValueError:
        return str(value)  # a number this build does not name
