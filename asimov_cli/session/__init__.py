"""The one shared connection to a robot: `RobotSession` over a `Transport`."""
