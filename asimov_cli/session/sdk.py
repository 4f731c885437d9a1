"""What the session does differently for a robot that speaks the SDK protocol.

- `joint_count_problem` says why a RobotState cannot be one of this robot's
  (joint arrays that are not 25 long): the session drops it as undecodable.
- `StateWatch` applies the vendor SDK's rules to successive RobotStates: a
  duplicate or reordered frame is dropped; a state sequence that falls back by
  more than 1000, a firmware clock that goes back more than 1 s, or a new
  `firmware_epoch_id` (or `protocol_version`) is a firmware restart, which
  releases any motion (see guard.MotionGuard).
- `firmware_body` turns a command body of the cloud protocol's shape into
  what a RobotCommand carries. A trajectory target is converted from the
  motor space of telemetry and trajectory files (ankle motors A/B at 4/5 and
  10/11) to the firmware's (ankle pitch/roll there), and checked against the
  published pitch and roll limits.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    JOINT_COUNT,
    JOINT_NAMES,
    check_named_positions,
    firmware_space,
)
from asimov_cli.session.errors import LinkError, NotReached
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io

SEQUENCE_RESTART_GAP = 1000
"""A state sequence this far behind the last one means the firmware restarted (the SDK's rule)."""
CLOCK_RESTART_US = 1_000_000
"""A firmware clock this far behind the last frame's means the firmware restarted."""
_UINT32 = 0xFFFFFFFF


class VersionSkew(NotReached):
    """The robot reports a protocol version this build does not speak: watch, do not command."""

    def __init__(self, version: int) -> None:
        self.version = version
        super().__init__(
            f"the robot reports protocol_version {version}, this asimov speaks "
            f"{robot_io.PROTOCOL_VERSION}: it can be watched but not commanded "
            "(--allow-version-skew sends anyway); nothing was sent"
        )


class RobotRestarted(LinkError):
    """The robot's firmware restarted during a motion: held motion is released."""


def joint_count_problem(state: io.RobotState) -> str:
    """Why `state` is not a frame of this robot's 25 joints, or "" when it is.

    `joint_pos` must hold 25 values; `joint_vel`, `joint_current` and
    `joint_temp` hold 25 or none (a firmware that does not report them).
    """
    if len(state.joint_pos) != JOINT_COUNT:
        return f"RobotState with {len(state.joint_pos)} joint positions, expected {JOINT_COUNT}"
    for name in ("joint_vel", "joint_current", "joint_temp"):
        count = len(getattr(state, name))
        if count not in (0, JOINT_COUNT):
            return f"RobotState with {count} values in {name}, expected {JOINT_COUNT}"
    return ""


@dataclass
class StateWatch:
    """The latest admitted RobotState and the restarts seen (see the module docstring)."""

    latest: io.RobotState | None = None
    restarts: int = 0
    last_restart: str = ""
    dropped: int = 0  # duplicates and reordered frames

    def admit(self, state: io.RobotState) -> bool:
        """True to deliver `state`; False for a duplicate or reordered frame (counted)."""
        last = self.latest
        if last is not None:
            reason = restart_reason(last, state)
            if reason:
                self.restarts += 1
                self.last_restart = reason
            elif not codec.serial_ahead(state.sequence, last.sequence):
                self.dropped += 1
                return False
        self.latest = state
        return True


def restart_reason(last: io.RobotState, state: io.RobotState) -> str:
    """Why `state` shows a firmware restart since `last`, or "" when it does not."""
    if state.firmware_epoch_id != last.firmware_epoch_id:
        return f"firmware_epoch_id {last.firmware_epoch_id} -> {state.firmware_epoch_id}"
    if state.protocol_version != last.protocol_version:
        return f"protocol_version {last.protocol_version} -> {state.protocol_version}"
    behind = (last.sequence - state.sequence) & _UINT32
    if SEQUENCE_RESTART_GAP < behind < 0x80000000:
        return f"state sequence fell back from {last.sequence} to {state.sequence}"
    if last.timestamp_us - state.timestamp_us > CLOCK_RESTART_US:
        back_s = (last.timestamp_us - state.timestamp_us) / 1e6
        return f"firmware clock went back {back_s:.1f} s"
    return ""


def check_version(state: io.RobotState, allow_skew: bool) -> None:
    """VersionSkew (exit 3) unless the robot speaks our protocol version or skew is allowed."""
    if state.protocol_version == robot_io.PROTOCOL_VERSION or allow_skew:
        return
    raise VersionSkew(state.protocol_version)


def to_firmware_positions(positions: list[float]) -> list[float]:
    """Motor-space positions with each ankle's A/B replaced by the pitch/roll the firmware reads.

    JointLimitError when an ankle's motors, pitch or roll are outside their published limits.
    """
    ankles = {JOINT_NAMES[i]: positions[i] for pair in ANKLE_PAIRS for i in pair}
    check_named_positions(ankles)
    return firmware_space(positions)


def firmware_body(body: codec.CommandBody) -> robot_io.Body:
    """What a RobotCommand carries for `body`; CommandError for what this protocol cannot carry."""
    if isinstance(body, pb.VelocityCommand | pb.ModeCommand):
        return body
    if isinstance(body, pb.TrajectoryRequest):
        if body.WhichOneof("source") != "full":
            raise codec.CommandError(
                "the SDK protocol has no stored trajectories: send the targets"
            )
        if len(body.full.segments) != 1:
            raise codec.CommandError("the SDK protocol takes one PD target per message")
        if body.upper_only:
            raise codec.CommandError(
                "the SDK protocol has no upper-body-only trajectories: every joint gets a target"
            )
        segment = body.full.segments[0]
        positions = to_firmware_positions(list(segment.positions))
        return robot_io.trajectory_target(positions, list(segment.kp), list(segment.kd))
    raise codec.CommandError(f"not a command body: {type(body).__name__}")


def streamed(body: codec.CommandBody) -> bool:
    """True for what may go on the lossy commands track: non-zero velocities and trajectory targets.

    Mode changes and zero velocities always go reliably: they are how motion ends.
    """
    if isinstance(body, pb.TrajectoryRequest):
        return True
    if isinstance(body, pb.VelocityCommand):
        return (body.vx, body.vy, body.vyaw) != (0.0, 0.0, 0.0)
    return False


def named_command(body: codec.CommandBody, command: io.RobotCommand) -> pb.CloudCommand:
    """The CloudCommand that names what `command` carried: `body`, its sequence and time.

    What `RobotSession.send` returns and keeps for either protocol, so motions
    and their output need not know which one the robot speaks.
    """
    named = pb.CloudCommand(timestamp_us=command.timestamp_us, sequence=command.sequence)
    if isinstance(body, pb.VelocityCommand):
        named.velocity.CopyFrom(body)
    elif isinstance(body, pb.ModeCommand):
        named.mode.CopyFrom(body)
    else:
        named.trajectory.CopyFrom(body)
    return named


def parse_system_info(answer: str) -> dict[str, str]:
    """The robot's answer to edge.getSystemInfo, as text values (the robot's: untrusted).

    LinkError when it is not a JSON object; a value that is not a string is kept as its JSON.
    """
    try:
        data = json.loads(answer)
    except ValueError:
        data = None
    if not isinstance(data, dict):
        raise LinkError(
            f"edge.getSystemInfo answered {len(answer)} bytes that are not a JSON object"
        )
    return {
        str(key): value if isinstance(value, str) else json.dumps(value)
        for key, value in data.items()
    }
