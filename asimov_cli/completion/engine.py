"""Typer's TAB completion, answered from the static command tree.

The shell scripts in completions/ run `asimov` with `_ASIMOV_COMPLETE=complete_<shell>`
and the words typed so far. Typer (through its copy of Click) then parses them
leniently to find the command and the parameter being completed, and prints the
candidates. `complete` does the same from `tree.ROOT`, step for step, so its
output is byte-for-byte Typer's. Whatever it does not model exactly (quotes,
`--`, `--opt=value`, unknown options, autocompletion functions that must run) raises
`Unsupported`, and the caller lets Typer answer.
"""

from __future__ import annotations

import os
import re
from collections import deque

# `typing` is not loaded at start-up otherwise; mypy reads this name, not its value.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from typing import Literal, NotRequired, TypedDict

    class Values(TypedDict):
        """How a parameter's value completes: Typer's own order of precedence."""

        kind: Literal["none", "choice", "file", "static", "dynamic"]
        values: NotRequired[list[str]]
        case_sensitive: NotRequired[bool]

    class HelpNames(TypedDict, total=False):
        """Set on the help option only: Click names it `list(set(help_names) - help_removed)`.

        That order changes with the process's string hashing, so `opts` makes it again.
        """

        help_names: list[str]
        help_removed: list[str]

    class Param(HelpNames):
        """One option or argument, as the parser and the completer see it."""

        name: str
        argument: bool
        opts: list[str]
        secondary_opts: list[str]
        flag: bool  # is_flag or count: never waits for a value in completion
        takes_value: bool  # the parser consumes the next word
        nargs: int
        multiple: bool
        hidden: bool
        callback: bool  # runs while parsing, even for completion
        zsh_help: str | None  # the help as zsh's formatter hands it to Rich
        fish_help: str | None  # the help as fish's formatter hands it to Rich
        complete: Values

    class Node(TypedDict):
        """A command or a group, with its parser's option tables."""

        name: str
        group: bool
        hidden: bool
        supported: bool  # parsed as Click does by default (else: ask Typer)
        zsh_help: str | None
        fish_help: str | None
        params: list[Param]
        long: dict[str, int]  # option name -> index in params
        short: dict[str, int]
        commands: list[Node]

    Item = tuple[str, str | None, str | None]  # value, zsh help, fish help

SHELLS = ("bash", "zsh", "fish")
# Typer's test switch: it changes the root's completion options, so the tree is not Typer's.
NO_SHELL_DETECTION = "_TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION"


class Unsupported(Exception):
    """This completion is not modelled exactly here: Typer must answer it."""


def split_words(line: str) -> list[str]:
    """The words of `line` as Click's shlex-based split gives them, for plain input."""
    if any(char in line for char in "'\"\\"):
        raise Unsupported("quotes or escapes")
    return [word for word in re.split(r"[ \t\r\n]+", line) if word]


def completion_args(shell: str, environ: Mapping[str, str]) -> tuple[list[str], str]:
    """The complete words after the program name, and the incomplete one, per shell."""
    if shell == "bash":
        try:
            cwords = split_words(environ["COMP_WORDS"])
            cword = int(environ["COMP_CWORD"])
        except (KeyError, ValueError):
            raise Unsupported("malformed bash request") from None
        args = cwords[1:cword]
        try:
            incomplete = cwords[cword]
        except IndexError:
            incomplete = ""
        return args, incomplete
    line = environ.get("_TYPER_COMPLETE_ARGS", "")
    args = split_words(line)[1:]
    if args and not line.endswith(" "):
        return args[:-1], args[-1]
    return args, ""


