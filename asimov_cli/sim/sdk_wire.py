"""The simulated robot's side of the SDK protocol: RobotCommand in, checked, then translated.

A command is read by the firmware's rules (facts §3) and *rejected*
(recorded, never applied) when:

- the bytes do not parse as a RobotCommand;
- it has a field this protocol does not know, at the top or inside its arm;
  that includes field 9, the maker's factory end-of-line arm;
- `protocol_version` is not 1 or `sequence` is 0;
- its shape is not one a client may send (`robot_io.check_robot_command`).

`firmware_epoch_id` is read and recorded, never checked: the maker does not
publish what the edge does with it, the vendor SDK (0.1.0) sends 0 in every
command, and a robot drives for it (facts §3). So 0, the current boot's epoch
and a stale one (a client that has not seen a restart yet) are all accepted.

A command that passes is translated into the CloudCommand the mode machine
already handles, so both protocols share one set of rules:

- DAMP or STAND alone is a ModeCommand;
- MOVE + POLICY is a VelocityCommand, first capped at the firmware's
  0.4 m/s, 0.4 m/s and 0.8 rad/s (the machine ignores it in DAMP and before
  the robot is armed);
- MOVE + TRAJECTORY is a one-segment `full` TrajectoryRequest. It is
  dropped in DAMP (the cloud protocol's trajectory enters from DAMP; this one's
  does not), and from STAND before the robot is armed. The firmware reads
  entries 4/5 and 10/11 as ankle pitch/roll, so they become motors A/B
  (`model.joints.ankle_motors`), the space the machine and RobotState use.
  A joint whose kp entry is <= 0 gets DAMP gains: it is not driven, which
  the simulator models as a target where the joint is now.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from google.protobuf.message import Message
from google.protobuf.unknown_fields import UnknownFieldSet

from asimov_cli.model.joints import JOINT_COUNT, firmware_space, motor_space
from asimov_cli.model.modes import RobotMode
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.robot_io import (
    EOL_FIELD_NUMBER,
    PROTOCOL_VERSION,
    check_robot_command,
    decode_robot_command,
)

VX_CAP = 0.4
VY_CAP = 0.4
VYAW_CAP = 0.8
"""The firmware's velocity caps (m/s, m/s, rad/s): it clamps higher values (facts §3)."""


@dataclass(frozen=True)
class Checked:
    """A command as read: the message (None if it did not parse) and why it was rejected."""

    command: io.RobotCommand | None
    rejection: str = ""
    eol: bool = False


def check_command(payload: bytes) -> Checked:
    """Read one command packet by the firmware's rules (module docstring)."""
    cmd = decode_robot_command(payload)
    if cmd is None:
        return Checked(None, "the payload is not a RobotCommand")
    unknown = _unknown_fields(cmd)
    if str(EOL_FIELD_NUMBER) in unknown:
        return Checked(cmd, "it carries the eol arm (field 9, the factory end-of-line test)", True)
    if unknown:
        return Checked(cmd, f"unknown field {', '.join(unknown)}")
    if cmd.protocol_version != PROTOCOL_VERSION:
        return Checked(
            cmd, f"protocol_version {cmd.protocol_version}; this firmware reads {PROTOCOL_VERSION}"
        )
    if cmd.sequence == 0:
        return Checked(cmd, "sequence 0")
    try:
        check_robot_command(cmd)
    except codec.CommandError as error:
        return Checked(cmd, str(error))
    return Checked(cmd)


def _unknown_fields(message: Message, prefix: str = "") -> list[str]:
    """Numbers of the fields the message's parser did not know, e.g. "9" or "policy.4"."""
    unknown = UnknownFieldSet(message)
    found = sorted({f"{prefix}{unknown[i].field_number}" for i in range(len(unknown))})
    for descriptor, value in message.ListFields():
        if descriptor.message_type is not None and isinstance(value, Message):
            found += _unknown_fields(value, f"{prefix}{descriptor.name}.")
    return found


def as_cloud_command(
    cmd: io.RobotCommand, mode: RobotMode, measured: Sequence[float], *, armed: bool = True
) -> pb.CloudCommand | str:
    """The CloudCommand the mode machine handles for a checked `cmd`, or why it is dropped.

    `mode` is the robot's mode now, `measured` its joint positions (motor space)
    and `armed` whether it has stood upright for the arming hold: MOVE is
    entered from STAND only once armed (facts §3), by a trajectory too.
    """
    envelope = pb.CloudCommand(timestamp_us=cmd.timestamp_us, sequence=cmd.sequence)
    arm = cmd.WhichOneof("command_data")
    if arm is None:
        wanted = pb.MODE_STAND if cmd.mode == io.CONTROL_MODE_STAND else pb.MODE_DAMP
        envelope.mode.mode = wanted
    elif arm == "policy":
        v = cmd.policy
        envelope.velocity.vx = _cap(v.vx, VX_CAP)
        envelope.velocity.vy = _cap(v.vy, VY_CAP)
        envelope.velocity.vyaw = _cap(v.vyaw, VYAW_CAP)
    else:
        if mode.limp:
            return "ignored: trajectory in DAMP"
        if mode is RobotMode.STAND and not armed:
            return "ignored: trajectory before the robot is armed"
        target = cmd.all_trajectory
        segment = envelope.trajectory.full.segments.add()
        segment.positions.extend(_driven_targets(target, measured))
        segment.kp.extend(target.kp)
        segment.kd.extend(target.kd)
    return envelope


def is_capped(cmd: io.RobotCommand) -> bool:
    """True for a velocity the firmware caps (any component above its cap)."""
    v = cmd.policy
    return abs(v.vx) > VX_CAP or abs(v.vy) > VY_CAP or abs(v.vyaw) > VYAW_CAP


def _cap(value: float, cap: float) -> float:
    # NaN passes through unchanged: the machine ignores a non-finite velocity.
    return max(-cap, min(cap, value)) if value == value else value


def _driven_targets(target: io.AllTrajectory, measured: Sequence[float]) -> list[float]:
    """Positions in motor space; a joint with DAMP gains (kp <= 0) targets where it is."""
    positions = list(target.positions)
    if len(positions) != JOINT_COUNT:
        return positions  # the machine rejects it, naming the count
    here = firmware_space(measured)
    for index, kp in enumerate(target.kp[:JOINT_COUNT]):
        if kp <= 0:
            positions[index] = here[index]
    return motor_space(positions)
