"""`--help` shows a flag as a flag: no value placeholder after it; the count -v as `-v/-vv`.

Every command of the real tree is checked, each option row as the user reads it,
so a new verb's flags are covered as soon as it is in the verbs' table.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator

import pytest
import typer.main
from cli_helpers import FAST, Run
from typer._click import Command, Context
from typer.core import TyperGroup, TyperOption

from asimov_cli.commands.app import app


def walk(command: Command, ctx: Context, path: tuple[str, ...]) -> Iterator[tuple[str, ...]]:
    yield path
    if isinstance(command, TyperGroup):
        for name in command.list_commands(ctx):
            child = command.get_command(ctx, name)
            assert child is not None
            with child.make_context(name, [], parent=ctx, resilient_parsing=True) as child_ctx:
                yield from walk(child, child_ctx, (*path, name))


def command_paths() -> list[tuple[str, ...]]:
    """Every command's words after `asimov` (the root's: none), from the real app."""
    command = typer.main.get_command(app)
    with command.make_context("asimov", [], resilient_parsing=True) as ctx:
        return list(walk(command, ctx, ()))


def flags_of(path: tuple[str, ...]) -> list[TyperOption]:
    """The shown options of `asimov PATH` that take no value: flags and counts."""
    command = typer.main.get_command(app)
    with command.make_context("asimov", [], resilient_parsing=True) as ctx:
        for name in path:
            assert isinstance(command, TyperGroup)
            child = command.get_command(ctx, name)
            assert child is not None
            ctx = child.make_context(name, [], parent=ctx, resilient_parsing=True)
            command = child
        params = command.get_params(ctx)
    return [
        p for p in params if isinstance(p, TyperOption) and not p.hidden and (p.is_flag or p.count)
    ]


def row_start(option: TyperOption) -> list[str]:
    """The words a flag's row must begin with: its names, column by column, then its help."""

    def column(names: list[str], long: bool) -> str:
        return ",".join(name for name in names if ("--" in name) == long)

    columns = [
        column(option.opts, long=True),
        column(option.opts, long=False),
        column(option.secondary_opts, long=True),
        column(option.secondary_opts, long=False),
    ]
    repeat = ["-v/-vv"] if option.count else []
    return ["│", *filter(None, columns), *repeat, *(option.help or "").split()[:1]]


PATHS = command_paths()


def test_the_walk_reaches_every_command() -> None:
    assert () in PATHS and ("stand",) in PATHS and ("tail", "events") in PATHS


@pytest.mark.parametrize("path", PATHS, ids=[" ".join(path) or "asimov" for path in PATHS])
def test_no_flag_shows_a_value_placeholder(run: Run, path: tuple[str, ...]) -> None:
    result = run(*path, "--help", env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.stderr
    rows = [line.split() for line in result.stdout.splitlines()]
    flags = flags_of(path)
    assert flags, "every command has --help at least"
    for option in flags:
        expected = row_start(option)
        matching = [row for row in rows if row[: len(expected)] == expected]
        seen = [" ".join(row) for row in rows if row[1:2] == expected[1:2]]
        assert matching, f"asimov {' '.join(path)} --help: {option.opts} reads {seen}"


def test_the_count_shows_how_it_repeats(run: Run) -> None:
    result = run("--help", env={"COLUMNS": "200"})
    rows = [line.split() for line in result.stdout.splitlines()]
    assert ["│", "--verbose", "-v", "-v/-vv", "Log", "more"] in [row[:6] for row in rows]


@pytest.mark.parametrize(
    ("verbosity", "level"),
    [((), logging.WARNING), (("-v",), logging.INFO), (("-vv",), logging.DEBUG)],
)
def test_the_count_still_counts(run: Run, verbosity: tuple[str, ...], level: int) -> None:
    result = run(*verbosity, *FAST, "stop", "--json")
    assert result.exit_code == 0, result.stderr
    assert logging.getLogger().level == level