def _parse(node: Node, words: Sequence[str]) -> tuple[set[int], list[str]]:
    """Which params the words set (by index) and the words left, as Click's parser does."""
    if not node["supported"]:
        raise Unsupported(f"command {node['name']} is parsed unusually")
    params = node["params"]
    given: set[int] = set()
    rargs = list(words)
    largs: list[str] = []
    while rargs:
        arg = rargs.pop(0)
        if arg == "--" or (arg[:1] == "-" and "=" in arg):
            raise Unsupported("-- or --opt=value")
        if arg[:1] != "-" or len(arg) == 1:
            if node["group"]:  # a group stops at its first positional: the subcommand
                rargs.insert(0, arg)
                break
            largs.append(arg)
            continue
        index = node["long"].get(arg)
        if index is not None:
            if params[index]["takes_value"]:
                if not rargs:
                    return given, []  # "requires an argument": lenient parsing stops here
                rargs.pop(0)
            given.add(index)
            continue
        if arg[:2] == "--":
            raise Unsupported(f"unknown option {arg}")
        for position, char in enumerate(arg[1:], start=2):
            index = node["short"].get(f"-{char}")
            if index is None:
                raise Unsupported(f"unknown option -{char}")
            if params[index]["takes_value"]:
                # The rest of the word is the value (`-n5`), else the next word is.
                if position == len(arg):
                    if not rargs:
                        return given, []
                    rargs.pop(0)
                given.add(index)
                break
            given.add(index)
    if node["group"]:
        return given, largs + rargs
    return given | _arguments_given(params, largs + rargs), []


def _arguments_given(params: Sequence[Param], positionals: Sequence[str]) -> set[int]:
    """Which arguments the positional words fill, as Click unpacks them."""
    indices = [i for i, param in enumerate(params) if param["argument"]]
    spec = [params[i]["nargs"] for i in indices]
    if any(nargs not in (1, -1) for nargs in spec) or spec.count(-1) > 1:
        raise Unsupported("arguments with several values")
    words = deque(positionals)
    given: set[int] = set()
    star = spec.index(-1) if -1 in spec else len(spec)
    for i in range(star):  # before a star, from the front
        if words:
            words.popleft()
            given.add(indices[i])
    for i in reversed(range(star + 1, len(spec))):  # after it, from the back
        if words:
            words.pop()
            given.add(indices[i])
    if star < len(spec) and words:
        given.add(indices[star])
    return given


def _resolve(root: Node, args: Sequence[str]) -> tuple[Node, set[int]]:
    """The command the complete words lead to, and the params they set on it."""
    node = root
    given, rest = _parse_checked(root, args)
    while rest and node["group"]:
        child = next((c for c in node["commands"] if c["name"] == rest[0]), None)
        if child is None:  # lenient parsing: completion goes on at the group
            break
        node = child
        given, rest = _parse_checked(child, rest[1:])
    return node, given


def _parse_checked(node: Node, words: Sequence[str]) -> tuple[set[int], list[str]]:
    given, rest = _parse(node, words)
    if any(node["params"][i]["callback"] for i in given):
        # Click runs a given option's callback even while completing (--version prints).
        raise Unsupported("an option with a callback was given")
    return given, rest


def opts(param: Param) -> list[str]:
    """The param's option names, in the order Click holds them in this process."""
    if "help_names" not in param:
        return param["opts"]
    names = set(param["help_names"])
    names.difference_update(param.get("help_removed", []))
    return list(names)


def _option_value_param(node: Node, args: Sequence[str]) -> Param | None:
    """The option whose value is being typed: the last word names it."""
    last = args[-1] if args else ""
    if last[:1] != "-":
        return None
    for param in node["params"]:
        if not param["argument"] and not param["flag"] and last in param["opts"]:
            return param
    return None


def _param_items(param: Param, incomplete: str) -> list[Item]:
    spec = param["complete"]
    kind = spec["kind"]
    if kind == "dynamic":
        raise Unsupported(f"{param['name']} completes by running code")
    if kind == "static":
        values = [v for v in spec.get("values", []) if v.startswith(incomplete)]
    elif kind == "choice":
        values = spec.get("values", [])
        if spec.get("case_sensitive", True):
            values = [v for v in values if v.startswith(incomplete)]
        else:
            values = [v for v in values if v.lower().startswith(incomplete.lower())]
    elif kind == "file":
        values = [incomplete]
    else:
        values = []
    return [(value, None, None) for value in values]


