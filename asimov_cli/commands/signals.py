"""Running a motion command so that every signal that ends it still lets it stop the robot.

`run_motion(coro)` runs the command's coroutine with handlers for SIGINT
(Ctrl-C), SIGTERM and SIGHUP (a closed terminal). The first of them cancels
the coroutine, whose cleanup (a zero velocity, or STAND after a trajectory)
then runs to the end; further signals are ignored while it does, so an
impatient second Ctrl-C cannot cut the final zero short (it is bounded by its
own deadline). The exit code is 128 + the signal: 130, 143 and 129.

A command that keeps the robot moving (walk, a streamed trajectory) passes
`suspend_stops=True`: SIGTSTP (Ctrl-Z, `kill -TSTP`) is then one more of
these signals. The motion ends as on Ctrl-C and the command exits 148 at
once rather than stopping: a process frozen by job control would keep its
robot session open with nobody watching, and `fg` could only end it anyway.

The reading verbs (tail, record, stats) run this way too: their cleanup
finishes a `--record` file, which a default SIGTERM would cut short. They
keep the default suspend, as do the one-shot verbs (stand, stop, damp).
"""

from __future__ import annotations

import signal
from collections.abc import Coroutine
from typing import Any, TypeVar

from asimov_cli.commands.output import run_async
from asimov_cli.session.errors import Interrupted

T = TypeVar("T")

MOTION_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
SUSPEND_SIGNALS = (signal.SIGTSTP,)


_received: list[int] = []


def signal_received() -> int | None:
    """The signal that is ending the running motion command, if any."""
    return _received[0] if _received else None


def exit_code_for(error: BaseException) -> int:
    """The exit code `error` will end the command with (for a summary printed before it)."""
    import asyncio  # asyncio loads when a command runs, not for `asimov --help`

    if isinstance(error, asyncio.CancelledError | KeyboardInterrupt):
        signum = signal_received()
        return 128 + (signum if signum is not None else signal.SIGINT)
    code = getattr(error, "exit_code", 1)
    return code if isinstance(code, int) else 1


def run_motion(coro: Coroutine[Any, Any, T], *, suspend_stops: bool = False) -> T:
    """Run a motion command's coroutine; a signal cancels it once and ends in Interrupted.

    With `suspend_stops`, SIGTSTP does too (exit 148) instead of freezing a moving command.
    """
    signals = MOTION_SIGNALS + SUSPEND_SIGNALS if suspend_stops else MOTION_SIGNALS
    return run_async(_guarded(coro, signals))


async def _guarded(coro: Coroutine[Any, Any, T], signals: tuple[int, ...]) -> T:
    import asyncio

    loop = asyncio.get_running_loop()
    task = asyncio.current_task()
    assert task is not None
    received = _received
    received.clear()

    def on_signal(signum: int) -> None:
        if not received:
            received.append(signum)
            task.cancel()

    for signum in signals:
        loop.add_signal_handler(signum, on_signal, signum)
    try:
        return await coro
    except asyncio.CancelledError:
        if received:
            raise Interrupted(received[0]) from None
        raise
    finally:
        for signum in signals:
            loop.remove_signal_handler(signum)
