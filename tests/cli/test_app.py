"""The root command: version, help, import hygiene, connection options and exit codes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import FAST, Run, spawn

from asimov_cli import __version__

HYGIENE = """
import sys
from asimov_cli.commands import app
sys.argv = ["asimov", *sys.argv[1:]]
try:
    app.main()
except SystemExit as done:
    assert done.code in (0, None), done.code
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("livekit", "textual"))
assert not heavy, heavy
"""


def test_version(run: Run) -> None:
    result = run("--version")
    assert (result.exit_code, result.stdout) == (0, f"asimov {__version__}\n")


def test_python_dash_m_runs_the_same_app() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "asimov_cli", "--version"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (done.returncode, done.stdout) == (0, f"asimov {__version__}\n")


@pytest.mark.parametrize(
    "args", [["--help"], ["tail", "telemetry", "--help"], ["tail", "events", "-h"]]
)
def test_help_loads_neither_livekit_nor_textual(args: list[str]) -> None:
    done = subprocess.run(
        [sys.executable, "-c", HYGIENE, *args], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert "Usage: asimov" in done.stdout


def test_help_lists_the_connection_options(run: Run) -> None:
    result = run("--help", env={"COLUMNS": "200"})
    assert result.exit_code == 0
    for option in (
        "--sim",
        "--url",
        "--room",
        "--token",
        "--api-key",
        "--api-secret",
        "--identity",
        "--robot",
        "--manager",
        "--credential",
        "--label",
        "--profile",
    ):
        assert option in result.stdout
    assert "LIVEKIT_URL" in result.stdout and "ASIMOV_PROFILE" in result.stdout


def test_no_robot_is_a_one_line_usage_error(run: Run) -> None:
    result = run("tail", "telemetry")
    assert result.exit_code == 2
    assert result.stdout == ""
    assert result.stderr == (
        "asimov: error: no robot to talk to: pass --sim, --robot NAME (a saved robot: "
        "`asimov setup`), --manager URL, or --url/LIVEKIT_URL (or a --profile)\n"
    )


def test_sim_with_url_is_refused(run: Run) -> None:
    result = run("--sim", "--url", "wss://x", "tail", "telemetry")
    assert result.exit_code == 2
    assert (
        result.stderr
        == "asimov: error: --sim talks to the built-in simulator; it cannot be used with --url\n"
    )


def test_unknown_option_is_a_usage_error(run: Run) -> None:
    result = run(*FAST, "tail", "telemetry", "--bogus")
    assert result.exit_code == 2
    assert "No such option: --bogus" in result.stderr
    assert "Traceback" not in result.stderr


def _write_profiles(config_dir: Path, text: str, mode: int) -> Path:
    path = config_dir / "profiles.toml"
    path.write_text(text)
    os.chmod(path, mode)
    return path


# Without a token or key+secret, validation stops before any network and names the URL it chose.
def test_url_flag_beats_environment_beats_profile(run: Run, clean_env: Path) -> None:
    _write_profiles(clean_env, '[profiles.lab]\nurl = "wss://from-profile"\n', 0o600)
    env = {"LIVEKIT_URL": "wss://from-env", "ASIMOV_PROFILE": "lab"}
    flag = run("--url", "wss://from-flag", "tail", "telemetry", env=env)
    from_env = run("tail", "telemetry", env=env)
    from_profile = run("tail", "telemetry", env={"ASIMOV_PROFILE": "lab"})
    by_flag = run("--profile", "lab", "tail", "telemetry")
    for result, url in [
        (flag, "wss://from-flag"),
        (from_env, "wss://from-env"),
        (from_profile, "wss://from-profile"),
        (by_flag, "wss://from-profile"),
    ]:
        assert result.exit_code == 2
        assert result.stderr.startswith(f"asimov: error: no credentials for {url}: pass --token")


def test_default_profile_is_used_and_unknown_profile_named(run: Run, clean_env: Path) -> None:
    path = _write_profiles(clean_env, 'default = "lab"\n[profiles.lab]\nurl = "wss://lab"\n', 0o600)
    assert run("tail", "telemetry").stderr.startswith(
        "asimov: error: no credentials for wss://lab:"
    )
    result = run("--profile", "nope", "tail", "telemetry")
    assert result.exit_code == 2
    assert result.stderr == f"asimov: error: profile 'nope' is not in {path} (known: lab)\n"


def test_profile_with_secret_readable_by_others_is_refused(run: Run, clean_env: Path) -> None:
    path = _write_profiles(
        clean_env, '[profiles.lab]\nurl = "wss://lab"\napi_secret = "s"\n', 0o644
    )
    result = run("--url", "wss://x", "--token", "t", "tail", "telemetry")
    assert result.exit_code == 2
    assert result.stderr == (
        f"asimov: error: {path} holds a secret but other users can read it; run: chmod 600 {path}\n"
    )


def test_loose_profile_without_secrets_warns_on_stderr(run: Run, clean_env: Path) -> None:
    path = _write_profiles(clean_env, '[profiles.lab]\nurl = "wss://lab"\n', 0o644)
    result = run("-p", "lab", "tail", "telemetry")
    assert result.exit_code == 2
    assert result.stderr.splitlines()[0] == (
        f"asimov: warning: {path} is readable by other users (mode 644); consider chmod 600"
    )


def test_sim_does_not_read_the_profile_file(run: Run, clean_env: Path) -> None:
    _write_profiles(clean_env, '[profiles.lab]\napi_secret = "s"\n', 0o644)
    result = run(*FAST, "tail", "telemetry", "--once", env={"ASIMOV_PROFILE": "lab"})
    assert result.exit_code == 0, result.stderr
    assert result.stderr == "the built-in simulated robot: cloud protocol\n"  # no profile warning


def test_ctrl_c_ends_a_tail_with_130_and_no_traceback() -> None:
    with spawn(["--sim", "tail", "telemetry"]) as child:
        assert child.stdout is not None
        try:
            assert child.stdout.readline().startswith(b"#")
            child.send_signal(signal.SIGINT)
            _, stderr = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
    assert child.returncode == 130
    assert b"Traceback" not in stderr


def test_closed_stdout_ends_quietly_with_141() -> None:
    with spawn(["--sim", "--sim-set", "telemetry_hz=50", "tail", "telemetry", "--json"]) as child:
        assert child.stdout is not None and child.stderr is not None
        try:
            assert child.stdout.readline().startswith(b"{")
            child.stdout.close()  # as `| head -1` does
            child.wait(timeout=30)
            stderr = child.stderr.read()
        finally:
            if child.poll() is None:
                child.kill()
    assert child.returncode == 141
    assert stderr == b""


def test_help_works_even_when_the_profile_file_is_refused(run: Run, clean_env: Path) -> None:
    _write_profiles(clean_env, '[profiles.lab]\ntoken = "t"\n', 0o644)
    result = run("tail", "telemetry", "--help")
    assert result.exit_code == 0
    assert "Usage: asimov tail telemetry" in result.stdout


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (["--sim", "walk", "--rate", "abc"], "Invalid value for '--rate'"),
        (["--sim", "walk", "--bogus"], "No such option: --bogus"),
        (["nope"], "No such command 'nope'."),
        (["--sim", "tail", "telemetry", "--count", "0"], "Invalid value for '--count'"),
    ],
)
def test_a_usage_error_is_one_line_and_exit_2(run: Run, args: list[str], line: str) -> None:
    result = run(*args)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert result.stderr.startswith(f"asimov: error: {line}")
    assert len(result.stderr.splitlines()) == 1, result.stderr
