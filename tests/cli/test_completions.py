"""Shell completion: the committed scripts and tree are current, and `asimov` answers them.

The fast path (asimov_cli.completion) must print exactly what Typer prints. The
comparison runs both in one helper process (tests/cli/completion_compare.py)
over requests made from the tree itself, so a new verb's options are compared
as soon as the tree is regenerated.
"""

from __future__ import annotations

import copy
import difflib
import importlib.metadata
import json
import os
import subprocess
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest
from tree_changes import load_tree, tree_changes

from asimov_cli.completion.engine import opts
from asimov_cli.completion.tree import ROOT as TREE

if TYPE_CHECKING:
    from asimov_cli.completion.engine import Node

ROOT = Path(__file__).resolve().parents[2]
FILES = ("asimov.bash", "_asimov", "asimov.fish")
TREE_FILE = ROOT / "asimov_cli" / "completion" / "tree.py"
COMPARE = Path(__file__).with_name("completion_compare.py")


def test_committed_completion_scripts_match_the_generator(tmp_path: Path) -> None:
    subprocess.run(
        [str(ROOT / "scripts" / "gen-completions"), str(tmp_path)],
        env={**os.environ, "PYTHON": sys.executable},
        check=True,
        timeout=120,
    )
    for name in FILES:
        generated = (tmp_path / name).read_text()
        assert "asimov" in generated and "_ASIMOV_COMPLETE" in generated
        committed = (ROOT / "completions" / name).read_text()
        assert committed == generated, (
            f"completions/{name} is stale under Typer {typer_version()} "
            "(Typer's script changed): run scripts/gen-completions\n"
            + "".join(difflib.unified_diff(committed.splitlines(True), generated.splitlines(True)))
        )
    # What TAB answers is the tree's data; a Typer that writes the same data is not drift.
    changes = tree_changes(
        load_tree(TREE_FILE.read_text()), load_tree((tmp_path / "completion_tree.py").read_text())
    )
    assert not changes, (
        f"asimov_cli/completion/tree.py is stale under Typer {typer_version()}: TAB would "
        "answer differently (a command, an option, a value or a help text changed). "
        "Run scripts/gen-completions. What changed:\n  " + "\n  ".join(changes)
    )


def typer_version() -> str:
    """The installed Typer, named in the drift messages."""
    return importlib.metadata.version("typer")


def test_the_tree_diff_names_what_tab_would_answer_differently() -> None:
    old = load_tree(TREE_FILE.read_text())
    new = copy.deepcopy(old)
    assert tree_changes(old, new) == []
    tail = next(node for node in new["commands"] if node["name"] == "tail")
    telemetry = next(node for node in tail["commands"] if node["name"] == "telemetry")
    count = next(param for param in telemetry["params"] if "--count" in param["opts"])
    count["fish_help"] = "Stop after N."
    telemetry["params"].remove(next(p for p in telemetry["params"] if "--json" in p["opts"]))
    new["commands"].append({**tail, "name": "tails"})
    changes = tree_changes(old, new)
    assert (
        f"asimov tail telemetry --count/-n: fish_help {count_help(old)!r} -> 'Stop after N.'"
        in (changes)
    )
    assert "asimov tail telemetry: --json removed" in changes
    assert "asimov: tails added" in changes


def count_help(tree: Mapping[str, Any]) -> str:
    """The fish help of `tail telemetry --count` in `tree`."""
    tail = next(node for node in tree["commands"] if node["name"] == "tail")
    telemetry = next(node for node in tail["commands"] if node["name"] == "telemetry")
    count = next(param for param in telemetry["params"] if "--count" in param["opts"])
    help_text: str = count["fish_help"]
    return help_text


