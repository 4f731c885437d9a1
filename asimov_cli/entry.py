"""The `asimov` console script (and `python -m asimov_cli`): the quick answers, then Typer.

Operators press TAB constantly, and each TAB runs `asimov` once. Loading Typer
and the verbs costs more than the rest of the run, so two requests are answered
here without them:

- `asimov --version` (or `-V`) as the whole command line;
- a completion request from the scripts in completions/ (`_ASIMOV_COMPLETE=complete_bash`,
  `complete_zsh` or `complete_fish`), answered from the generated command tree
  exactly as Typer would answer it (see asimov_cli.completion.engine).

Everything else, and any completion the tree cannot answer exactly, goes to
`asimov_cli.commands.app.main`. When that ran no command (`--help`, a usage
error), the process ends without the interpreter's teardown of the few hundred
modules Typer and Rich loaded, which costs as much as importing the verbs.
"""

from __future__ import annotations

import contextlib
import os
import sys

from asimov_cli import __version__

# `typing` is not loaded at start-up otherwise; mypy reads this name, not its value.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import NoReturn

COMPLETE_VAR = "_ASIMOV_COMPLETE"  # Typer's name for prog_name "asimov"
VERSION_FLAGS = (["--version"], ["-V"])
EXIT_BROKEN_PIPE = 141


def main() -> NoReturn:
    """Answer `--version` or a completion request directly, or run the Typer app."""
    instruction = os.environ.get(COMPLETE_VAR)
    if instruction:
        answer = fast_completion(instruction)
        if answer is not None:
            _finish(*answer)
    elif sys.argv[1:] in VERSION_FLAGS:
        _finish(f"asimov {__version__}\n", 0)
    from asimov_cli.commands.app import main as run_app

    try:
        run_app()
    except SystemExit as done:
        if isinstance(done.code, int) and _nothing_to_tear_down():
            _quick_exit(done.code)
        raise


def fast_completion(instruction: str) -> tuple[str, int] | None:
    """Typer's output and exit code for this completion request, or None to ask Typer."""
    action, _, shell = instruction.partition("_")
    if action != "complete":
        return None
    from asimov_cli.completion.engine import Unsupported, complete
    from asimov_cli.completion.tree import ROOT

    try:
        text, code = complete(ROOT, shell)
    except Unsupported:
        return None
    return (text, code) if _written_as_typer_would(text) else None


def _written_as_typer_would(text: str) -> bool:
    # Click's echo strips ANSI codes from piped output and re-encodes a
    # misconfigured (ASCII) stdout as UTF-8; plain ASCII, or UTF-8 out, is the same.
    if "\x1b" in text:
        return False
    if text.isascii():
        return True
    encoding = (getattr(sys.stdout, "encoding", None) or "").lower().replace("-", "")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return encoding == "utf8"


def _nothing_to_tear_down() -> bool:
    # asyncio loads only when a command runs its work (commands import it lazily),
    # so without it no session, link, simulator or file of a command was opened.
    import threading

    return "asyncio" not in sys.modules and threading.active_count() == 1


def _quick_exit(code: int) -> NoReturn:
    """End now, as a normal exit would, minus freeing every module: atexit, flush, exit."""
    import atexit

    run_exit_functions = getattr(atexit, "_run_exitfuncs", None)
    if run_exit_functions is None:  # not CPython: let the interpreter end normally
        sys.exit(code)
    run_exit_functions()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)


def _finish(text: str, code: int) -> NoReturn:
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        # As the app does: the reader is gone; no "Exception ignored" at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        code = EXIT_BROKEN_PIPE
    sys.exit(code)
