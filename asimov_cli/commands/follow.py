"""Following a stream for a command: first-item timeout, gaps, and undecodable payloads.

`follow` emits items until a count, raises NotReached when the first never
comes, waits out a silent link with a warning (a restarted robot is picked up
again), gives up after a gap timeout, and reports on stderr what the session
could not decode.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncGenerator, AsyncIterator, Callable
from typing import Generic, TypeVar, cast

from asimov_cli.commands.output import warn
from asimov_cli.session.errors import LinkError, NotReached
from asimov_cli.wire.codec import DecodeStats

T = TypeVar("T")


async def follow(
    stream: AsyncIterator[T],
    emit: Callable[[T], None],
    limit: int | None,
    first_timeout: float,
    gaps: Gaps | None,
    what: str,
    notice: Undecodable,
    keep: Callable[[T], bool] = lambda item: True,
    ended: Callable[[], bool] = lambda: False,
) -> None:
    """Emit kept items until `limit`; NotReached if none arrives in time, LinkError on a gap.

    A stream that stops because its source `ended()` (a replayed recording is
    over) ends the command normally, or with NotReached if it held nothing.
    Payloads the session could not decode are counted there and reported here, on stderr.
    """
    async with notice.watching():
        shown = received = 0
        async with contextlib.aclosing(cast(AsyncGenerator[T, None], stream)) as items:
            while limit is None or shown < limit:
                try:
                    if received == 0 or gaps is None:
                        async with asyncio.timeout(first_timeout if received == 0 else None):
                            item = await anext(items)
                    else:
                        item = await gaps.next(items, what)
                except TimeoutError:
                    if received == 0:
                        raise NotReached(
                            f"no {what} within {first_timeout:g} s{notice.detail()}"
                        ) from None
                    raise
                except StopAsyncIteration:
                    if not ended():
                        raise LinkError(f"the link closed while following {what}") from None
                    if received == 0:
                        raise NotReached(f"the recording holds no {what}") from None
                    return
                received += 1
                if keep(item):
                    emit(item)
                    shown += 1


class Undecodable:
    """Tells the user on stderr about payloads the session could not decode (every 5 s at most)."""

    def __init__(self, stats: DecodeStats, what: str) -> None:
        self.stats = stats
        self.what = what
        self.reported = 0

    @contextlib.asynccontextmanager
    async def watching(self) -> AsyncIterator[None]:
        """Report every 5 s while the block runs, and once more at its end."""

        async def watch() -> None:
            while True:
                await asyncio.sleep(5.0)
                self.report()

        watcher = asyncio.create_task(watch())
        try:
            yield
        finally:
            watcher.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await watcher
            self.report()

    def report(self) -> None:
        bad = self.stats.bad
        if bad > self.reported:
            warn(
                f"skipped {bad - self.reported} undecodable {self.what} payload(s) "
                f"(last: {self.stats.last_error})"
            )
            self.reported = bad

    def detail(self) -> str:
        if not self.stats.bad:
            return ""
        return f"; {self.stats.bad} payload(s) could not be decoded (last: {self.stats.last_error})"


class Gaps:
    """Waits out a silent stream: a warning after `warn_after`, an error after `give_up_after`."""

    def __init__(self, warn_after: float, give_up_after: float) -> None:
        self.warn_after = min(warn_after, give_up_after)
        self.give_up_after = give_up_after

    async def next(self, items: AsyncGenerator[T, None], what: str) -> T:
        # Wait on a task, never cancel the generator's own await: a cancelled
        # async generator is finished for good, and the stream must go on.
        loop = asyncio.get_running_loop()
        started = loop.time()
        pending = asyncio.ensure_future(anext(items))
        try:
            done, _ = await asyncio.wait({pending}, timeout=self.warn_after)
            if not done:
                warn(f"no {what} for {self.warn_after:g} s (link lost); waiting — Ctrl-C to stop")
                rest = self.give_up_after - self.warn_after
                done, _ = await asyncio.wait({pending}, timeout=rest)
                if not done:
                    raise LinkError(
                        f"{what} stopped: nothing for {self.give_up_after:g} s (link lost)"
                    )
                if pending.exception() is None:
                    warn(f"{what} resumed after {loop.time() - started:.1f} s")
            return pending.result()
        finally:
            if not pending.done():
                # The generator must be idle before anyone closes it.
                pending.cancel()
                await asyncio.wait({pending})


class TimedReads(Generic[T]):
    """A stream read with timeouts that do not end it (`diag`, `stats`).

    A timeout leaves the read pending (cancelling an async generator's await
    would finish it for good); the next call goes on waiting for it. Leaving
    the block closes the stream.
    """

    def __init__(self, stream: AsyncIterator[T]) -> None:
        self._stream = cast(AsyncGenerator[T, None], stream)
        self._pending: asyncio.Future[T] | None = None
        self.ended = False

    async def __aenter__(self) -> TimedReads[T]:
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        if self._pending is not None and not self._pending.done():
            self._pending.cancel()  # the generator must be idle before it is closed
            await asyncio.wait({self._pending})
        await self._stream.aclose()

    async def within(self, timeout: float | None) -> T | None:
        """The next item, or None when none came within `timeout` s or the stream `ended`.

        `timeout` None waits as long as it takes. The stream's own errors (a lost link)
        are raised.
        """
        if self._pending is None:
            self._pending = asyncio.ensure_future(anext(self._stream))
        wait_s = None if timeout is None else max(0.0, timeout)
        done, _ = await asyncio.wait({self._pending}, timeout=wait_s)
        if not done:
            return None
        finished, self._pending = self._pending, None
        try:
            return finished.result()
        except StopAsyncIteration:
            self.ended = True
            return None
