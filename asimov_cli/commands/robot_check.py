"""The live check of a saved robot before it is saved: `asimov robots add` and `asimov setup`.

A check mints a token through the robot's manager, joins its room and waits for
a first state; it returns one line saying what it reached and raises an
AsimovError saying what failed. The commands save nothing when it fails
(`asimov setup` asks first). Tests replace `check_saved_robot` on this module.
"""

from __future__ import annotations

from asimov_cli.access.store import SavedRobot
from asimov_cli.session.errors import UsageError


async def check_saved_robot(robot: SavedRobot, *, timeout_s: float = 8.0) -> str:
    """Reach `robot` as saved, within `timeout_s`; a one-line description of what answered."""
    raise UsageError("live checks are not available yet: use --no-check")
