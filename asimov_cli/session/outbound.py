"""What goes out to the robot: the sending half of `RobotSession`.

Every command body is checked before anything is sent (the wire's ranges, the
session's joint limits, what the robot's protocol can carry) and wrapped in
the robot's own envelope: a CloudCommand, or for an SDK robot a RobotCommand
that copies the latest RobotState's `firmware_epoch_id` and is refused while
the robot reports another protocol version (see sdk.py). Either way `send`
returns and keeps the CloudCommand that names what was sent, and the taps see
the bytes that crossed the wire. Stop notices to other clients and the
robot's system-info RPC go out from here too.

It builds on the receiving half (inbound.py): an SDK command needs the latest
state, and nothing goes out on a lost link.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping

from asimov_cli.model.joints import JointLimit, check_positions
from asimov_cli.session import sdk
from asimov_cli.session.errors import ReadOnlySource
from asimov_cli.session.inbound import SessionInbound
from asimov_cli.session.notices import STOP_TOPIC, stop_notice
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol


class SessionOutbound(SessionInbound):
    """Check, wrap and send commands in the robot's protocol; keep what was sent."""

    # Made in RobotSession.__init__ (see there for what each means).
    joint_limits: Mapping[str, JointLimit | None]
    allow_version_skew: bool
    sent: deque[pb.CloudCommand]
    _clock_us: Callable[[], int]
    _encoder: codec.CommandEncoder
    _robot_encoder: robot_io.RobotCommandEncoder

    async def send(self, body: codec.CommandBody) -> pb.CloudCommand:
        """Check `body`, wrap it in the next CloudCommand envelope and send it reliably.

        Nothing is sent for a body that fails the checks: codec.CommandError for
        a value outside the wire's ranges, JointLimitError for a trajectory
        target outside a known joint limit (the session's `joint_limits`).
        """
        self._raise_if_lost()
        if self.transport.is_recording:
            raise ReadOnlySource(f"{self.transport.description} cannot take commands")
        wire_body = self._checked(body)
        if wire_body is not None:
            return await self._send_robot_command(body, wire_body)
        command = self._encoder.envelope(body)
        payload = command.SerializeToString()
        await self.transport.send_command(payload)
        self._sent(command, payload, command)
        return command

    def check_sendable(self, body: codec.CommandBody) -> None:
        """Every check `send` makes of `body` itself, without sending it.

        codec.CommandError for a value outside the wire's ranges or a shape the
        robot's protocol cannot carry (the SDK protocol: one PD target, no
        stored or upper-body-only trajectories), JointLimitError for a target
        outside a known joint limit. A motion checks its first command so,
        before anything is sent.
        """
        self._checked(body)

    def _checked(self, body: codec.CommandBody) -> robot_io.Body | None:
        """`check_sendable`'s checks; for an SDK robot, what its RobotCommand will carry."""
        codec.check_command(body)
        if isinstance(body, pb.TrajectoryRequest) and body.HasField("full"):
            for segment in body.full.segments:
                check_positions(segment.positions, self.joint_limits)
        if self.protocol is WireProtocol.SDK:
            return sdk.firmware_body(body)
        return None

    def check_commandable(self) -> None:
        """VersionSkew (exit 3) when the robot's latest state says commands must not go to it.

        A motion checks this before it starts, so a skewed robot gets nothing at all
        (not even the zero a started motion ends with). Only an SDK robot reports
        its protocol version; before its first state there is nothing to check.
        """
        state = self.state_watch.latest
        if self.protocol is WireProtocol.SDK and state is not None:
            sdk.check_version(state, self.allow_version_skew)

    async def _send_robot_command(
        self, body: codec.CommandBody, wire_body: robot_io.Body
    ) -> pb.CloudCommand:
        """Send `body` as a RobotCommand; the CloudCommand returned names it and its sequence.

        The command copies `firmware_epoch_id` from the latest RobotState, so it
        waits for the first (up to `lost_after`) when none has come yet; it is
        refused (VersionSkew, exit 3) while the robot reports a protocol version
        other than ours, unless the session allows skew. A link that receives no
        state (`transport.receives_state` False) sends epoch 0 at once, which the
        robot accepts: there is no state to wait for or check.
        """
        epoch = 0
        if self.transport.receives_state:
            state = self.state_watch.latest
            if state is None:
                await self.wait_for_telemetry(self.lost_after)
                state = self.state_watch.latest
                assert state is not None
            sdk.check_version(state, self.allow_version_skew)
            epoch = state.firmware_epoch_id
        command = self._robot_encoder.command(wire_body, epoch)
        payload = command.SerializeToString()
        if self.transport.commands_track and sdk.streamed(body):
            await self.transport.send_command(payload, lossy=True)
        else:
            await self.transport.send_command(payload)
        named = sdk.named_command(body, command)
        self._sent(named, payload, command)
        return named

    def _sent(
        self, named: pb.CloudCommand, payload: bytes, wire: pb.CloudCommand | io.RobotCommand
    ) -> None:
        self.sent.append(named)
        for tap in self._working_taps():
            self._call_tap(tap.on_command, payload, self._clock_us(), wire)

    async def stop(self) -> pb.CloudCommand:
        """Send a zero velocity."""
        return await self.send(codec.zero_velocity())

    async def broadcast_stop(self, sequence: int, *, damp: bool = False) -> bool:
        """Tell every other asimov client in the room to stop its motion (see notices.py).

        `sequence` is that of the zero velocity this client sent (`damp`: of its
        DAMP); False when the link has no other clients to tell (the in-process
        simulator).
        """
        self._raise_if_lost()
        notice = stop_notice(sequence, self._clock_us(), damp=damp)
        return await self.transport.send_notice(STOP_TOPIC, notice)

    async def system_info(self) -> dict[str, str] | None:
        """The robot's model and OS version from its `edge.getSystemInfo` RPC (SDK protocol).

        None when the link has no such RPC (a cloud robot, a recording). Raises
        LinkError when the call fails or the answer is not a JSON object; the
        values (untrusted) are kept as text, unknown keys too.
        """
        self._raise_if_lost()
        answer = await self.transport.system_info()
        return None if answer is None else sdk.parse_system_info(answer)
