"""Run `asimov` in-process with Typer's runner, in an environment of the test's own."""

from __future__ import annotations

import logging
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest
from cli_helpers import Run
from typer.testing import CliRunner, Result

from asimov_cli.commands import connection
from asimov_cli.commands.app import app
from asimov_cli.commands.output import QUIET_LIBRARIES
from asimov_cli.sim import SimRobot

# Anything the user's shell may set that would change what the CLI does.
_USER_ENV = (
    "LIVEKIT_URL",
    "LIVEKIT_TOKEN",
    "LIVEKIT_API_KEY",
    "LIVEKIT_API_SECRET",
    "ASIMOV_ROOM",
    "ASIMOV_ROBOT",
    "ASIMOV_IDENTITY",
    "ASIMOV_LABEL",
    "MENLO_ROBOT",
    "MENLO_MANAGER_URL",
    "MENLO_CREDENTIAL",
    "MENLO_MODE",
    "MENLO_LIMITS",
    "MENLO_HOME",
    "ASIMOV_PROFILE",
    "ASIMOV_SIM_CONTROL_CREDENTIAL",
    "ASIMOV_SIM_OBSERVE_CREDENTIAL",
    "NO_COLOR",
    "FORCE_COLOR",
)


@pytest.fixture(autouse=True)
def clean_env(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """No user settings leak in; profiles come from a fresh config dir (returned)."""
    for name in _USER_ENV:
        monkeypatch.delenv(name, raising=False)
    config_dir = tmp_path / "config"
    config_dir.mkdir()
    monkeypatch.setenv("ASIMOV_CONFIG_DIR", str(config_dir))
    menlo_home = tmp_path / "menlo"
    menlo_home.mkdir(mode=0o700)
    monkeypatch.setenv("MENLO_HOME", str(menlo_home))  # no saved robots but the test's own
    return config_dir


@pytest.fixture(autouse=True)
def restore_logging() -> Iterator[None]:
    """The app configures logging for the process; give the next test the config it had."""
    root = logging.getLogger()
    saved = (root.handlers[:], root.level)
    quiet = {name: logging.getLogger(name).level for name in QUIET_LIBRARIES}
    yield
    root.handlers[:], root.level = saved
    for name, level in quiet.items():
        logging.getLogger(name).setLevel(level)


@pytest.fixture
def run() -> Run:
    """`run("--sim", "tail", ...)` -> the runner's Result (stdout and stderr apart)."""

    def invoke(*args: str, env: Mapping[str, str] | None = None) -> Result:
        return CliRunner().invoke(app, list(args), env=dict(env or {}), catch_exceptions=False)

    return invoke


@pytest.fixture
def sim_robots() -> Iterator[list[SimRobot]]:
    """Every simulated robot `--sim` starts during the test; `.commands` is what it received."""
    robots: list[SimRobot] = []
    connection.SIM_OBSERVERS.append(robots.append)
    yield robots
    connection.SIM_OBSERVERS.remove(robots.append)
