"""What the simulated robot does as an SDK-protocol firmware (base of SimRobot).

It receives RobotCommands (`sim.sdk_wire` checks and translates them for the
mode machine), keeps the boot's epoch, and answers edge.getSystemInfo.
"""

from __future__ import annotations

import json

from asimov_cli import __version__
from asimov_cli.sim import sdk_wire
from asimov_cli.sim.events import EdgeEvents
from asimov_cli.sim.handling import ModeMachine
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.sim.sdk_state import StateBuilder
from asimov_cli.sim.telemetry import TelemetryBuilder

ROBOT_MODEL = "Asimov 1 (asimov-cli simulator)"
"""What the simulated robot answers to edge.getSystemInfo as its `robot_model`."""


class SdkFirmware(ModeMachine):
    """RobotCommand in, through the same mode machine as the cloud protocol's commands."""

    commands: list[ReceivedCommand]
    undecodable: int
    events: EdgeEvents
    telemetry: TelemetryBuilder
    state: StateBuilder

    @property
    def firmware_epoch_id(self) -> int:
        """The epoch of the firmware's current boot."""
        return self.state.firmware_epoch_id

    def system_info(self) -> str:
        """The answer to the RPC edge.getSystemInfo: {robot_model, robot_os_version} as JSON."""
        return json.dumps(
            {"robot_model": ROBOT_MODEL, "robot_os_version": f"asimov-cli {__version__}"}
        )

    def _handle_robot_command(self, payload: bytes, received_us: int, path: str) -> ReceivedCommand:
        """Check, translate and apply one RobotCommand; every packet is recorded."""
        checked = sdk_wire.check_command(payload, self.firmware_epoch_id)
        cmd = checked.command
        if cmd is None:
            self.undecodable += 1
        if cmd is None or checked.rejection:
            record = ReceivedCommand(
                cmd, bytes(payload), received_us, False, f"rejected: {checked.rejection}",
                self.reported_mode, path, checked.rejection, checked.eol,
            )  # fmt: skip
            self.commands.append(record)
            return record
        self.events.command_received(self.link_time)
        translated = sdk_wire.as_cloud_command(cmd, self._mode, self.body.pos, armed=self.armed)
        if isinstance(translated, str):
            applied, note = False, translated
        else:
            applied, note = self._dispatch(translated)
        if applied and cmd.WhichOneof("command_data") == "policy" and sdk_wire.is_capped(cmd):
            note = "clamped to the firmware's velocity caps"
        record = ReceivedCommand(
            cmd, bytes(payload), received_us, applied, note, self.reported_mode, path
        )
        self.commands.append(record)
        if applied:
            self.telemetry.command_applied(cmd.sequence, received_us)
            self.state.command_applied(cmd.sequence)
        return record
