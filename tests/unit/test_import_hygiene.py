"""Layer boundaries, checked at run time: each module imported alone in a fresh interpreter.

import-linter checks the import statements; this checks what really ends up in
`sys.modules`, lazy and indirect imports included.
"""

from __future__ import annotations

import json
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
    "asimov_cli.session.session",
    "asimov_cli.session.transport",
    "asimov_cli.sim",
    "asimov_cli.transports.inprocess",
    "asimov_cli.config",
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
