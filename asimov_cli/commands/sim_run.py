"""What every lane of `asimov sim` shares: serving until it is time to leave, `--record`
and `--speaker-log`."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Coroutine
from pathlib import Path
from typing import IO, TYPE_CHECKING, Annotated, Any

import typer

from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.sim import ReceivedCommand


async def serve_until(duration: float | None, *events: Coroutine[Any, Any, object]) -> None:
    """Wait for the first of: `duration` seconds (None: forever), or any of `events`."""
    import asyncio  # here, not at the top: `asimov --help` never needs it

    waits = [asyncio.ensure_future(event) for event in events]
    if duration is not None:
        waits.append(asyncio.ensure_future(asyncio.sleep(duration)))
    try:
        await asyncio.wait(waits, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for wait in waits:
            wait.cancel()
        await asyncio.gather(*waits, return_exceptions=True)


SpeakerLogFile = Annotated[
    Path | None,
    typer.Option(
        "--speaker-log",
        metavar="FILE",
        help="Append what the robot's speaker heard as one JSON line per client audio track "
        "when it ends (- for stdout): its name, duration, seconds of sound, dominant "
        "frequency, rate and channels. Needs a LiveKit room.",
        rich_help_panel="Robot",
    ),
]


def open_record(path: Path | None, option: str = "--record") -> IO[str] | None:
    """A JSON-lines sink: None, stdout for `-`, else the file opened to append (UsageError)."""
    if path is None:
        return None
    if str(path) == "-":
        return sys.stdout
    try:
        return path.open("a", encoding="utf-8")
    except OSError as error:
        raise UsageError(f"cannot write {option} {path}: {error.strerror}") from None


def close_record(sink: IO[str] | None) -> None:
    """Close a sink `open_record` opened (stdout stays open)."""
    if sink is not None and sink is not sys.stdout:
        sink.close()


def recorder(sink: IO[str] | None) -> Callable[[ReceivedCommand], None] | None:
    """What writes each received command to `sink` as one JSON line (None: no sink)."""
    return None if sink is None else lambda received: _write_record(sink, received)


def _write_record(sink: IO[str], received: ReceivedCommand) -> None:
    sink.write(json.dumps(received.as_record(), separators=(",", ":")) + "\n")
    sink.flush()


def say(line: str) -> None:
    """One line of the simulator's own on stderr."""
    print(line, file=sys.stderr, flush=True)
