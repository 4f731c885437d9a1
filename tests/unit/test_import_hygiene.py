"""Layer boundaries, checked at run time: each module imported alone in a fresh interpreter.

import-linter checks the import statements; this checks what really ends up in
`sys.modules`, lazy and indirect imports included.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

CORE_MODULES = [
    "asimov_cli.wire.codec",
    "asimov_cli.wire.jsonify",
    "asimov_cli.model.joints",
    "asimov_cli.model.modes",
    "asimov_cli.model.alerts",
    "asimov_cli.model.state",
    "asimov_cli.model.text",
    "asimov_cli.model.active_alerts",
    "asimov_cli.model.link_stats",
    "asimov_cli.session.session",
    "asimov_cli.session.transport",
    "asimov_cli.motion.trajectory_file",
    "asimov_cli.motion.trajectory_plan",
    "asimov_cli.sim",
    "asimov_cli.sim.manager",
    "asimov_cli.transports.inprocess",
    "asimov_cli.transports.robot_version",
    "asimov_cli.transports.udp",
    "asimov_cli.transports.hybrid",
    "asimov_cli.config",
    "asimov_cli.access.store",
]
UI_PACKAGES = {"typer", "rich", "textual", "click"}

_PROBE = (
    "import importlib, json, sys; importlib.import_module(sys.argv[1]); "
    "print(json.dumps(sorted(sys.modules)))"
)


def loaded_after_import(module: str) -> set[str]:
    """Every module in sys.modules after importing `module` in a new interpreter."""
    result = subprocess.run(
        [sys.executable, "-c", _PROBE, module],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, f"importing {module} failed:\n{result.stderr}"
    names: list[str] = json.loads(result.stdout)
    return set(names)


def top_level(names: set[str]) -> set[str]:
    return {name.partition(".")[0] for name in names}


@pytest.mark.parametrize("module", CORE_MODULES)
def test_core_module_loads_no_ui_library_and_no_livekit(module: str) -> None:
    loaded = loaded_after_import(module)
    assert module in loaded
    assert top_level(loaded) & (UI_PACKAGES | {"livekit"}) == set()


def test_help_path_loads_neither_livekit_textual_nor_the_simulator() -> None:
    loaded = loaded_after_import("asimov_cli.commands.app")
    assert "typer" in loaded  # the probe really imported the CLI
    assert top_level(loaded) & {"livekit", "textual"} == set()
    assert not any(
        name == "asimov_cli.sim" or name.startswith("asimov_cli.sim.") for name in loaded
    )


# What `asimov` loads before it answers, run as the console script runs it.
_RUN_PROBE = (
    "import atexit, json, sys; "
    "atexit.register(lambda: print(json.dumps(sorted(sys.modules)), file=sys.stderr)); "
    "sys.argv = ['asimov', *sys.argv[1:]]; "
    "from asimov_cli.entry import main; main()"
)
# Loaded only when a command runs: `--help` must not wait for them.
COMMAND_ONLY = {"asyncio", "google", "asimov_protocol", "tomllib", "numpy", "orjson"}


def loaded_by_run(*args: str, env: dict[str, str] | None = None, code: int = 0) -> set[str]:
    """Every module in sys.modules when `asimov ARGS` ends (it must end with exit `code`)."""
    result = subprocess.run(
        [sys.executable, "-c", _RUN_PROBE, *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        env={**os.environ, **(env or {})},
    )
    assert result.returncode == code, result.stderr
    names: list[str] = json.loads(result.stderr.splitlines()[-1])
    return set(names)


def test_help_loads_typer_and_rich_but_nothing_a_command_needs() -> None:
    loaded = loaded_by_run("--help")
    assert {"typer", "rich"} <= top_level(loaded)
    assert top_level(loaded) & COMMAND_ONLY == set(), (
        "a module on the help path imports these at its top: import them inside the command"
    )
    assert "asimov_cli.session.session" not in loaded
    assert "asimov_cli.wire.codec" not in loaded
    # Resolving the connection options is the root callback's work; help never runs it.
    assert "asimov_cli.config" not in loaded
    assert "asimov_cli.profiles" not in loaded


@pytest.mark.parametrize(
    ("args", "env"),
    [
        (("--version",), {}),
        (
            (),
            {"_ASIMOV_COMPLETE": "complete_bash", "COMP_WORDS": "asimov ta", "COMP_CWORD": "1"},
        ),
        (
            (),
            {"_ASIMOV_COMPLETE": "complete_bash", "COMP_WORDS": "asimov tail events --kind "},
        ),
    ],
)
def test_version_and_tab_load_neither_typer_nor_the_commands(
    args: tuple[str, ...], env: dict[str, str]
) -> None:
    env = {"COMP_CWORD": str(len(env.get("COMP_WORDS", "").split(" ")) - 1), **env}
    loaded = loaded_by_run(*args, env=env)
    assert top_level(loaded) & (UI_PACKAGES | COMMAND_ONLY) == set()
    assert not any(name.startswith("asimov_cli.commands") for name in loaded)


# The root help draws its Commands panel from the verbs' table: these, and no verb.
ROOT_HELP_COMMANDS = {
    "asimov_cli.commands",
    "asimov_cli.commands.app",
    "asimov_cli.commands.help_classes",
    "asimov_cli.commands.lazy_verbs",
    "asimov_cli.commands.options",
    "asimov_cli.commands.output",
    "asimov_cli.commands.verbs",
}


def commands_loaded(loaded: set[str]) -> set[str]:
    return {
        name
        for name in loaded
        if name == "asimov_cli.commands" or name.startswith("asimov_cli.commands.")
    }


@pytest.mark.parametrize(("args", "code"), [(("--help",), 0), (("-h",), 0), ((), 2)])
def test_root_help_loads_the_verb_table_and_no_verb(args: tuple[str, ...], code: int) -> None:
    # `asimov` alone prints the same help, as a usage error.
    assert commands_loaded(loaded_by_run(*args, code=code)) == ROOT_HELP_COMMANDS, (
        "the root help loads a verb (or a helper of one): verbs load in lazy_verbs, by name"
    )


@pytest.mark.parametrize(
    ("args", "verb"),
    [(("stand", "--help"), "stand"), (("tail", "events", "--help"), "tail")],
)
def test_a_verbs_help_loads_that_verb_alone(args: tuple[str, ...], verb: str) -> None:
    from asimov_cli.commands.verbs import VERBS

    loaded = loaded_by_run(*args)
    assert {v.module for v in VERBS} & loaded == {f"asimov_cli.commands.{verb}"}
