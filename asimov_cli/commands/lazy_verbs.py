"""The root group: it lists the verbs from a table and loads a verb's module when it is used.

Importing every verb and building its Typer command was the part of `asimov
--help` that grew with each verb: 2 to 4 ms of CPU a verb (bench/help_cost.py).
Now the root help draws its Commands panel from asimov_cli.commands.verbs, and
a verb's module is imported, registered and built the first time Click asks
for that command by name: to run it, to show its `--help`, or to complete its
words when Typer answers a TAB. Listing (`asimov --help`, `asimov` alone) asks
for none.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, MutableMapping
from typing import TYPE_CHECKING, Any

import typer
import typer.main
from typer.core import TyperCommand, TyperGroup

from asimov_cli.commands.help_classes import Command, Group
from asimov_cli.commands.verbs import VERBS, Verb

if TYPE_CHECKING:
    from collections.abc import Callable

    from typer._click import Command as ClickCommand
    from typer._click import Context, HelpFormatter
    from typer.core import MarkupMode


class VerbCommands(MutableMapping[str, "ClickCommand"]):
    """The group's `commands`: every verb's name at once, its command built on first use."""

    def __init__(
        self,
        verbs: tuple[Verb, ...],
        load: Callable[[Verb], ClickCommand],
        given: dict[str, ClickCommand],
    ) -> None:
        self._verbs = {verb.name: verb for verb in verbs}
        self._load = load
        self._built: dict[str, ClickCommand] = dict(given)

    def __getitem__(self, name: str) -> ClickCommand:
        if name not in self._built:
            self._built[name] = self._load(self._verbs[name])  # KeyError: no such verb
        return self._built[name]

    def __setitem__(self, name: str, command: ClickCommand) -> None:
        self._built[name] = command

    def __delitem__(self, name: str) -> None:
        self._verbs.pop(name, None)
        self._built.pop(name, None)

    def __iter__(self) -> Iterator[str]:
        return iter(dict.fromkeys([*self._verbs, *self._built]))

    def __len__(self) -> int:
        return len(self._verbs.keys() | self._built.keys())

    def listed(self, name: str) -> ClickCommand | None:
        """What help lists for `name`: the built command, or one made from its table row."""
        if name in self._built:
            return self._built[name]
        verb = self._verbs.get(name)
        if verb is None:
            return None
        return TyperCommand(verb.name, help=verb.summary, rich_help_panel=verb.panel)


class LazyVerbGroup(Group):
    """A Typer group whose commands are the rows of `verbs`, each imported when first used."""

    verbs: tuple[Verb, ...] = VERBS

    def __init__(self, **attrs: Any) -> None:
        super().__init__(**attrs)
        self.commands = VerbCommands(self.verbs, self._build, given=dict(self.commands))
        self._listing = False

    def list_commands(self, ctx: Context) -> list[str]:
        """The verbs' names in table order, without loading any."""
        return list(self.commands)

    def get_command(self, ctx: Context, cmd_name: str) -> ClickCommand | None:
        """The command `cmd_name`, built now if need be; while help lists them, the table row."""
        if self._listing and isinstance(self.commands, VerbCommands):
            return self.commands.listed(cmd_name)
        return self.commands.get(cmd_name)

    def format_help(self, ctx: Context, formatter: HelpFormatter) -> None:
        """The group's help, its Commands panel made from the table (no verb is loaded)."""
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False

    def _build(self, verb: Verb) -> ClickCommand:
        return build_verb(
            verb, rich_markup_mode=self.rich_markup_mode, suggest_commands=self.suggest_commands
        )


def build_verb(verb: Verb, *, rich_markup_mode: MarkupMode, suggest_commands: bool) -> ClickCommand:
    """Import `verb.module`, let it register on a Typer app of its own, and build its command.

    The command is built as Typer builds a root app's sub-commands (the same
    markup mode and suggestions), with the classes of help_classes wherever the
    verb chose none.
    """
    register: Callable[[typer.Typer], None] = importlib.import_module(verb.module).register
    holder = typer.Typer(
        rich_markup_mode=rich_markup_mode, suggest_commands=suggest_commands, add_completion=False
    )
    register(holder)
    _default_classes(holder)
    commands = typer.main.get_group(holder).commands
    if list(commands) != [verb.name]:  # a wiring bug: the table and the module disagree
        raise RuntimeError(f"{verb.module}.register added {list(commands)}, not [{verb.name!r}]")
    return commands[verb.name]


def _default_classes(app: typer.Typer) -> None:
    for command in app.registered_commands:
        if command.cls in (None, TyperCommand):  # Typer's default: the verb chose none
            command.cls = Command
    for group in app.registered_groups:
        if typer.main.solve_typer_info_defaults(group).cls in (None, TyperGroup):
            group.cls = Group
        if group.typer_instance is not None:
            _default_classes(group.typer_instance)
