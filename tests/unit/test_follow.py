"""The stream-following rules shared by the tail commands: gaps, resumption, decode notices."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncGenerator

import pytest

from asimov_cli.commands.follow import Gaps, Undecodable, follow
from asimov_cli.session.errors import LinkError, NotReached
from asimov_cli.wire.codec import DecodeStats, decode_telemetry


async def items_with_pause(pause: float) -> AsyncGenerator[int, None]:
    yield 1
    await asyncio.sleep(pause)
    yield 2
    yield 3


async def test_a_gap_longer_than_the_warning_is_waited_out_and_resumes(
    capsys: pytest.CaptureFixture[str],
) -> None:
    shown: list[int] = []
    notice = Undecodable(DecodeStats(), "telemetry")
    await follow(items_with_pause(0.4), shown.append, 3, 5.0, Gaps(0.1, 5.0), "telemetry", notice)
    assert shown == [1, 2, 3]
    lines = capsys.readouterr().err.splitlines()
    assert (
        lines[0] == "asimov: warning: no telemetry for 0.1 s (link lost); waiting — Ctrl-C to stop"
    )
    assert lines[1].startswith("asimov: warning: telemetry resumed after 0.")


async def test_a_gap_past_the_give_up_time_is_a_lost_link() -> None:
    notice = Undecodable(DecodeStats(), "telemetry")
    with pytest.raises(LinkError, match=r"telemetry stopped: nothing for 0\.3 s"):
        await follow(items_with_pause(30), print, None, 5.0, Gaps(0.1, 0.3), "telemetry", notice)


async def nothing() -> AsyncGenerator[int, None]:
    await asyncio.sleep(30)
    yield 0


async def test_no_first_item_is_not_reached_with_the_decode_failures() -> None:
    stats = DecodeStats()
    decode_telemetry(b"\x0a\xff", stats)
    with pytest.raises(NotReached, match=r"no telemetry within 0\.2 s; 1 payload\(s\) could not"):
        await follow(nothing(), print, 1, 0.2, Gaps(1, 2), "telemetry", Undecodable(stats, "x"))
