"""The root group lists the verbs from asimov_cli.commands.verbs and loads each when it is used.

The table stands in for the verbs' own help in `asimov --help`, so it must say
what they say: each row is checked against the command its module builds, and
the whole root help against the one drawn with every verb loaded.
"""

from __future__ import annotations

import inspect

import pytest
import typer.main
from cli_helpers import Run
from typer._click import Command, Context
from typer.core import TyperGroup

from asimov_cli.commands.app import app
from asimov_cli.commands.lazy_verbs import LazyVerbGroup
from asimov_cli.commands.verbs import VERBS, Verb


def root() -> tuple[LazyVerbGroup, Context]:
    """A fresh root group, as `asimov` builds it, and a context for it (nothing loaded yet)."""
    group = typer.main.get_command(app)
    assert isinstance(group, LazyVerbGroup)
    return group, group.make_context("asimov", [], resilient_parsing=True)


def first_paragraph(command: Command) -> str:
    return inspect.cleandoc(command.help or "").split("\n\n")[0]


@pytest.mark.parametrize("verb", VERBS, ids=[verb.name for verb in VERBS])
def test_each_row_says_what_its_command_says(verb: Verb) -> None:
    group, ctx = root()
    command = group.get_command(ctx, verb.name)
    assert command is not None and command.name == verb.name
    assert command.short_help is None, "a short_help would replace the summary: put it in the row"
    assert verb.summary == first_paragraph(command), (
        f"asimov_cli/commands/verbs.py: the row of {verb.name!r} is not its help's first paragraph"
    )
    assert (getattr(command, "rich_help_panel", None) or None) == verb.panel
    assert not command.hidden and not command.deprecated


def test_root_help_is_the_one_drawn_with_every_verb_loaded(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COLUMNS", "100")
    lazy, lazy_ctx = root()
    lazy.format_help(lazy_ctx, lazy_ctx.make_formatter())
    from_table = capsys.readouterr().out

    loaded, loaded_ctx = root()
    for name in loaded.list_commands(loaded_ctx):
        assert loaded.get_command(loaded_ctx, name) is not None
    loaded.format_help(loaded_ctx, loaded_ctx.make_formatter())
    assert from_table == capsys.readouterr().out
    assert all(f"│ {verb.name} " in from_table for verb in VERBS)


def test_the_verbs_are_listed_in_table_order_and_each_loads_as_its_own_command() -> None:
    group, ctx = root()
    assert group.list_commands(ctx) == [verb.name for verb in VERBS]
    tail = group.get_command(ctx, "tail")
    assert isinstance(tail, TyperGroup)
    assert tail.list_commands(ctx) == ["telemetry", "events"]
    assert group.get_command(ctx, "nope") is None


def test_a_mistyped_verb_is_still_suggested(run: Run) -> None:
    result = run("stnd")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: No such command 'stnd'. Did you mean 'stand', 'listen'?\n"
    )
