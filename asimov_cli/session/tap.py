"""`SessionTap`: what sees every payload a session receives and sends, as raw bytes.

A recorder is a tap. The session calls it with the bytes exactly as they
crossed the link (never re-encoded), the time they were received or sent,
and the message they decoded to, so a tap needs no decoding of its own: for
a robot on the SDK protocol (`session.protocol`), a RobotState for each
frame and the RobotCommand for each command, and there are no events.
Only payloads that decoded are tapped. A tap that can no longer do its job
raises an AsimovError (e.g. RecordingFailed); the session then stops calling
it and ends its streams and motions with that error (see RobotSession.fault).
"""

from __future__ import annotations

from typing import Protocol

from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io


class SessionTap(Protocol):
    """Called on the event loop thread, in the order things happened."""

    def on_telemetry(
        self, payload: bytes, received_us: int, message: pb.EdgeTelemetry | io.RobotState
    ) -> None:
        """One telemetry (or RobotState) frame was received."""

    def on_event(self, payload: bytes, received_us: int, message: pb.EdgeEvent) -> None:
        """One system event was received."""

    def on_command(
        self, payload: bytes, sent_us: int, message: pb.CloudCommand | io.RobotCommand
    ) -> None:
        """One command was sent by this session."""
