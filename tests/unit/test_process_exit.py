"""How a process that used the LiveKit SDK ends: its code, its output, and no interpreter teardown.

Each case runs in a fresh interpreter. An atexit handler stands for the
teardown: it prints a marker, so its absence shows the teardown was skipped.
Starting the SDK's native runtime needs no server and sends nothing.
"""

from __future__ import annotations

import subprocess
import sys

_SCRIPT = """
import atexit, sys
from asimov_cli.transports.process_exit import exit_process, native_runtime_started
atexit.register(lambda: print("teardown ran", flush=True))
if sys.argv[1] == "sdk":
    from livekit.rtc._ffi_client import FfiClient
    FfiClient.instance
print("started" if native_runtime_started() else "not started")
sys.stdout.write("unflushed output")  # no newline, no flush: exit_process must flush it
exit_process(7)
"""


def _end(kind: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", _SCRIPT, kind],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


def test_after_the_sdk_ran_the_process_skips_teardown_but_keeps_code_and_output() -> None:
    done = _end("sdk")
    assert done.returncode == 7, done.stderr
    assert done.stdout == "started\nunflushed output"
    assert "teardown ran" not in done.stdout


def test_without_the_sdk_the_process_exits_normally() -> None:
    done = _end("plain")
    assert done.returncode == 7, done.stderr
    assert done.stdout == "not started\nunflushed outputteardown ran\n"
