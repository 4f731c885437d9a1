"""The live check of a saved robot before it is saved: `asimov robots add` and `asimov setup`.

A check mints a token through the robot's manager, joins its room and waits for
a first state, all within `timeout_s`; it returns one line saying what it
reached and raises an AsimovError saying what failed. The commands save nothing
when it fails (`asimov setup` asks first). Tests replace `check_saved_robot` on
this module. A robot saved for UDP is checked on its LAN (the version gate,
then a first state on the state port); a hybrid one on both lanes.
"""

from __future__ import annotations

import asyncio
from typing import TYPE_CHECKING

from asimov_cli.access.lanes import implied_mode
from asimov_cli.access.store import SavedRobot
from asimov_cli.session.errors import NotReached, UsageError

if TYPE_CHECKING:
    from asimov_cli.config import ConnectionOptions


async def check_saved_robot(robot: SavedRobot, *, timeout_s: float = 8.0) -> str:
    """Reach `robot` as saved, within `timeout_s`; a one-line description of what answered."""
    from asimov_cli.access.manager import check_credential, default_label, manager_base_url
    from asimov_cli.commands.connection import open_session
    from asimov_cli.config import ConnectionOptions

    mode = robot.mode or implied_mode(robot.udp_host, robot.manager_url)
    missing = robot.missing(mode)
    if missing:
        raise UsageError(f"{robot.name}: mode {mode} needs {missing[0]}, which is not saved")
    signs_in = mode != "udp"
    options = ConnectionOptions(
        mode=mode,
        udp_host=robot.udp_host if mode != "livekit" else None,
        manager=manager_base_url(robot.manager_url) if signs_in and robot.manager_url else None,
        credential=check_credential(robot.credential) if signs_in and robot.credential else None,
        label=default_label() if signs_in else None,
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
            f"{robot.name}: no state from the robot within {timeout_s:g} s ({_route(options)})"
        ) from None
    return f"{where}: first state #{frame.sequence}, {protocol} protocol"


def _route(options: ConnectionOptions) -> str:
    if options.mode == "udp":
        return f"over UDP at {options.udp_host}"
    if options.mode == "hybrid":
        return f"over UDP at {options.udp_host}, with its manager at {options.manager}"
    return f"through its manager at {options.manager}"
