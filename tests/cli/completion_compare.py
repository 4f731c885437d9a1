"""Answer completion requests both ways in one process: Typer's app, and the fast path.

Run as a script by tests/cli/test_completions.py: reads a JSON list of requests
(each the environment variables of one completion call) on stdin, and prints a
JSON list with, for each, `typer` ([stdout, exit code]) and `fast` ([stdout,
exit code], or null when the fast path hands the request to Typer). One process
answers them all, so hundreds of requests cost one Typer import; both answers
see the same string hashing, as in a real `asimov` process.
"""

from __future__ import annotations

import io
import json
import os
import sys

import typer.main

from asimov_cli.commands.app import app
from asimov_cli.entry import COMPLETE_VAR, fast_completion

# What `app()` runs, built once: building it again for each request is most of the time.
COMMAND = typer.main.get_command(app)


def typer_answer() -> tuple[str, int]:
    """What the Typer app prints and exits with for the request in os.environ."""
    saved = sys.stdout
    out = io.BytesIO()
    sys.stdout = captured = io.TextIOWrapper(out, encoding="utf-8", newline="\n")
    try:
        COMMAND(prog_name="asimov")
        code = 0
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else 1
    finally:
        sys.stdout = saved
    captured.flush()
    return out.getvalue().decode("utf-8"), code


def main() -> None:
    """Answer every request on stdin both ways; print the answers as JSON."""
    requests: list[dict[str, str]] = json.load(sys.stdin)
    base = dict(os.environ)
    answers = []
    for request in requests:
        os.environ.clear()
        os.environ.update(base)
        os.environ.update(request)
        fast = fast_completion(request[COMPLETE_VAR])
        answers.append({"typer": typer_answer(), "fast": fast})
    print(json.dumps(answers))


if __name__ == "__main__":
    main()
