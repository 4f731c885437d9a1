"""The start-up shortcuts of asimov_cli.entry change nothing a user sees.

`--version` is answered before Typer loads, and a run that started no command
(`--help`, a usage error) ends without the interpreter's teardown: the output
and the exit code must be the Typer app's own. Timing is bench/startup.py's job.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import typer

from asimov_cli.commands.output import user_errors
from asimov_cli.model.joints import JointLimitError
from asimov_cli.wire.codec import CommandError

APP = "from asimov_cli.commands.app import main; main()"


def run(*args: str, entry: bool) -> subprocess.CompletedProcess[str]:
    """`asimov ARGS` through the console script's entry, or straight through the Typer app."""
    command = ["-m", "asimov_cli"] if entry else ["-c", APP]
    return subprocess.run(
        [sys.executable, *command, *args],
        env={**os.environ, "COLUMNS": "100", "NO_COLOR": "1"},
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


@pytest.mark.parametrize(
    "args",
    [
        ["--version"],
        ["-V"],
        ["--help"],
        ["tail", "--help"],
        [],
        ["bogus"],
        ["tail", "telemetry", "--count", "0"],
        ["--version", "tail"],
    ],
)
def test_entry_prints_and_exits_as_the_typer_app(args: list[str]) -> None:
    quick = run(*args, entry=True)
    app = run(*args, entry=False)
    assert (quick.stdout, quick.stderr, quick.returncode) == (
        app.stdout,
        app.stderr,
        app.returncode,
    )


def test_version_is_the_package_version() -> None:
    from asimov_cli import __version__

    done = run("--version", entry=True)
    assert (done.stdout, done.returncode) == (f"asimov {__version__}\n", 0)


@pytest.mark.parametrize(
    "error", [CommandError("vx out of range"), JointLimitError("joint 3 beyond its limit")]
)
def test_refused_commands_are_usage_errors(
    error: Exception, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(typer.Exit) as done, user_errors():
        raise error
    assert done.value.exit_code == 2
    assert capsys.readouterr().err == f"asimov: error: {error}\n"
