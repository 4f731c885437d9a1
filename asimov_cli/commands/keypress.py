"""Single keys from the terminal while a live view runs ("q to quit"), without Enter.

`quit_key(on_quit)` puts the terminal on stdin in cbreak mode (keys arrive
one by one and are not echoed; Ctrl-C and Ctrl-Z still send their signals)
and calls `on_quit` when `q` or `Q` is typed. The key is read when the event
loop sees stdin readable, so the view keeps refreshing. The terminal's
settings are put back on every way out, an exception or a cancellation
included. Off a terminal it does nothing (Ctrl-C is then the way out).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator

QUIT_KEYS = frozenset(b"qQ")


@contextlib.contextmanager
def quit_key(on_quit: Callable[[], None]) -> Iterator[bool]:
    """While inside, `q` on the terminal calls `on_quit`; yields whether a terminal is read."""
    import asyncio
    import termios
    import tty

    try:
        fd = sys.stdin.fileno()
        interactive = os.isatty(fd)
    except (OSError, ValueError):  # no stdin at all, or one without a descriptor
        interactive = False
    if not interactive:
        yield False
        return
    saved = termios.tcgetattr(fd)
    loop = asyncio.get_running_loop()

    def readable() -> None:
        try:
            keys = os.read(fd, 64)
        except OSError:
            keys = b""
        if not keys:  # the terminal went away: stop reading it
            loop.remove_reader(fd)
        elif any(key in QUIT_KEYS for key in keys):
            on_quit()

    try:
        tty.setcbreak(fd, termios.TCSANOW)
        loop.add_reader(fd, readable)
        yield True
    finally:
        loop.remove_reader(fd)
        with contextlib.suppress(termios.error, OSError):
            termios.tcsetattr(fd, termios.TCSADRAIN, saved)
