"""Writes asimov_cli/completion/tree.py: the real Typer app's command tree, for fast TAB.

Run by scripts/gen-completions (`python -m asimov_cli.commands.completion_export [FILE]`).
It walks the commands as Click's completion sees them (contexts made leniently,
each command's own parser) and records what `asimov_cli.completion.engine` needs
to answer exactly as Typer would: names, option tables, flags, choices, the
values of `StaticValues` completions, and help text in the form Typer's zsh and
fish formatters hand to Rich. Whatever the engine does not model is marked, so
it lets Typer answer those.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from inspect import getclosurevars, unwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
import typer.main
from typer._click import Command, Context, Parameter
from typer._param_types import choice_as_str
from typer.core import TyperArgument, TyperGroup, TyperOption

from asimov_cli.completion.engine import NO_SHELL_DETECTION, zsh_escape
from asimov_cli.completion.values import StaticValues

if TYPE_CHECKING:
    from asimov_cli.completion.engine import Node, Param, Values

TREE_FILE = Path(__file__).resolve().parents[1] / "completion" / "tree.py"
PROG_NAME = "asimov"

_HEADER = '''"""The command tree that TAB completion answers from without importing Typer.

GENERATED from asimov_cli.commands.app by scripts/gen-completions.
Do not edit: run scripts/gen-completions after changing a command, an option or a
help text; tests/cli/test_completions.py fails until then.
"""

from __future__ import annotations

# `typing` is not loaded at start-up otherwise; mypy reads this name, not its value.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from asimov_cli.completion.engine import Node

ROOT: Node = '''


def build_tree(app: typer.Typer) -> Node:
    """The tree of `app` as `asimov_cli.completion.engine` reads it."""
    command = typer.main.get_command(app)
    with lenient_context(command, PROG_NAME, None) as ctx:
        return _node(command, ctx, PROG_NAME)


@contextmanager
def lenient_context(command: Command, name: str, parent: Context | None) -> Iterator[Context]:
    """A context as Click's completion (and --help) makes one: no prompts, no errors."""
    # Callbacks see resilient_parsing, so they neither prompt nor fail.
    with command.make_context(name, [], parent=parent, resilient_parsing=True) as ctx:
        yield ctx


def _node(command: Command, ctx: Context, name: str) -> Node:
    group = isinstance(command, TyperGroup)
    params = command.get_params(ctx)
    parser = command.make_parser(ctx)
    # Sorted: Click's order here depends on string hashing (see `_name_help_option`).
    long = {opt: params.index(parser._long_opt[opt].obj) for opt in sorted(parser._long_opt)}
    short = {opt: params.index(parser._short_opt[opt].obj) for opt in sorted(parser._short_opt)}
    takes_value = {
        params.index(option.obj)
        for option in (*parser._long_opt.values(), *parser._short_opt.values())
        if option.takes_value
    }
    help_option = command.get_help_option(ctx)
    records = [_param(param, i in takes_value) for i, param in enumerate(params)]
    if help_option is not None:
        _name_help_option(records[params.index(help_option)], command, ctx)
    help_text = None if ctx.parent is None else command.get_short_help_str()
    children: list[Node] = []
    if isinstance(command, TyperGroup):
        for child_name in command.list_commands(ctx):
            child = command.get_command(ctx, child_name)
            if child is not None:
                with lenient_context(child, child_name, ctx) as child_ctx:
                    children.append(_node(child, child_ctx, child_name))
    return {
        "name": name,
        "group": group,
        "hidden": command.hidden,
        "supported": _parsed_as_modelled(command, ctx, parser._opt_prefixes, records),
        "zsh_help": zsh_escape(help_text) if help_text else None,
        "fish_help": re.sub(r"\s", " ", help_text) if help_text else None,
        "params": records,
        "long": long,
        "short": short,
        "commands": children,
    }


def _parsed_as_modelled(
    command: Command, ctx: Context, prefixes: set[str], params: list[Param]
) -> bool:
    """True when Click parses this command the way the engine replays it."""
    group = isinstance(command, TyperGroup)
    return (
        ctx.allow_interspersed_args is not group
        and not ctx.ignore_unknown_options
        and ctx.token_normalize_func is None
        and prefixes == {"-", "--"}
        and not getattr(command, "chain", False)
        and all(p["nargs"] == 1 for p in params if not p["argument"])
        and all(p["nargs"] in (1, -1) for p in params if p["argument"])
        and not (group and any(p["argument"] for p in params))
    )


