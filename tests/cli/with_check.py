"""`python with_check.py answers|as-is ARGS...`: run `asimov ARGS`, the live check replaced or not.

With `answers`, asimov_cli.commands.robot_check.check_saved_robot reaches every
robot at once (a line naming it); with `as-is` it is the module's own. The pty
tests run `asimov setup` this way, in a child whose terminal they type on.
"""

from __future__ import annotations

import sys

from asimov_cli.access.store import SavedRobot
from asimov_cli.commands import robot_check
from asimov_cli.entry import main


async def answers(robot: SavedRobot, *, timeout_s: float = 8.0) -> str:
    """A check that always reaches the robot."""
    return f"{robot.name} through {robot.manager_url or robot.udp_host}"


if __name__ == "__main__":
    if sys.argv[1] == "answers":
        robot_check.check_saved_robot = answers
    sys.argv = ["asimov", *sys.argv[2:]]
    main()
