"""The maker's own SDK and CLI (menlo-sdk 0.1.0) as clients of our simulator.

A fake that only agrees with itself proves nothing: here the vendor's code,
unchanged, connects to `asimov sim --protocol sdk` over a real livekit-server,
stands it, balances it and walks it (the robot reports MOVE), once with a
ready token and once through `asimov sim --manager` with the SDK's
ManagerConfig. Then the vendor's CLI reads the saved robots asimov wrote
(`menlo robots --json`) and asks that robot `menlo status --json`.

The SDK needs Python 3.12: scripts/test builds .venv-menlo from
requirements/menlo-sdk.lock and points ASIMOV_MENLO_PYTHON at it. In CI
(ASIMOV_REQUIRE_MENLO=1) a missing SDK fails; elsewhere these tests skip.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import harness
import pytest
import test_cli_livekit
import test_manager_livekit
from test_cli_livekit import BOUND_S, robot, run
from test_manager_livekit import CONTROL, MANAGER, add_robot, managed_robot, owner_env

from asimov_cli.transports.livekit_token import mint_token

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: the sim's environment

CLIENT = Path(__file__).parent / "vendor" / "sdk_client.py"
_ = test_manager_livekit  # its fixtures and helpers are shared


@pytest.fixture
def menlo_python() -> str:
    python = os.environ.get("ASIMOV_MENLO_PYTHON", "")
    if python and Path(python).exists():
        return python
    reason = "no Python 3.12 with menlo-sdk (ASIMOV_MENLO_PYTHON; scripts/test builds it)"
    if os.environ.get("ASIMOV_REQUIRE_MENLO") == "1":
        pytest.fail(reason)
    pytest.skip(reason)


def vendor(python: str, env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [python, *args], env=env, capture_output=True, text=True, timeout=BOUND_S * 2, check=False
    )


def drove(result: subprocess.CompletedProcess[str]) -> dict[str, str]:
    assert result.returncode == 0, result.stderr
    seen: dict[str, str] = json.loads(result.stdout.splitlines()[-1])
    return seen


def test_the_vendor_sdk_drives_the_sdk_simulator_with_a_ready_token(
    env: dict[str, str], livekit: harness.LiveKitServer, room_name: str, menlo_python: str
) -> None:
    with robot(env, "--protocol", "sdk"):
        token = mint_token(livekit.api_key, livekit.api_secret, room_name, "menlo-sdk-client")
        seen = drove(vendor(menlo_python, env, str(CLIENT), "token", livekit.url, room_name, token))
    assert seen["stand"] == "STAND", seen
    assert seen["balance"] == "MOVE", seen
    assert seen["walk"] == "MOVE", seen


def test_the_vendor_sdk_and_cli_through_our_simulated_manager(
    env: dict[str, str], tmp_path: Path, menlo_python: str
) -> None:
    owner = owner_env(env, tmp_path)
    with managed_robot(env, tmp_path, "--protocol", "sdk"):
        seen = drove(vendor(menlo_python, owner, str(CLIENT), "manager", MANAGER, CONTROL))
        assert seen["stand"] == "STAND" and seen["balance"] == "MOVE", seen
        assert seen["walk"] == "MOVE", seen

        # A robot saved by asimov is one the vendor's CLI reads and reaches.
        added = add_robot(owner, "lab", "--default", "--no-check")
        assert added.returncode == 0, added.stderr
        menlo = str(Path(menlo_python).with_name("menlo"))  # the vendor's console script
        listed = vendor(menlo, owner, "robots", "--json")
        assert listed.returncode == 0, listed.stderr
        assert "lab" in listed.stdout and CONTROL not in listed.stdout
        status = vendor(menlo, owner, "status", "--json")
        assert status.returncode == 0, status.stdout + status.stderr
        assert json.loads(status.stdout)["verdict"] == "READY", status.stdout

        # And the other way: a robot the vendor's CLI saved is one asimov reaches.
        saved = vendor(
            menlo,
            owner,
            "robots",
            "add",
            "bench",
            "--mode",
            "livekit",
            "--manager",
            MANAGER,
            "--credential",
            CONTROL,
            "--no-check",
            "--no-input",
        )
        assert saved.returncode == 0, saved.stdout + saved.stderr
        reached = run(owner, "--robot", "bench", "tail", "telemetry", "--once", "--json")
        assert reached.returncode == 0, reached.stderr
        ours = run(owner, "robots", "--json")
        assert {robot["name"] for robot in json.loads(ours.stdout)} == {"lab", "bench"}
