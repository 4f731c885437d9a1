"""Helpers shared by the CLI tests (fixtures live in conftest.py)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from typer.testing import Result

# Telemetry at 50 Hz keeps the tests short; the link and session do not care.
FAST = ("--sim", "--sim-set", "telemetry_hz=50")

Run = Callable[..., Result]


def ndjson(text: str) -> list[dict[str, object]]:
    """Every stdout line as a JSON object (fails on a line that is not one)."""
    objects = [json.loads(line) for line in text.splitlines()]
    assert all(isinstance(item, dict) for item in objects)
    return objects


def spawn(args: Sequence[str], env: Mapping[str, str] | None = None) -> subprocess.Popen[bytes]:
    """`python -m asimov_cli ARGS` as a child with default Ctrl-C handling.

    A shell's background job ignores SIGINT and children inherit that, so the
    child restores the default before Python starts (which then installs its own).
    """
    return subprocess.Popen(
        [sys.executable, "-m", "asimov_cli", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, **(env or {})},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


@dataclass(frozen=True)
class Signalled:
    """A child that printed NDJSON, got a signal, and ended: what it printed before and after."""

    returncode: int
    before: list[dict[str, object]]
    after: list[dict[str, object]]
    stderr: bytes


def signal_after(args: Sequence[str], lines: int, signum: signal.Signals) -> Signalled:
    """Spawn `asimov ARGS`, read `lines` NDJSON lines, send `signum`, wait (bounded) for the end.

    The child is killed if the test fails on the way, so no process outlives it.
    """
    with spawn(args) as child:
        assert child.stdout is not None
        try:
            before = [json.loads(child.stdout.readline()) for _ in range(lines)]
            child.send_signal(signum)
            out, err = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
    return Signalled(child.returncode, before, ndjson(out.decode()), err)