def _name_help_option(record: Param, command: Command, ctx: Context) -> None:
    """Record what the engine needs to name the help option as Click does in each process.

    Click names it `list(set(ctx.help_option_names) - other params' names)`, so its
    `-h`/`--help` order follows the process's string hashing (PYTHONHASHSEED).
    The tree keeps the inputs, and `opts` in their given order, never this process's.
    """
    removed = [name for param in command.params for name in (*param.opts, *param.secondary_opts)]
    record["opts"] = [name for name in ctx.help_option_names if name not in removed]
    record["help_names"] = list(ctx.help_option_names)
    record["help_removed"] = removed


def _param(param: Parameter, takes_value: bool) -> Param:
    if not isinstance(param, TyperOption | TyperArgument):
        raise TypeError(f"{param.name}: not a Typer parameter ({type(param).__name__})")
    help_text = param.help if isinstance(param, TyperOption) else None
    return {
        "name": param.name or "",
        "argument": isinstance(param, TyperArgument),
        "opts": list(param.opts),
        "secondary_opts": list(param.secondary_opts),
        "flag": isinstance(param, TyperOption) and bool(param.is_flag or param.count),
        "takes_value": takes_value,
        "nargs": param.nargs,
        "multiple": param.multiple,
        "hidden": bool(getattr(param, "hidden", False)),
        "callback": param.callback is not None,
        "zsh_help": zsh_escape(help_text) if help_text else None,
        "fish_help": re.sub(r"\s", " ", help_text) if help_text else None,
        "complete": _values(param),
    }


def _values(param: TyperOption | TyperArgument) -> Values:
    """How the param's value completes, in the order Typer's `shell_complete` checks."""
    custom = param._custom_shell_complete
    if custom is not None:
        static = _static_values(custom)
        if static is None:
            return {"kind": "dynamic"}
        return {"kind": "static", "values": list(static.values)}
    desc = param.type_descriptor
    if desc.is_choice and desc.choices is not None:
        return {
            "kind": "choice",
            "values": [choice_as_str(choice) for choice in desc.choices],
            "case_sensitive": bool(desc.case_sensitive),
        }
    if desc.is_file:
        return {"kind": "file"}
    return {"kind": "none"}


def _static_values(custom: Any) -> StaticValues | None:
    """The StaticValues behind Typer's wrappers of an `autocompletion=` function, if any."""
    try:
        wrapped = getclosurevars(custom).nonlocals.get("autocompletion")
    except TypeError:
        return None
    owner = getattr(unwrap(wrapped), "__self__", None) if wrapped is not None else None
    return owner if isinstance(owner, StaticValues) else None


def render_module(tree: Node) -> str:
    """The source of asimov_cli/completion/tree.py for `tree`."""
    return _HEADER + _literal(tree, 0) + "\n"


def _literal(value: object, depth: int) -> str:
    """`value` as Python source: inline when it fits on its line, else one entry a line."""
    inline = repr(value)
    pad = "    " * (depth + 1)
    if len(inline) + len(pad) <= 96 or not isinstance(value, dict | list) or not value:
        return inline
    if isinstance(value, dict):
        entries = (f"{pad}{key!r}: {_literal(item, depth + 1)},\n" for key, item in value.items())
        return "{\n" + "".join(entries) + "    " * depth + "}"
    return (
        "[\n"
        + "".join(f"{pad}{_literal(item, depth + 1)},\n" for item in value)
        + "    " * depth
        + "]"
    )


def main(argv: list[str]) -> None:
    """Write the tree of the real app to argv[0] (default: asimov_cli/completion/tree.py)."""
    # Typer's test switch changes --install-completion and --show-completion; the
    # tree is what an operator's `asimov` has (the engine defers to Typer when it is set).
    os.environ.pop(NO_SHELL_DETECTION, None)
    from asimov_cli.commands.app import app

    target = Path(argv[0]) if argv else TREE_FILE
    target.write_text(render_module(build_tree(app)), encoding="utf-8")


if __name__ == "__main__":
    main(sys.argv[1:])
