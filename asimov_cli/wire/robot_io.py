"""Pure codec of the maker's other protocol (RobotCommand / RobotState), the vendor SDK's.

Commands are built from the same validated bodies as the cloud protocol's
(`codec.velocity`, `codec.mode`, `codec.joint_segment`), so every check of
those ranges holds for both; what differs is the shape (facts §3):

- the mode is in every command, since an omitted mode means DAMP:
  velocity is MOVE + POLICY + policy, a trajectory target is MOVE +
  TRAJECTORY + all_trajectory, STAND and DAMP are the mode alone;
- every command carries `protocol_version` 1, a sequence that is never 0, and
  the `firmware_epoch_id` of the latest RobotState;
- there is no `eol` arm: the generated classes (robot_io.proto) leave it out.

Trajectory positions reach `trajectory_target` already in the firmware's
space (ankle pitch/roll at 4/5 and 10/11); the conversion from the motor
space that telemetry and trajectory files use is the session's (it needs the
joint model). Nothing here does I/O.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

from google.protobuf.internal.containers import RepeatedCompositeFieldContainer

from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io

PROTOCOL_VERSION = 1
"""The only `protocol_version` this build speaks, sent in every RobotCommand."""

EOL_FIELD_NUMBER = 9
"""RobotCommand's factory end-of-line arm in the maker's proto; absent from ours."""

_ARM_OF_CONTROL = {
    io.COMMAND_CONTROL_POLICY: "policy",
    io.COMMAND_CONTROL_TRAJECTORY: "all_trajectory",
}


def trajectory_target(
    positions: Sequence[float], kp: Sequence[float] = (), kd: Sequence[float] = ()
) -> io.AllTrajectory:
    """One PD target (positions in the firmware's space), checked like a JointSegment."""
    segment = codec.joint_segment(positions, kp or None, kd or None)
    return io.AllTrajectory(positions=segment.positions, kp=segment.kp, kd=segment.kd)


Body = pb.VelocityCommand | pb.ModeCommand | io.AllTrajectory


class RobotCommandEncoder:
    """Builds the RobotCommands of one session, numbered by a `codec.SequenceCounter`."""

    def __init__(
        self,
        clock_us: Callable[[], int] = codec.now_us,
        first_sequence: int = 1,
        *,
        clock_seeded: bool = False,
    ) -> None:
        self._clock_us = clock_us
        self._sequence = codec.SequenceCounter(first_sequence, clock_seeded=clock_seeded)

    @property
    def next_sequence(self) -> int:
        """The sequence number the next command would carry if it were built now."""
        return self._sequence.peek(self._clock_us())

    def command(self, body: Body, firmware_epoch_id: int) -> io.RobotCommand:
        """The next RobotCommand for `body`; CommandError for a body this protocol cannot carry."""
        timestamp_us = self._clock_us()
        sequence = self._sequence.peek(timestamp_us)
        cmd = io.RobotCommand(
            timestamp_us=timestamp_us,
            sequence=sequence,
            protocol_version=PROTOCOL_VERSION,
            firmware_epoch_id=firmware_epoch_id,
        )
        if isinstance(body, pb.VelocityCommand):
            codec.check_command(body)
            cmd.mode = io.CONTROL_MODE_MOVE
            cmd.command_control = io.COMMAND_CONTROL_POLICY
            cmd.policy.vx, cmd.policy.vy, cmd.policy.vyaw = body.vx, body.vy, body.vyaw
        elif isinstance(body, pb.ModeCommand):
            codec.check_command(body)
            cmd.mode = io.CONTROL_MODE_STAND if body.mode == pb.MODE_STAND else io.CONTROL_MODE_DAMP
        elif isinstance(body, io.AllTrajectory):
            target = trajectory_target(body.positions, body.kp, body.kd)
            cmd.mode = io.CONTROL_MODE_MOVE
            cmd.command_control = io.COMMAND_CONTROL_TRAJECTORY
            cmd.all_trajectory.CopyFrom(target)
        else:
            raise codec.CommandError(f"not a command body: {type(body).__name__}")
        check_robot_command(cmd)
        self._sequence.take(sequence)
        return cmd


def check_robot_command(cmd: io.RobotCommand) -> None:
    """CommandError unless `cmd` has one of the shapes the robot requires (module docstring)."""
    if cmd.protocol_version != PROTOCOL_VERSION:
        raise codec.CommandError(
            f"protocol_version must be {PROTOCOL_VERSION}, got {cmd.protocol_version}"
        )
    if cmd.sequence == 0:
        raise codec.CommandError("a RobotCommand sequence must never be 0")
    arm = cmd.WhichOneof("command_data")
    if cmd.mode == io.CONTROL_MODE_MOVE:
        wanted = _ARM_OF_CONTROL.get(cmd.command_control)
        if wanted is None or arm != wanted:
            raise codec.CommandError(
                f"a MOVE command with control {cmd.command_control} cannot carry {arm or 'nothing'}"
            )
    elif cmd.mode in (io.CONTROL_MODE_STAND, io.CONTROL_MODE_DAMP):
        if arm is not None or cmd.command_control != io.COMMAND_CONTROL_POLICY:
            raise codec.CommandError("a STAND or DAMP command carries the mode alone")
    else:
        raise codec.CommandError(f"mode {cmd.mode} is not one a client may send")
    if cmd.ByteSize() > codec.MAX_COMMAND_BYTES:
        raise codec.CommandError("command is over the packet limit")


def copy_alerts(
    alerts: Iterable[pb.FirmwareAlert | io.Alert],
    into: RepeatedCompositeFieldContainer[pb.FirmwareAlert]
    | RepeatedCompositeFieldContainer[io.Alert],
) -> None:
    """Append `alerts` to `into`, across the protocols: FirmwareAlert and Alert are one
    message on the wire (the same six fields and numbers), so each is copied by its bytes."""
    for alert in alerts:
        into.add().MergeFromString(alert.SerializeToString())


def battery_of(state: io.RobotState) -> io.BatteryState | None:
    """The state's battery, or None when it reports none.

    A firmware without a battery management system leaves the field absent or
    all zero; both mean "not reported", never a 0 V pack.
    """
    if not state.HasField("battery"):
        return None
    b = state.battery
    if not (b.voltage_v or b.current_a or b.soc_percent or b.max_cell_temp_c or b.protection_flags):
        return None
    return b


def decode_state(payload: bytes, stats: codec.DecodeStats) -> io.RobotState | None:
    """Parse one RobotState frame; None (and a count in `stats`) when it cannot be read."""
    message = io.RobotState()
    return message if codec.parse_into(message, payload, stats) else None


def decode_robot_command(payload: bytes) -> io.RobotCommand | None:
    """Parse one RobotCommand (the robot's side); None when it cannot be read."""
    message = io.RobotCommand()
    return message if codec.parse_into(message, payload, codec.DecodeStats()) else None


def state_as_telemetry(state: io.RobotState) -> pb.EdgeTelemetry:
    """The EdgeTelemetry the views read, filled from one RobotState.

    The two carry the same robot state under other names (base_quat is
    imu_quat, base_ang_vel imu_gyro, projected_gravity imu_gravity); the
    ControlMode numbers DAMP/STAND/MOVE as FirmwareMode does, and FAULT_DAMP
    (5) stays 5, a value FirmwareMode does not name. RobotState's one clock
    fills both timestamps; it has no `fw_age_ms`. `last_cmd_sequence` becomes
    `applied_cmd.seq` (its meaning is not published: read as the last command
    the robot took), absent while it is 0. What has no place here (battery,
    diagnostics, protocol version, epoch) stays on the RobotState.
    """
    telemetry = pb.EdgeTelemetry(
        timestamp_us=state.timestamp_us,
        fw_timestamp_us=state.timestamp_us,
        sequence=state.sequence,
        fw_mode=state.current_mode,  # type: ignore[arg-type]
        joint_pos=state.joint_pos,
        joint_vel=state.joint_vel,
        joint_current=state.joint_current,
        joint_temp=state.joint_temp,
        imu_quat=state.base_quat,
        imu_gyro=state.base_ang_vel,
        imu_gravity=state.projected_gravity,
        error_flags=state.error_flags,
        alert_count=len(state.active_alerts),
    )
    copy_alerts(state.active_alerts, telemetry.active_alerts)
    if state.last_cmd_sequence:
        telemetry.applied_cmd.seq = state.last_cmd_sequence
    return telemetry
