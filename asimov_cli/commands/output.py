"""What the user sees: stdout for results, stderr for everything else, and exit codes.

Machine output (JSON, NDJSON) goes to stdout only, one flushed line at a time
so `asimov tail telemetry --json | jq` is live. Logs, warnings and errors go to
stderr. Colour follows NO_COLOR (https://no-color.org) and Rich's own terminal
detection, so piped output carries no escape codes.

Exit codes: 0 done, 1 error, 2 usage, 3 not reached, 4 cancelled,
130 interrupted (Ctrl-C), 141 stdout closed early (as SIGPIPE would give,
e.g. `asimov tail telemetry --json | head -1`).
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from collections.abc import Coroutine, Iterator
from typing import Any, TypeVar

import typer
from rich.console import Console

from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import AsimovError, UsageError

T = TypeVar("T")

EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141


def no_color() -> bool:
    """True when NO_COLOR is set to anything but the empty string."""
    return bool(os.environ.get("NO_COLOR"))


class _Console(Console):
    # Rich answers a closed pipe with SystemExit(1); let `user_errors` give it 141.
    def on_broken_pipe(self) -> None:
        raise BrokenPipeError


def stdout_console() -> Console:
    """A Rich console on the current stdout for human-readable results (never wraps lines)."""
    return _Console(file=sys.stdout, no_color=no_color(), highlight=False, soft_wrap=True)


def stderr_console() -> Console:
    """A Rich console on the current stderr for progress and notes."""
    return _Console(file=sys.stderr, no_color=no_color(), highlight=False, soft_wrap=True)


def write_line(line: str) -> None:
    """Write one line of machine output to stdout and flush it."""
    stream = sys.stdout
    stream.write(line if line.endswith("\n") else line + "\n")
    stream.flush()


def warn(message: str) -> None:
    """One `asimov: warning: ...` line on stderr (control characters escaped)."""
    print(f"asimov: warning: {escape_control(message)}", file=sys.stderr, flush=True)


def error_line(message: str) -> None:
    """One `asimov: error: ...` line on stderr.

    Messages can quote robot text and participant identities: control and
    format characters are escaped, so the line stays one line and inert.
    """
    print(f"asimov: error: {escape_control(message)}", file=sys.stderr, flush=True)


class _StderrHandler(logging.StreamHandler):  # type: ignore[type-arg]
    # Whatever sys.stderr is when a record is written, not when the handler was made.
    def emit(self, record: logging.LogRecord) -> None:
        self.stream = sys.stderr
        super().emit(record)

    def format(self, record: logging.LogRecord) -> str:
        # Records can quote robot or room text (identities, SDK messages): the
        # message stays one inert line; a traceback keeps its lines, each escaped.
        message = escape_control(record.getMessage())
        record = logging.makeLogRecord({**record.__dict__, "msg": message, "args": None})
        return "\n".join(escape_control(line) for line in super().format(record).split("\n"))


QUIET_LIBRARIES = ("livekit", "textual_image")
"""Libraries whose log shows only with -v (see configure_logging)."""


def configure_logging(verbosity: int) -> None:
    """Log to stderr: warnings by default, -v info, -vv debug.

    The LiveKit SDK logs every retry and refusal of its native side; its errors
    reach the user as one clear line anyway, so its log shows only with -v.
    So does textual-image's: a terminal that does not answer its size query
    gets a warning with a traceback, and the camera panel draws anyway.
    """
    level = {0: logging.WARNING, 1: logging.INFO}.get(verbosity, logging.DEBUG)
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("asimov: %(levelname)s: %(name)s: %(message)s"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)
    for library in QUIET_LIBRARIES:
        logging.getLogger(library).setLevel(logging.CRITICAL if verbosity == 0 else level)


def _silence_stdout() -> None:
    # The reader is gone: point fd 1 at /dev/null so the interpreter's last
    # flush of buffered output cannot print "Exception ignored ... BrokenPipeError".
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _refused_commands() -> tuple[type[Exception], ...]:
    """The errors of a command that the checks refused before it was sent."""
    # Looked up, not imported: `--help` must not pay for loading the codec (protobuf)
    # or the joint table, and a module not loaded cannot have raised its error.
    found = (
        getattr(sys.modules.get(module), name, None)
        for module, name in (
            ("asimov_cli.wire.codec", "CommandError"),
            ("asimov_cli.model.joints", "JointLimitError"),
        )
    )
    return tuple(
        error for error in found if isinstance(error, type) and issubclass(error, Exception)
    )


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn the errors a user can meet into one stderr line and an exit code.

    AsimovError: `asimov: error: <message>`, its exit_code. Ctrl-C: 130, silent.
    Closed stdout: 141, silent. Anything else is a bug and keeps its traceback.
    """
    try:
        yield
    except AsimovError as error:
        if not error.quiet:
            error_line(str(error))
        raise typer.Exit(error.exit_code) from None
    except _refused_commands() as error:
        # A command the checks refused: bad input, and nothing was sent.
        error_line(str(error))
        raise typer.Exit(UsageError.exit_code) from None
    except KeyboardInterrupt:
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except BrokenPipeError:
        _silence_stdout()
        raise typer.Exit(EXIT_BROKEN_PIPE) from None


def run_async(coro: Coroutine[Any, Any, T]) -> T:
    """Run a command's coroutine to the end, mapping its errors as `user_errors` does."""
    with user_errors():
        import asyncio  # here, not at the top: `asimov --help` never needs it

        return asyncio.run(coro)
    raise AssertionError("unreachable")  # pragma: no cover - user_errors always re-raises
