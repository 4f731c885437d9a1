"""The simulated Asimov robot: an edge model that speaks the real wire bytes.

`SimRobot` is the pure model (no I/O); `SimRunner` runs it in real time over a
`RobotEndpoint`. It imports only the wire, the model, the media values and the
endpoint's interfaces (`session.transport`, `session.media`).
"""

from asimov_cli.sim.config import SimConfig
from asimov_cli.sim.handling import AutoDamp
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.sim.robot import SimRobot
from asimov_cli.sim.runner import SimRunner

__all__ = ["AutoDamp", "ReceivedCommand", "SimConfig", "SimRobot", "SimRunner"]
