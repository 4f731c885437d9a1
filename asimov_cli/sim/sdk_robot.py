"""What the simulated robot does as an SDK-protocol firmware (base of SimRobot).

It receives RobotCommands (`sim.sdk_wire` checks and translates them for the
mode machine), keeps the boot's epoch (its state's; a command's is not
checked), and answers edge.getSystemInfo.

To edge.getSystemInfo it answers as a robot the vendor SDK supports (model
`asimov_1` on Robot OS 0.2.3: the SDK refuses to connect to anything else;
`SimConfig.robot_model` and `robot_os_version` change them, for gate tests),
and says it is simulated in keys of its own that a reader of the two facts
does not trip on: `"simulated": true` and `"simulator": "asimov-cli <version>"`.
"""

from __future__ import annotations

import json

from asimov_cli import __version__
from asimov_cli.sim import sdk_wire
from asimov_cli.sim.config import ROBOT_MODEL, ROBOT_OS_VERSION, SimConfig
from asimov_cli.sim.events import EdgeEvents
from asimov_cli.sim.handling import ModeMachine
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.sim.sdk_state import StateBuilder
from asimov_cli.sim.telemetry import TelemetryBuilder

__all__ = ["ROBOT_MODEL", "ROBOT_OS_VERSION", "SIMULATOR", "SdkFirmware"]

SIMULATOR = f"asimov-cli {__version__}"
"""What the `simulator` key names: the program that is simulating the robot."""


class SdkFirmware(ModeMachine):
    """RobotCommand in, through the same mode machine as the cloud protocol's commands."""

    config: SimConfig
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
        """The answer to edge.getSystemInfo, as JSON (the module docstring says what)."""
        return json.dumps(
            {
                "robot_model": self.config.robot_model,
                "robot_os_version": self.config.robot_os_version,
                "simulated": True,
                "simulator": SIMULATOR,
            }
        )

    def _handle_robot_command(
        self, payload: bytes, received_us: int, path: str, sender: str = ""
    ) -> ReceivedCommand:
        """Check, translate and apply one RobotCommand; every packet is recorded."""
        checked = sdk_wire.check_command(payload)
        cmd = checked.command
        if cmd is None:
            self.undecodable += 1
        if cmd is None or checked.rejection:
            record = ReceivedCommand(
                cmd, bytes(payload), received_us, False, f"rejected: {checked.rejection}",
                self.reported_mode, path, checked.rejection, checked.eol, sender,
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
            cmd, bytes(payload), received_us, applied, note, self.reported_mode, path,
            sender=sender,
        )  # fmt: skip
        self.commands.append(record)
        if applied:
            self.telemetry.command_applied(cmd.sequence, received_us)
            self.state.command_applied(cmd.sequence)
        return record