@pytest.mark.parametrize(
    ("words", "expected"),
    [
        ("asimov ta", ["tail"]),
        ("asimov tail ", ["telemetry", "events"]),
        ("asimov tail telemetry --field joint_t", ["joint_temp"]),
        ("asimov tail events --kind ", ["error", "diagnostics", "controller"]),
    ],
)
def test_bash_completion_answers(words: str, expected: list[str]) -> None:
    env = {
        **os.environ,
        "_ASIMOV_COMPLETE": "complete_bash",
        "COMP_WORDS": words,
        "COMP_CWORD": str(len(words.split(" ")) - 1),
    }
    done = subprocess.run(
        [sys.executable, "-m", "asimov_cli"], env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == expected


# ------------------------------------------------ the fast path prints what Typer prints

# What an operator types, then TAB (a trailing space: a new word).
TYPED = [
    "asimov ",
    "asimov ta",
    "asimov s",
    "asimov x",
    "asimov tail ",
    "asimov tail t",
    "asimov tail events --kind ",
    "asimov tail events --kind d",
    "asimov tail events --kind D",
    "asimov tail events -k c",
    "asimov tail events --kind error ",
    "asimov tail events --kind error --k",
    "asimov tail telemetry --field ",
    "asimov tail telemetry --field joint_t",
    "asimov tail telemetry -f a",
    "asimov tail telemetry --field joint_temp --f",
    "asimov tail events --field dia",
    "asimov tail telemetry --count 5 ",
    "asimov tail telemetry --count 5 --",
    "asimov tail telemetry -n5 --",
    "asimov tail telemetry --json --",
    "asimov tail telemetry --count ",
    "asimov tail telemetry --count --",
    "asimov tail telemetry extra ",
    "asimov --sim tail ",
    "asimov --sim --",
    "asimov -vv ",
    "asimov -vv --v",
    "asimov -p lab ",
    "asimov -p lab tail ",
    "asimov --profile ",
    "asimov --profile=",
    "asimov --profile=la",
    "asimov tail events --kind=e",
    "asimov bogus ",
    "asimov bogus --j",
    "asimov tail bogus -",
    "asimov -",
    "asimov --",
    "asimov -h",
    "asimov --h",
    "asimov tail -",
    "asimov",
    "",
]
# Not modelled: the fast path must hand these to Typer.
HANDED_TO_TYPER = [
    "asimov 'ta",
    'asimov tail "t',
    "asimov -- ",
    "asimov --bogus ",
    "asimov -x ",
    "asimov -V ",
]


def _command_paths(node: Node, path: str) -> Iterator[tuple[str, Node]]:
    yield path, node
    for child in node["commands"]:
        yield from _command_paths(child, f"{path} {child['name']}")


def _per_command_lines() -> Iterator[str]:
    """For every command in the tree: its options, and each option's values and what follows."""
    for path, node in _command_paths(TREE, "asimov"):
        yield from (f"{path} ", f"{path} -", f"{path} --")
        if any(param["argument"] for param in node["params"]):
            yield from (f"{path} a", f"{path} a ", f"{path} a --", f"{path} a b ")
        for param in node["params"]:
            if param["argument"] or param["callback"]:  # a given callback goes to Typer
                continue
            name = opts(param)[0]
            if param["flag"]:
                yield f"{path} {name} --"
                continue
            yield from (f"{path} {name} ", f"{path} {name} x ", f"{path} {name} x -")
            values = param["complete"].get("values", [])
            if values:
                yield f"{path} {name} {values[-1][:2]}"


def _requests(line: str) -> list[dict[str, str]]:
    """The environment of each shell's completion call for `line`, as completions/ make it.

    zsh and fish pass `--opt=value` as one word, which the fast path hands to Typer;
    for those lines only bash is asked (it breaks words at `=`, so the fast path answers).
    """
    # bash's COMP_WORDBREAKS: `--kind=e` is the three words `--kind`, `=`, `e`.
    words = line.replace("=", " = ").split(" ")
    bash = {
        "_ASIMOV_COMPLETE": "complete_bash",
        # completions/asimov.bash joins COMP_WORDS with IFS, a newline.
        "COMP_WORDS": "\n".join(words),
        "COMP_CWORD": str(len(words) - 1),
    }
    zsh = {"_ASIMOV_COMPLETE": "complete_zsh", "_TYPER_COMPLETE_ARGS": line}
    fish = {"_ASIMOV_COMPLETE": "complete_fish", "_TYPER_COMPLETE_ARGS": line}
    if "=" in line:
        return [bash]
    return [
        bash,
        zsh,
        {**fish, "_TYPER_COMPLETE_FISH_ACTION": "get-args"},
        {**fish, "_TYPER_COMPLETE_FISH_ACTION": "is-args"},
    ]


def _compare(requests: list[dict[str, str]]) -> list[dict[str, object]]:
    done = subprocess.run(
        [sys.executable, str(COMPARE)],
        input=json.dumps(requests),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env={**os.environ, "COLUMNS": "80"},
    )
    assert done.returncode == 0, done.stderr
    answers: list[dict[str, object]] = json.loads(done.stdout)
    return answers


def test_fast_completion_prints_exactly_what_typer_prints() -> None:
    lines = [*TYPED, *_per_command_lines()]
    requests = [request for line in lines for request in _requests(line)]
    # Help text wraps at the terminal's width in zsh and fish: try a narrow and a wide one.
    requests += [
        {**request, "COLUMNS": columns}
        for columns in ("40", "200")
        for line in ("asimov -", "asimov ", "asimov tail events -")
        for request in _requests(line)[1:3]
    ]
    answers = _compare(requests)
    for request, answer in zip(requests, answers, strict=True):
        assert answer["fast"] is not None, f"the fast path handed {request} to Typer"
        assert answer["fast"] == answer["typer"], request


def test_what_the_fast_path_does_not_model_goes_to_typer() -> None:
    requests = [request for line in HANDED_TO_TYPER for request in _requests(line)[:2]]
    for request, answer in zip(requests, _compare(requests), strict=True):
        assert answer["fast"] is None, request


def _run_asimov(env: dict[str, str], *, fast: bool) -> subprocess.CompletedProcess[str]:
    command = (
        ["-m", "asimov_cli"] if fast else ["-c", "from asimov_cli.commands.app import main; main()"]
    )
    return subprocess.run(
        [sys.executable, *command],
        # A fixed PYTHONHASHSEED: Click orders -h/--help by string hash, per process.
        env={**os.environ, "PYTHONHASHSEED": "7", "COLUMNS": "60", **env},
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


@pytest.mark.parametrize(
    "line", ["asimov ta", "asimov tail events -", "asimov tail events --kind ", "asimov x"]
)
def test_asimov_process_completes_as_the_typer_app_process(line: str) -> None:
    for request in _requests(line):
        fast = _run_asimov(request, fast=True)
        typer = _run_asimov(request, fast=False)
        assert (fast.stdout, fast.stderr, fast.returncode) == (
            typer.stdout,
            typer.stderr,
            typer.returncode,
        ), request


@pytest.mark.parametrize(
    "settings",
    [{"TERMINAL_WIDTH": "50"}, {"FORCE_COLOR": "1"}, {"_TYPER_FORCE_DISABLE_TERMINAL": "1"}],
)
def test_help_text_in_zsh_and_fish_follows_typer_settings(settings: dict[str, str]) -> None:
    # Typer reads these once, when it loads; so each needs a process of its own.
    for request in _requests("asimov tail events -")[1:3]:
        fast = _run_asimov({**request, **settings}, fast=True)
        typer = _run_asimov({**request, **settings}, fast=False)
        assert (fast.stdout, fast.returncode) == (typer.stdout, typer.returncode), request
