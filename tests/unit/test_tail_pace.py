"""Which frames `tail telemetry` prints: ~10 lines a second (newest first), every Nth, or all.

`LinePace` is fed arrival times by hand (its clock is the caller's), with a
held frame taken when it falls due before the next arrival, as `paced` does.
`paced` itself runs on a real stream.
"""

from __future__ import annotations

import asyncio
import itertools
import random
from collections.abc import AsyncIterator, Sequence

import pytest

from asimov_cli.commands.tail_pace import LINE_INTERVAL_S, EveryNth, LinePace, paced
from asimov_cli.session.errors import LinkError


def lines_at(arrivals: Sequence[float], pace: LinePace[int]) -> list[tuple[float, int]]:
    """(when printed, which) for items 0.. arriving at `arrivals`, the last held one taken."""
    printed: list[tuple[float, int]] = []
    for index, at in enumerate(arrivals):
        due = pace.due()
        if due is not None and due < at:
            held = pace.take(due)
            assert held is not None
            printed.append((due, held))
        shown = pace.offer(index, at)
        if shown is not None:
            printed.append((at, shown))
    due = pace.due()
    if due is not None:
        printed.append((due, pace.take(due) or 0))
    return printed


def test_a_10_hz_stream_with_jitter_has_every_frame_printed() -> None:
    rng = random.Random(4)
    arrivals = [0.1 * i + rng.uniform(-0.04, 0.04) for i in range(600)]
    pace: LinePace[int] = LinePace()
    printed = lines_at(sorted(arrivals), pace)
    assert [item for _, item in printed] == list(range(600))
    assert pace.thinned == 0


def test_a_10_hz_robot_whose_clock_runs_fast_loses_no_line() -> None:
    pace: LinePace[int] = LinePace()
    printed = lines_at([0.1 / 1.04 * i for i in range(3000)], pace)  # 4 % fast, 5 minutes
    assert len(printed) == 3000 and pace.thinned == 0


def test_a_200_hz_stream_prints_about_10_lines_a_second_each_the_newest() -> None:
    arrivals = [0.005 * i for i in range(2000)]  # 10 s
    pace: LinePace[int] = LinePace()
    printed = lines_at(arrivals, pace)
    assert len(printed) <= 10.0 / LINE_INTERVAL_S + 2
    assert len(printed) >= 95
    for when, item in printed:
        newest = max(i for i, at in enumerate(arrivals) if at <= when)
        assert item == newest  # never an older frame than the latest that had arrived
    assert printed[-1][1] == 1999  # the last frame before the silence is shown
    assert pace.thinned == 2000 - len(printed)
    gaps = [b[0] - a[0] for a, b in itertools.pairwise(printed[1:])]
    assert min(gaps) >= LINE_INTERVAL_S - 0.005  # one frame's spacing of slack


def test_every_nth_prints_the_first_and_every_nth_after_it() -> None:
    pace: EveryNth[int] = EveryNth(20)
    shown = [item for item in range(100) if pace.offer(item, 0.0) is not None]
    assert shown == [0, 20, 40, 60, 80]
    assert pace.thinned == 95 and pace.due() is None
    assert [i for i in range(3) if EveryNth[int](1).offer(i, 0.0) is not None] == [0, 1, 2]
    with pytest.raises(ValueError, match="at least 1"):
        EveryNth(0)


async def at_200_hz(count: int, then: BaseException | None = None) -> AsyncIterator[int]:
    for item in range(count):
        yield item
        await asyncio.sleep(0.005)
    if then is not None:
        raise then
    await asyncio.sleep(0.3)  # silent before it ends: the held frame is due meanwhile


async def test_paced_sees_every_item_prints_few_and_ends_with_the_newest() -> None:
    seen: list[int] = []
    notes: list[str] = []
    note = lambda: notes.append("x")  # noqa: E731
    stream = paced(at_200_hz(100), LinePace(), seen=seen.append, first_thinned=note)
    shown = [item async for item in stream]
    assert seen == list(range(100))
    assert shown[0] == 0 and shown[-1] == 99
    assert shown == sorted(shown) and len(shown) < 20
    assert notes == ["x"]  # once


async def test_paced_gives_the_held_item_before_the_streams_error() -> None:
    shown: list[int] = []
    with pytest.raises(LinkError, match="gone"):
        async for item in paced(at_200_hz(3, LinkError("gone")), LinePace()):
            shown.append(item)
    assert shown[-1] == 2


async def test_paced_every_nth_holds_nothing() -> None:
    assert [item async for item in paced(at_200_hz(45), EveryNth(20))] == [0, 20, 40]
