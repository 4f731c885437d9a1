"""The command classes every `asimov` command is built with: flags read as flags in `--help`.

Typer's Rich help puts a type placeholder after every option (`--sim <bool>`,
`--verbose -v <int>`), flags and counts included, though neither takes a value;
its plain help and Click's show none. `Command` and `Group` give each flag the
display Click gives it, wherever the option came from: a verb, the root
callback, or Typer itself (`--help`, `--install-completion`). A count shows how
it is repeated instead (`-v/-vv`). The verbs do not name these classes: the
root group builds every verb with them (asimov_cli.commands.lazy_verbs).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from typer.core import TyperCommand, TyperGroup, TyperOption

if TYPE_CHECKING:
    from typer._click import Context, Parameter


class FlagOption(TyperOption):
    """An option that takes no value (a flag or a count), as `--help` should show it."""

    def display_type_rich(self, ctx: Context) -> str | None:
        """No value placeholder; for a count, the option repeated: `-v/-vv`."""
        if not self.count:
            return None
        short = next((opt for opt in self.opts if len(opt) == 2 and opt[1] != "-"), None)
        return f"{short}/{short}{short[1]}" if short else None


def show_flags_as_flags(params: list[Parameter]) -> list[Parameter]:
    """`params`, each flag and count now a FlagOption (the same objects: parsers hold them)."""
    for param in params:
        if type(param) is TyperOption and (param.is_flag or param.count):
            # Only the help display differs, so the class can change in place: the
            # parameter keeps its identity, which Click's parser and callbacks rely on.
            param.__class__ = FlagOption
    return params


class Command(TyperCommand):
    """A verb: a TyperCommand whose help shows flags without a value."""

    def get_params(self, ctx: Context) -> list[Parameter]:
        """Click's params, and the help option it makes per context, with flags as flags."""
        return show_flags_as_flags(super().get_params(ctx))


class Group(TyperGroup):
    """A group of verbs (`asimov`, `asimov tail`): a TyperGroup whose help shows flags as flags."""

    def get_params(self, ctx: Context) -> list[Parameter]:
        """As Command.get_params."""
        return show_flags_as_flags(super().get_params(ctx))
