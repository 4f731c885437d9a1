"""Hybrid, as `menlo setup` suggests it: control over UDP, the robot's room through its manager.

The robot is one `asimov sim --udp` on both lanes: UDP at 10.77.0.2 (state at
200 Hz to this machine's port 8851) and a participant in its LiveKit room,
whose manager it serves. Each client has only the robot's address, the
manager's and a credential. What crossed which lane is the robot's
`--record`: a datagram says `"path": "udp"`, a room packet does not.
"""

from __future__ import annotations

import contextlib
import json
import time
from pathlib import Path

import harness
import pytest
import test_cli_livekit
from test_cli_livekit import robot
from test_manager_livekit import CONTROL, MANAGER, MANAGER_PORT, OBSERVE, owner_env
from test_motion_livekit import CliProcess, run_cli
from test_sdk_verbs_livekit import EXAMPLES, STAND, got
from test_udp_lane import EDGE, HERE, lines, on_the_lane

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: the sim's environment (it holds the server's key)


def hybrid_robot(
    env: dict[str, str], record: Path
) -> contextlib.AbstractContextManager[test_cli_livekit.Robot]:
    return robot(
        env, "--udp", "--bind", EDGE, "--state-host", HERE,
        "--manager", f"{harness.SERVER_IP}:{MANAGER_PORT}",
        "--control-credential", CONTROL, "--observe-credential", OBSERVE,
        "--record", str(record),
    )  # fmt: skip


def test_every_verb_on_the_hybrid_lane(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "received.ndjson"
    owner = owner_env(env, tmp_path) | {
        "MENLO_UDP_HOST": EDGE,
        "MENLO_MANAGER_URL": MANAGER,
        "MENLO_CREDENTIAL": CONTROL,
    }
    with hybrid_robot(env, record) as sim:
        tail = run_cli(owner, "tail", "telemetry", "--json", "--count", "200")
        stats = run_cli(owner, "stats", "--duration", "1", "--json")
        status = run_cli(owner, "status", "--json")
        diag = run_cli(owner, "diag", "--window", "0.5", "--json")
        alerts = run_cli(owner, "alerts", "--json")
        stand = run_cli(owner, "stand")
        trajectory = run_cli(owner, "play-trajectory", str(EXAMPLES / "pose_change.csv"))
        with CliProcess(owner, "walk", "--vx", "0.2", "--hold", "--json") as walk:
            walk.wait_for_stdout(3)
            stop = run_cli(owner, "stop", "--json")
            walked = walk.finish()
        balance = run_cli(owner, "balance", "--yes")
        observed = run_cli(owner | {"MENLO_CREDENTIAL": OBSERVE}, "damp", "--yes")
        refused = run_cli(owner | {"MENLO_CREDENTIAL": "not-a-credential"}, "stand")
        after = run_cli(owner, "tail", "telemetry", "--once")
        time.sleep(0.3)
        commands = got(record)
    minted = [line for line in sim.stderr if line.startswith("manager: minted")]

    assert tail.returncode == 0, tail.stderr
    assert len(lines(tail.stdout)) == 200
    assert json.loads(stats.stdout)["rate_hz"] > 100  # state from UDP, not the room's 10 Hz
    verdict = json.loads(status.stdout)
    assert (verdict["mode"], verdict["host"], verdict["verdict"]) == ("hybrid", EDGE, "READY")
    info = json.loads(diag.stdout)["system_info"]
    assert info["simulated"] == "true"  # the room's edge.getSystemInfo, not /api/version
    assert alerts.returncode == 0, alerts.stderr
    for motion in (stand, trajectory, balance):
        assert motion.returncode == 0, motion.stderr
    # The stop's notice went through the room and ended the walk; its zeros went over UDP.
    assert walked == 4, "".join(walk.stderr)
    assert "stopped by" in "".join(walk.stderr)
    assert stop.returncode == 0 and json.loads(stop.stdout)["notice_sent"] is True
    # Every command came as a datagram: none through the room.
    assert on_the_lane(commands) == commands and commands
    assert any(c.command.mode == STAND and c.arm is None for c in commands)
    stopped = [c for c in commands if c.command.firmware_epoch_id == 0]
    assert len(stopped) == 2 and all(c.is_zero for c in stopped)
    # The manager's role covers the room only: an observe credential drives over UDP.
    assert observed.returncode == 0, observed.stderr
    assert any("observe token" in line for line in minted)
    # A room that cannot be joined ends the command with nothing sent, and frees UDP.
    assert refused.returncode != 0 and len(refused.stderr.splitlines()) == 1, refused.stderr
    assert "nothing was sent" in refused.stderr or "401" in refused.stderr
    stands = [c for c in commands if c.command.mode == STAND and c.arm is None]
    assert len(stands) == 2  # stand's and the trajectory's last; the refused one sent nothing
    assert after.returncode == 0, after.stderr  # the state port was let go
