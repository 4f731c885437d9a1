"""The live check of a saved robot before it is saved: `asimov robots add` and `asimov setup`.

A check mints a token through the robot's manager, joins its room and waits for
a first state, all within `timeout_s`; it returns one line saying what it
reached and raises an AsimovError saying what failed. The commands save nothing
when it fails (`asimov setup` asks first). Tests replace `check_saved_robot` on
this module. Until asimov has the UDP lane, a robot saved for UDP alone cannot
be checked; a hybrid one is checked through its manager.
"""

from __future__ import annotations

import asyncio

from asimov_cli.access.store import SavedRobot
from asimov_cli.session.errors import NotReached, UsageError


async def check_saved_robot(robot: SavedRobot, *, timeout_s: float = 8.0) -> str:
    """Reach `robot` as saved, within `timeout_s`; a one-line description of what answered."""
    from asimov_cli.access.manager import check_credential, default_label, manager_base_url
    from asimov_cli.commands.connection import open_session
    from asimov_cli.config import ConnectionOptions

    if not robot.manager_url or not robot.credential:
        raise UsageError(
            f"{robot.name} is saved for UDP alone, which asimov cannot check yet: use --no-check"
        )
    options = ConnectionOptions(
        manager=manager_base_url(robot.manager_url),
        credential=check_credential(robot.credential),
        label=default_label(),
        saved_robot=robot.name,
        source="the live check",
        connect_timeout=timeout_s,
        discovery_timeout=timeout_s,
    )
    try:
        async with asyncio.timeout(timeout_s), open_session(options) as session:
            frame = await session.wait_for_telemetry(timeout_s)
            where = session.transport.description
            protocol = session.protocol
    except TimeoutError:
        raise NotReached(
            f"{robot.name}: no state from the robot within {timeout_s:g} s "
            f"(through its manager at {options.manager})"
        ) from None
    return f"{where}: first state #{frame.sequence}, {protocol} protocol"
