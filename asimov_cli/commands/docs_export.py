"""Writes docs/reference/: every command of the real Typer app, as `asimov --help` shows it.

Run by scripts/gen-docs (`python -m asimov_cli.commands.docs_export [DIR]`). It walks
the commands as `--help` sees them (each command's own Click context) and takes
from each what Typer's help panels print: the help text, the usage line, and per
panel every argument and option with its names, value, default, environment
variable and help. Nothing depends on the terminal's width or on the versions
installed, so the same app always gives the same pages, and
tests/cli/test_docs_reference.py fails when the committed pages differ.
Not imported by `asimov` itself.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from inspect import cleandoc
from pathlib import Path

import typer
import typer.main
from rich.text import Text
from typer._click import Command, Context, Parameter
from typer.core import TyperArgument, TyperGroup, TyperOption

from asimov_cli.commands.completion_export import lenient_context

REFERENCE_DIR = Path(__file__).resolve().parents[2] / "docs" / "reference"
PROG_NAME = "asimov"
INDEX = "README.md"
_GENERATED = (
    "<!-- Generated from asimov_cli.commands.app by scripts/gen-docs. Do not edit: run "
    "scripts/gen-docs after changing a command, an option or a help text. -->"
)
_ARGUMENTS, _OPTIONS, _COMMANDS = "Arguments", "Options", "Commands"


@dataclass(frozen=True)
class ParamDoc:
    """One row of a help panel: an argument or an option."""

    names: tuple[str, ...]
    value: str | None
    help: str
    default: str | None
    envvar: str | None
    required: bool


@dataclass(frozen=True)
class CommandDoc:
    """One command as its `--help` shows it, with the commands under it."""

    path: str
    usage: str
    help: tuple[str, ...]
    panels: tuple[tuple[str, tuple[ParamDoc, ...]], ...]
    commands: tuple[CommandDoc, ...]
    short_help: str
    epilog: tuple[str, ...]

    @property
    def name(self) -> str:
        """The last word of the path: `telemetry` for `asimov tail telemetry`."""
        return self.path.rsplit(" ", 1)[-1]


def describe(app: typer.Typer) -> CommandDoc:
    """The documented tree of `app`, from the root command down."""
    command = typer.main.get_command(app)
    with lenient_context(command, PROG_NAME, None) as ctx:
        return _command(command, ctx)


def _command(command: Command, ctx: Context) -> CommandDoc:
    children: list[CommandDoc] = []
    if isinstance(command, TyperGroup):
        for name in command.list_commands(ctx):
            child = command.get_command(ctx, name)
            if child is not None and not child.hidden:
                with lenient_context(child, name, ctx) as child_ctx:
                    children.append(_command(child, child_ctx))
    paragraphs = _paragraphs(command, command.help or "")
    short = command.short_help or (paragraphs[0] if paragraphs else "")
    return CommandDoc(
        path=ctx.command_path,
        usage=" ".join([ctx.command_path, *command.collect_usage_pieces(ctx)]),
        help=tuple(paragraphs),
        panels=_panels(command, ctx),
        commands=tuple(children),
        short_help=_plain(command, " ".join(short.split())),
        epilog=tuple(_paragraphs(command, command.epilog or "")),
    )


def _paragraphs(command: Command, text: str) -> list[str]:
    """Help text as Typer prints it: up to a `\\f`, in paragraphs, markup rendered."""
    text = cleandoc(text).partition("\f")[0]
    paragraphs = [part.strip() for part in text.split("\n\n") if part.strip()]
    return [_plain(command, part) for part in paragraphs]


def _plain(command: Command, text: str) -> str:
    """`text` as the terminal shows it: Rich markup applied, styles left out."""
    if getattr(command, "rich_markup_mode", None) == "rich":
        return Text.from_markup(text).plain
    return text


def _panels(command: Command, ctx: Context) -> tuple[tuple[str, tuple[ParamDoc, ...]], ...]:
    """Params per help panel, in the order Typer prints the panels."""
    arguments: dict[str, list[ParamDoc]] = {_ARGUMENTS: []}
    options: dict[str, list[ParamDoc]] = {_OPTIONS: []}
    for param in command.get_params(ctx):
        if getattr(param, "hidden", False):
            continue
        if isinstance(param, TyperArgument):
            panel = param.rich_help_panel or _ARGUMENTS
            arguments.setdefault(panel, []).append(_param(command, param, ctx))
        elif isinstance(param, TyperOption):
            panel = param.rich_help_panel or _OPTIONS
            options.setdefault(panel, []).append(_param(command, param, ctx))
        else:
            raise TypeError(f"{param.name}: not a Typer parameter ({type(param).__name__})")
    ordered = [*arguments.items(), *options.items()]
    return tuple((title, tuple(params)) for title, params in ordered if params)


def _param(command: Command, param: TyperOption | TyperArgument, ctx: Context) -> ParamDoc:
    if isinstance(param, TyperArgument):
        names: tuple[str, ...] = (param._rich_display_name(),)
        value = param.display_type_rich(ctx=ctx)
    else:
        # Long names first, as Typer's columns show them (Click's order of -h/--help
        # follows the process's string hashing).
        opts = (*param.opts, *param.secondary_opts)
        names = tuple(sorted(opts, key=lambda opt: not opt.startswith("--")))
        value = _option_value(param, ctx)
    range_str = param._get_number_range_help_str()
    if range_str and value is not None:
        value = f"{value} [{range_str}]"
    help_text = getattr(param, "help", None) or ""
    return ParamDoc(
        names=names,
        value=value,
        help=_plain(command, " ".join(help_text.split())),
        default=_default(param, ctx),
        envvar=_envvar(param, ctx),
        required=param.required,
    )


def _option_value(param: TyperOption, ctx: Context) -> str | None:
    """What follows the option on the command line: nothing for a flag, as Click shows it."""
    if param.count:
        short = min(param.opts, key=len)
        return f"count: {short}, {short}{short[1:]}" if not short.startswith("--") else "count"
    if param.is_flag:
        return None
    return param.display_type_rich(ctx=ctx)


def _default(param: TyperOption | TyperArgument, ctx: Context) -> str | None:
    """The `[default: ...]` Typer appends to the help, without its brackets."""
    value = param._extract_default_help_str(ctx=ctx)
    show_is_str = isinstance(param.show_default, str)
    if not (show_is_str or (value is not None and (param.show_default or ctx.show_default))):
        return None
    shown = param._get_default_string(ctx=ctx, show_default_is_str=show_is_str, default_value=value)
    return shown or None


def _envvar(param: Parameter, ctx: Context) -> str | None:
    """The `[env var: ...]` Typer appends when the option shows its variable."""
    if not getattr(param, "show_envvar", False):
        return None
    envvar = param.envvar
    if envvar is None and getattr(param, "allow_from_autoenv", False) and param.name:
        prefix = getattr(ctx, "auto_envvar_prefix", None)
        envvar = f"{prefix}_{param.name.upper()}" if prefix else None
    if envvar is None:
        return None
    return envvar if isinstance(envvar, str) else ", ".join(envvar)


# ---------------------------------------------------------------------- Markdown


def render_pages(root: CommandDoc) -> dict[str, str]:
    """The reference's files by name: the root's index and a page per top-level command."""
    pages = {INDEX: _root_page(root)}
    for command in root.commands:
        pages[f"{command.name}.md"] = _page(command, 1, root)
    return pages


def _root_page(root: CommandDoc) -> str:
    lines = [_GENERATED, "", f"# `{root.path}`: command reference", ""]
    lines += _body(root, 1, link=lambda child: f"{child.name}.md")
    return "\n".join(lines).rstrip() + "\n"


def _page(command: CommandDoc, level: int, root: CommandDoc) -> str:
    lines = [_GENERATED, "", f"{'#' * level} `{command.path}`", ""]
    lines += _body(command, level, link=lambda child: f"#{slug(child.path)}", root=root)
    for child in command.commands:
        lines += [f"{'#' * (level + 1)} `{child.path}`", ""]
        lines += _body(child, level + 1, link=lambda grandchild: f"#{slug(grandchild.path)}")
    return "\n".join(lines).rstrip() + "\n"


def _body(
    command: CommandDoc,
    level: int,
    *,
    link: Callable[[CommandDoc], str],
    root: CommandDoc | None = None,
) -> list[str]:
    lines: list[str] = []
    for paragraph in command.help:
        lines += [_block(paragraph), ""]
    lines += ["```text", command.usage, "```", ""]
    if root is not None:
        lines += [
            f"The global options of [`{root.path}`]({INDEX}#options) come before `{command.name}`.",
            "",
        ]
    heading = "#" * (level + 1)
    for title, params in command.panels:
        lines += [f"{heading} {_inline(title)}", ""]
        lines += [f"| {'argument' if title == _ARGUMENTS else 'option'} | value | description |"]
        lines += ["|---|---|---|"]
        lines += [_row(param) for param in params]
        lines += [""]
    if command.commands:
        lines += [f"{heading} {_COMMANDS}", "", "| command | description |", "|---|---|"]
        for child in command.commands:
            lines += [f"| [`{child.name}`]({link(child)}) | {_cell(child.short_help)} |"]
        lines += [""]
    for paragraph in command.epilog:
        lines += [_block(paragraph), ""]
    return lines


def _row(param: ParamDoc) -> str:
    names = ", ".join(_code(name) for name in param.names)
    value = _code(param.value) if param.value else ""
    notes = [_cell(param.help)] if param.help else []
    if param.envvar:
        notes.append(f"Environment: {_code(param.envvar)}.")
    if param.default is not None:
        notes.append(f"Default: {_code(param.default)}.")
    if param.required:
        notes.append("Required.")
    return f"| {names} | {value} | {' '.join(notes)} |"


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to dashes."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


_CODE_SPAN = re.compile(r"(`+)(.+?)\1")
_SPECIAL = re.compile(r"[\\*\[\]<>|~&]|(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])")
_BLOCK_START = re.compile(r"^(#|>|[-+*] |\d+[.)] )")


def _inline(text: str, *, in_table: bool = False) -> str:
    """`text` as Markdown that renders as the terminal shows it; `code` spans kept.

    In a table a `|` ends the cell, even in a code span, unless escaped.
    """
    out: list[str] = []
    end = 0
    for span in _CODE_SPAN.finditer(text):
        out.append(_escape(text[end : span.start()]))
        out.append(span.group(0).replace("|", "\\|") if in_table else span.group(0))
        end = span.end()
    out.append(_escape(text[end:]))
    return "".join(out)


def _escape(text: str) -> str:
    return _SPECIAL.sub(lambda match: "\\" + match.group(0), text).replace("`", "\\`")


def _block(paragraph: str) -> str:
    """A help paragraph: lines joined, as Markdown reflows them, unless Click's `\\b` keeps them."""
    if paragraph.startswith("\b"):
        return "```text\n" + paragraph.lstrip("\b\n") + "\n```"
    text = _inline(" ".join(paragraph.split()))
    return "\\" + text if _BLOCK_START.match(text) else text


def _cell(text: str) -> str:
    return _inline(" ".join(text.split()), in_table=True)


def _code(text: str) -> str:
    fence = "``" if "`" in text else "`"
    pad = " " if fence == "``" else ""
    return f"{fence}{pad}{text.replace('|', chr(92) + '|')}{pad}{fence}"


def write_reference(target: Path, pages: dict[str, str]) -> None:
    """Write `pages` into `target`, removing the pages of commands that are gone."""
    target.mkdir(parents=True, exist_ok=True)
    for stale in sorted(target.glob("*.md")):
        if stale.name not in pages:
            stale.unlink()
    for name, text in pages.items():
        (target / name).write_text(text, encoding="utf-8")


def main(argv: list[str]) -> None:
    """Write the reference of the real app into argv[0] (default: docs/reference/)."""
    from asimov_cli.commands.app import app

    target = Path(argv[0]) if argv else REFERENCE_DIR
    write_reference(target, render_pages(describe(app)))


if __name__ == "__main__":
    main(sys.argv[1:])