def _node_items(node: Node, given: set[int], incomplete: str) -> list[Item]:
    items: list[Item] = []
    if node["group"]:
        items += [
            (child["name"], child["zsh_help"], child["fish_help"])
            for child in node["commands"]
            if child["name"].startswith(incomplete) and not child["hidden"]
        ]
    if incomplete and not incomplete[0].isalnum():
        for index, param in enumerate(node["params"]):
            if param["argument"] or param["hidden"]:
                continue
            if index in given and not param["multiple"]:
                continue
            items += [
                (name, param["zsh_help"], param["fish_help"])
                for name in (*opts(param), *param["secondary_opts"])
                if name.startswith(incomplete)
            ]
    return items


def candidates(root: Node, args: Sequence[str], incomplete: str) -> list[Item]:
    """What Typer offers after the complete words `args` for the word being typed."""
    if "--" in args:  # also where no parser reads it: Click then stops offering options
        raise Unsupported("--")
    node, given = _resolve(root, args)
    if incomplete == "=":
        incomplete = ""
    elif "=" in incomplete and incomplete[:1] == "-":
        raise Unsupported("--opt=value")
    if incomplete[:1] == "-":
        return _node_items(node, given, incomplete)
    param = _option_value_param(node, args)
    if param is not None:
        return _param_items(param, incomplete)
    for index, param in enumerate(node["params"]):
        if param["argument"] and (param["nargs"] == -1 or index not in given):
            return _param_items(param, incomplete)
    return _node_items(node, given, incomplete)


def zsh_escape(text: str) -> str:
    """`text` quoted as Typer's zsh formatter quotes values and help."""
    return (
        text.replace('"', '""')
        .replace("'", "''")
        .replace("$", "\\$")
        .replace("`", "\\`")
        .replace(":", r"\\:")
    )


class _HelpRenderer:
    """Help text through Rich, as Typer's zsh and fish formatters pass it (markup, width)."""

    def __init__(self, environ: Mapping[str, str]) -> None:
        from rich.console import Console

        width = environ.get("TERMINAL_WIDTH")
        force = bool(
            environ.get("GITHUB_ACTIONS") or environ.get("FORCE_COLOR") or environ.get("PY_COLORS")
        )
        try:
            max_width = int(width) if width else None
        except ValueError:
            raise Unsupported("TERMINAL_WIDTH is not a number") from None
        self._console = Console(
            color_system="auto",
            force_terminal=False if environ.get("_TYPER_FORCE_DISABLE_TERMINAL") else force or None,
            width=max_width,
        )

    def __call__(self, text: str) -> str:
        return "".join(segment.text for segment in self._console.render(text)).rstrip("\n")


def format_items(shell: str, items: Sequence[Item], environ: Mapping[str, str]) -> str:
    """The lines Typer prints for `items` in `shell` (without the final newline)."""
    if shell == "bash":
        return "\n".join(value for value, _, _ in items)
    render = _HelpRenderer(environ) if any(item[1] or item[2] for item in items) else None
    lines = []
    for value, zsh_help, fish_help in items:
        if shell == "zsh":
            line = f'"{zsh_escape(value)}"'
            if zsh_help and render is not None:
                line += f':"{render(zsh_help)}"'
        else:
            line = f"{value}\t{render(fish_help)}" if fish_help and render else value
        lines.append(line)
    if shell == "zsh":
        return "_arguments '*: :((" + "\n".join(lines) + "))'" if lines else "_files"
    return "\n".join(lines)


def complete(root: Node, shell: str, environ: Mapping[str, str] = os.environ) -> tuple[str, int]:
    """Typer's stdout (final newline included) and exit code for this completion request."""
    if shell not in SHELLS:
        raise Unsupported(f"shell {shell}")
    if environ.get(NO_SHELL_DETECTION):
        raise Unsupported(NO_SHELL_DETECTION)
    args, incomplete = completion_args(shell, environ)
    items = candidates(root, args, incomplete)
    if shell == "fish":
        action = environ.get("_TYPER_COMPLETE_FISH_ACTION", "")
        if action == "is-args":
            return "", 0 if items else 1
        if action != "get-args":
            return "\n", 0
    return format_items(shell, items, environ) + "\n", 0
