"""`wait_for` keeps a cancellation that comes in the turn its wait ends (3.11's loses it)."""

from __future__ import annotations

import asyncio

import pytest

from asimov_cli.model.waits import wait_for


async def test_a_cancel_in_the_turn_the_wait_ends_is_not_lost() -> None:
    ended = asyncio.get_running_loop().create_future()
    waiting = asyncio.create_task(wait_for(ended, 10.0))
    await asyncio.sleep(0)  # it is waiting
    ended.set_result("frame")
    waiting.cancel()  # a Ctrl-C in the same turn (asyncio.wait_for on 3.11 returns "frame")
    with pytest.raises(asyncio.CancelledError):
        await waiting


async def test_it_returns_what_it_awaited_or_times_out() -> None:
    assert await wait_for(asyncio.sleep(0, "state"), 1.0) == "state"
    assert await wait_for(asyncio.sleep(0, "state"), None) == "state"
    with pytest.raises(TimeoutError):
        await wait_for(asyncio.Event().wait(), 0.01)


async def test_a_timeout_cancels_what_it_awaited() -> None:
    inner = asyncio.create_task(asyncio.Event().wait())
    with pytest.raises(TimeoutError):
        await wait_for(inner, 0.01)
    assert inner.cancelled()
