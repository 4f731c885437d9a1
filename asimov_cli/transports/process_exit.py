"""Ending a process that has used the LiveKit SDK without a native crash.

The SDK's native side (Rust, tokio) runs worker threads that call back into
Python. If one of them calls back while the interpreter is finalizing, Python
ends that thread with a forced unwind, which Rust may not unwind through: the
process aborts (SIGABRT, exit -6; "panic in a function that cannot unwind")
after the command has already done its work. Stopping `asimov sim` with a
subscriber in the room did this 5 times in 175 tries on these machines (4 of
them in one run of 35), and in none of 100 tries with this module.

So a process whose native runtime was started leaves with `os._exit` once its
work is done: every room has been left and every command acknowledged before
the command's coroutine returned, so only the interpreter's teardown is
skipped, and no native thread can call into a half-finalized interpreter.
Processes that never loaded the SDK (`--help`, `--sim`) exit normally.

This module does not import livekit: it only looks whether it was loaded.
"""

from __future__ import annotations

import contextlib
import os
import sys
from typing import NoReturn


def native_runtime_started() -> bool:
    """True once the LiveKit SDK's native runtime has been started in this process."""
    module = sys.modules.get("livekit.rtc._ffi_client")
    client = getattr(module, "FfiClient", None)
    return client is not None and getattr(client, "_instance", None) is not None


def _flush_stdio() -> None:
    """Flush stdout and stderr, ignoring a reader that has gone."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            stream.flush()


def exit_process(code: int) -> NoReturn:
    """Leave with `code`: via `os._exit` when the SDK's native runtime runs, else `sys.exit`."""
    if native_runtime_started():
        _flush_stdio()
        os._exit(code)
    sys.exit(code)
