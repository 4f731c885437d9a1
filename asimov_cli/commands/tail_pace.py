"""Which telemetry frames `asimov tail telemetry` prints: every one, every Nth, or ~10 a second.

A robot on the UDP lane sends its state at 200 Hz, more lines than anyone
reads. The human view is therefore paced by time (`LinePace`): about ten
lines a second, each the newest frame when it is printed. A frame that
arrives before its line is due is held, and printed when it is due unless a
newer one came first (which then takes its place: the held one is
*thinned*). So a 10 Hz robot still has every frame shown, a frame that
came a little early only a little later, and the last frame before a
silence is always shown. `EveryNth` (`--every N`) prints the first frame
and each Nth after it; `--json` without `--every` prints every frame.

`telemetry_pacing` is the rule of `tail telemetry`'s flags. `paced(stream,
pace)` applies a pace to a stream, waking for held frames when they are due;
it reads the stream with `TimedReads`, so waking never cancels the stream's
own read.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import AsyncIterator, Callable
from typing import TYPE_CHECKING, Generic, TypeVar

from rich.text import Text

from asimov_cli.commands.follow import TimedReads
from asimov_cli.commands.output import stderr_console

if TYPE_CHECKING:
    from asimov_cli.model.state import TelemetryFrame

T = TypeVar("T")

Pacing = Callable[[AsyncIterator["TelemetryFrame"]], AsyncIterator["TelemetryFrame"]]
"""The frames of a telemetry stream that are printed."""

THINNED_NOTE = (
    "telemetry comes faster than 10 Hz: showing about 10 lines a second, the newest frame "
    "each time; --every N or --json for more"
)
"""Said once on stderr when pacing first leaves a frame out (stdout stays the lines only)."""

LINE_INTERVAL_S = 0.095
"""Time between paced lines on average (about 10 a second). A little under 0.1 s, so a 10 Hz
robot whose clock runs a few per cent fast still has each frame shown, never one thinned."""

LINE_TOLERANCE_S = 0.05
"""How much earlier than its turn a line may be printed: a 10 Hz frame that arrives up to
50 ms early (jitter) is printed at once, not held."""


class Pace(Generic[T]):
    """Every item, as it comes (the base: no thinning, nothing held)."""

    thinned = 0
    """Items that will never be printed (a newer one took their place)."""

    def offer(self, item: T, now: float) -> T | None:
        """`item` arrived at loop time `now`: the item to print now, or None (held or thinned)."""
        return item

    def due(self) -> float | None:
        """The loop time at which the held item is to be printed; None when none is held."""
        return None

    def take(self, now: float) -> T | None:
        """The held item, printed at `now` (the stream was silent until it was due, or ended)."""
        return None


class EveryNth(Pace[T]):
    """The first item and every `n`th after it (`--every N`)."""

    def __init__(self, n: int) -> None:
        if n < 1:
            raise ValueError(f"n must be at least 1, got {n}")
        self.n = n
        self._seen = 0
        self.thinned = 0

    def offer(self, item: T, now: float) -> T | None:
        """`item` when it is the first or an `n`th since the last printed."""
        self._seen += 1
        if (self._seen - 1) % self.n == 0:
            return item
        self.thinned += 1
        return None


class LinePace(Pace[T]):
    """About one line per `interval` s, always the newest item; see the module docstring.

    The rule is a virtual schedule (GCRA): each printed line moves the next
    line's time on by `interval` from its own time or from the schedule,
    whichever is later, and an item may be printed up to `tolerance` before
    that time. So over any stretch there are at most its length / `interval`
    lines, plus one.
    """

    def __init__(
        self, interval: float = LINE_INTERVAL_S, tolerance: float = LINE_TOLERANCE_S
    ) -> None:
        self.interval = interval
        self.tolerance = tolerance
        self.thinned = 0
        self._next = -math.inf  # the loop time the next line is scheduled at
        self._held: T | None = None

    def offer(self, item: T, now: float) -> T | None:
        """`item` if its line is due at `now` (the held one is then thinned), else hold it."""
        if self._held is not None:
            self.thinned += 1  # the newer item takes its place, printed or held
            self._held = None
        if now >= self._next - self.tolerance:
            self._printed(now)
            return item
        self._held = item
        return None

    def due(self) -> float | None:
        """When the held item's line is due; None when nothing is held."""
        return None if self._held is None else self._next - self.tolerance

    def take(self, now: float) -> T | None:
        """The held item (its line printed at `now`), or None."""
        held, self._held = self._held, None
        if held is not None:
            self._printed(now)
        return held

    def _printed(self, now: float) -> None:
        self._next = max(self._next, now) + self.interval


async def paced(
    stream: AsyncIterator[T],
    pace: Pace[T],
    *,
    seen: Callable[[T], None] | None = None,
    first_thinned: Callable[[], None] | None = None,
) -> AsyncIterator[T]:
    """The items of `stream` that `pace` lets through, a held one when it is due.

    `seen` is called with every item that arrives, printed or not (the view's
    intervals and losses are the link's, not the lines'); `first_thinned`
    once, when the first item is thinned. When the stream ends, or raises,
    a held item is given first.
    """
    loop = asyncio.get_running_loop()
    noted = False
    async with TimedReads(stream) as reads:
        while True:
            due = pace.due()
            try:
                item = await reads.within(None if due is None else due - loop.time())
            except Exception:
                if (held := pace.take(loop.time())) is not None:
                    yield held
                raise
            if item is None:  # a held item is due, or the stream ended
                if (held := pace.take(loop.time())) is not None:
                    yield held
                if reads.ended:
                    return
                continue
            if seen is not None:
                seen(item)
            shown = pace.offer(item, loop.time())
            if pace.thinned and not noted:
                noted = True
                if first_thinned is not None:
                    first_thinned()
            if shown is not None:
                yield shown


def telemetry_pacing(
    every: int | None, as_json: bool, observe: Callable[[TelemetryFrame], None]
) -> Pacing:
    """Every Nth frame with --every, every frame with --json, else about 10 lines a second.

    `observe` (the human view's) sees every frame that arrives; paced by time,
    the first frame left out is noted on stderr.
    """
    if every is None and as_json:
        return lambda stream: stream
    pace: Pace[TelemetryFrame] = EveryNth(every) if every is not None else LinePace()
    seen = None if as_json else observe
    noted = _note_thinned if every is None else None
    return lambda stream: paced(stream, pace, seen=seen, first_thinned=noted)


def _note_thinned() -> None:
    console = stderr_console()
    console.print(Text(THINNED_NOTE, style="dim"))
    console.file.flush()
