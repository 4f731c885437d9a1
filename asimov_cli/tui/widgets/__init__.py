"""The dashboard's panels, one per concern; each re-renders from a `Board` with `show()`.

Views only: they read a Board (plain model objects) and never import the
session or the transports.
"""

from asimov_cli.tui.widgets.alerts import AlertsPanel
from asimov_cli.tui.widgets.diagnostics import DiagnosticsPanel
from asimov_cli.tui.widgets.imu import ImuPanel
from asimov_cli.tui.widgets.joints import JointsPanel
from asimov_cli.tui.widgets.link import LinkPanel
from asimov_cli.tui.widgets.mode import ModePanel
from asimov_cli.tui.widgets.panel import BoardPanel
from asimov_cli.tui.widgets.teleop import TeleopPanel

__all__ = [
    "AlertsPanel",
    "BoardPanel",
    "DiagnosticsPanel",
    "ImuPanel",
    "JointsPanel",
    "LinkPanel",
    "ModePanel",
    "TeleopPanel",
]
