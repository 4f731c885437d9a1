"""`wait_for`: asyncio's wait_for without Python 3.11's lost cancellation.

On Python 3.11, `asyncio.wait_for` returns the result, and the task's
cancellation is lost, when what it awaits finishes in the same loop turn as
the task is cancelled (CPython gh-86296; 3.12 rewrote it on `asyncio.timeout`).
A signal ends a motion command by cancelling it once (commands/signals.py),
and a session's waits finish at every telemetry frame: a Ctrl-C lost there
would let the command go on. `asyncio.timeout` has no such race, so every
bounded wait in asimov goes through this function.
"""

from __future__ import annotations

from collections.abc import Awaitable
from typing import TypeVar

T = TypeVar("T")


async def wait_for(awaitable: Awaitable[T], timeout: float | None) -> T:
    """`await awaitable`, TimeoutError after `timeout` seconds (None: no limit)."""
    import asyncio  # loaded when a command runs, not when its module is imported for --help

    async with asyncio.timeout(timeout):
        return await awaitable
