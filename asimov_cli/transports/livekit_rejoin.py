"""Joining again after this client lost the room, with a fresh token each try.

A token from a robot's manager is short-lived, and a rejoin with the label of
the first join keeps the session's identity (the manager forms it from the
label), so every try asks the token source again. Tries are spaced out (0.5 s,
then doubling up to 2 s) until `timeout_s` is spent; a refused credential ends
them at once, since no later try can succeed.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Awaitable, Callable

from livekit import rtc

from asimov_cli.session.errors import AuthError, LinkError
from asimov_cli.transports.livekit_connect import connect_room

TokenSource = Callable[[], Awaitable[tuple[str, str]]]
"""Gives (SFU URL, token) for one join; raises AuthError for a refused credential."""

FIRST_RETRY_S = 0.5
MAX_RETRY_S = 2.0

log = logging.getLogger(__name__)


async def rejoin(
    make_room: Callable[[], rtc.Room],
    token_source: TokenSource,
    *,
    timeout_s: float,
    connect_timeout_s: float,
) -> tuple[rtc.Room, str]:
    """A room joined again with a fresh token, and its URL; LinkError once `timeout_s` is spent."""
    deadline = time.monotonic() + timeout_s
    pause = FIRST_RETRY_S
    last = "no try was made"
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            raise LinkError(f"could not join the room again within {timeout_s:g} s ({last})")
        room = make_room()
        try:
            async with asyncio.timeout(left):
                url, token = await token_source()
                await connect_room(room, url, token, min(connect_timeout_s, max(0.1, left)))
            return room, url
        except AuthError:
            raise
        except (LinkError, TimeoutError) as error:
            last = str(error) or "timed out"
            log.info("rejoin failed: %s", last)
            await _leave_quietly(room)
        await asyncio.sleep(min(pause, max(0.0, deadline - time.monotonic())))
        pause = min(pause * 2, MAX_RETRY_S)


async def _leave_quietly(room: rtc.Room) -> None:
    from asimov_cli.transports.livekit_connect import leave_room

    await leave_room(room, timeout=1.0)
