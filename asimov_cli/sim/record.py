"""What crossed the wire to the simulated robot, as the robot decoded it."""

from __future__ import annotations

from dataclasses import dataclass

from asimov_cli.model.modes import RobotMode
from asimov_cli.wire import edge_cloud_pb2 as pb


@dataclass(frozen=True)
class ReceivedCommand:
    """One command packet the robot received and decoded.

    `payload` is the exact bytes that arrived, `received_us` the edge clock when
    they did. `applied` says whether the command took effect; `note` says why
    not (e.g. "ignored: velocity in DAMP"), and `mode_after` is the mode the
    robot was in once it had handled it.
    """

    command: pb.CloudCommand
    payload: bytes
    received_us: int
    applied: bool = True
    note: str = ""
    mode_after: RobotMode = RobotMode.UNKNOWN

    @property
    def kind(self) -> str:
        """The command kind: velocity, trajectory, mode, or empty when none is set."""
        return self.command.WhichOneof("command") or ""
