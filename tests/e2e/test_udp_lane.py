"""The UDP lane as an owner on the robot's LAN uses it: `asimov --udp HOST`, `asimov sim --udp`.

The robot is `asimov sim --udp` bound to the namespace's 10.77.0.2, sending
its state at 200 Hz to 10.77.0.1:8851, where each client (a process of its own,
in the same namespace) listens; nothing here signs in or needs LiveKit. What
the robot received is its `--record` log: every command a bare RobotCommand
datagram, decoded with the maker's class, with the address it came from.
Hybrid, with the robot's room beside the lane, is test_hybrid_lane.py.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import socket
import time
from collections.abc import Iterator
from pathlib import Path

import harness
import pytest
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from test_cli_livekit import Robot, robot
from test_dashboard_livekit import Dashboard
from test_motion_livekit import run_cli, summary_of
from test_sdk_verbs_livekit import EXAMPLES, STAND, Got, got, got_when

pytestmark = pytest.mark.livekit

EDGE = harness.CLIENT_IP  # the robot's address on its LAN
HERE = harness.SERVER_IP  # this machine's address toward it: the robot's udp-state-host
READY = "asimov sim: UDP edge listening"


@pytest.fixture
def lan(livekit: harness.LiveKitServer, tmp_path: Path) -> dict[str, str]:
    """An owner's shell on the robot's LAN: its address, no LiveKit, no saved robots.

    The server is not used; its fixture puts this process in the namespace.
    """
    keep = {k: v for k, v in os.environ.items() if not k.startswith(("LIVEKIT_", "ASIMOV_"))}
    home = tmp_path / "menlo"
    home.mkdir(mode=0o700)
    config = tmp_path / "config"
    config.mkdir()
    return keep | {
        "MENLO_UDP_HOST": EDGE,
        "MENLO_HOME": str(home),
        "ASIMOV_CONFIG_DIR": str(config),
        "NO_COLOR": "1",
    }


@contextlib.contextmanager
def udp_edge(lan: dict[str, str], record: Path, *args: str) -> Iterator[Robot]:
    """`asimov sim --udp` at EDGE, sending state to HERE, logging what it receives."""
    with robot(
        lan,
        "--udp",
        "--bind",
        EDGE,
        "--state-host",
        HERE,
        "--record",
        str(record),
        *args,
        ready=READY,
    ) as sim:
        yield sim


def on_the_lane(commands: list[Got]) -> list[Got]:
    """The commands that came as datagrams; each is checked to carry the SDK protocol's rules."""
    for each in commands:
        assert each.line["path"] == "udp" and each.line["sender"], each.line
        command = each.command
        assert command.protocol_version == 1 and command.sequence != 0, command
        assert 9 not in {f.number for f, _ in command.ListFields()}  # never the eol arm
    return commands


def lines(stdout: str) -> list[dict[str, object]]:
    return [json.loads(line) for line in stdout.splitlines()]


def test_every_verb_on_the_udp_lane(lan: dict[str, str], tmp_path: Path) -> None:
    record, mcap = tmp_path / "received.ndjson", tmp_path / "lane.mcap"
    with udp_edge(lan, record):
        tail = run_cli(lan, "tail", "telemetry", "--json", "--count", "400")
        human = run_cli(lan, "tail", "telemetry", "--count", "3")
        stats = run_cli(lan, "stats", "--duration", "1", "--json")
        status = run_cli(lan, "status", "--json")
        diag = run_cli(lan, "diag", "--window", "0.5", "--json")
        alerts = run_cli(lan, "alerts", "--json")
        recorded = run_cli(lan, "--record", str(mcap), "tail", "telemetry", "--count", "50")
        stand = run_cli(lan, "stand")
        trajectory = run_cli(lan, "play-trajectory", str(EXAMPLES / "pose_change.csv"), "--json")
        walk = run_cli(lan, "walk", "--vx", "0.2", "--duration", "1", "--json")
        balance = run_cli(lan, "balance", "--yes")
        damp = run_cli(lan, "damp", "--yes")
        stop = run_cli(lan, "stop", "--json")
        time.sleep(0.3)
        commands = on_the_lane(got(record))
        saved = run_cli(lan, "robots", "add", "bench", "--udp", EDGE)  # checked live on the LAN
    replay = run_cli(lan, "--replay", str(mcap), "--replay-speed", "max", "tail", "telemetry",
                     "--json", "--every", "1")  # fmt: skip

    assert tail.returncode == 0, tail.stderr
    frames = lines(tail.stdout)
    assert len(frames) == 400 and {f["protocol"] for f in frames} == {"sdk"}
    sequences = [int(str(f["sequence"])) for f in frames]
    steps = [b - a for a, b in itertools.pairwise(sequences)]
    assert steps.count(1) >= 390, steps  # every frame printed: a step > 1 is one the lane lost
    assert human.returncode == 0 and len(human.stdout.splitlines()) == 3, human.stderr
    assert f"robot at {EDGE} over UDP" in human.stderr
    assert stats.returncode == 0, stats.stderr
    assert json.loads(stats.stdout)["rate_hz"] > 100  # the lane's 200 Hz, not LiveKit's 10
    assert status.returncode == 0, status.stderr
    verdict = json.loads(status.stdout)
    assert (verdict["mode"], verdict["host"], verdict["verdict"]) == ("udp", EDGE, "READY")
    assert diag.returncode == 0, diag.stderr
    info = json.loads(diag.stdout)["system_info"]
    assert (info["robot_model"], info["robot_os_version"]) == ("asimov_1", "0.2.3")  # /api/version
    assert alerts.returncode == 0, alerts.stderr
    assert recorded.returncode == 0, recorded.stderr

    for motion in (stand, walk, balance, trajectory, damp, stop):
        assert motion.returncode == 0, motion.stderr
    walked = summary_of(lines(walk.stdout))
    assert walked["reason"] == "done" and len(lines(walk.stdout)) > 5  # re-sent at 10 Hz
    assert any(c.arm == "policy" and c.command.policy.vx == pytest.approx(0.2) for c in commands)
    assert any(c.arm == "all_trajectory" for c in commands)
    assert any(c.command.mode == STAND and c.arm is None for c in commands)
    epochs = {c.command.firmware_epoch_id for c in commands[:-2]}
    assert len(epochs) == 1 and 0 not in epochs  # echoed from the state
    assert json.loads(stop.stdout)["notice_sent"] is False  # no room on this lane
    assert [c.command.firmware_epoch_id for c in commands[-2:]] == [0, 0]  # stop needs no state
    assert commands[-1].is_zero and commands[-2].is_zero

    assert saved.returncode == 0, saved.stderr
    assert f"robot at {EDGE} over UDP: first state #" in saved.stderr
    assert 'udp_host = "10.77.0.2"' in (Path(lan["MENLO_HOME"]) / "robots.toml").read_text()
    assert replay.returncode == 0, replay.stderr
    assert len(lines(replay.stdout)) >= 50


def test_the_version_gate_refuses_a_robot_it_does_not_know_and_sends_nothing(
    lan: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "received.ndjson"
    with udp_edge(lan, record, "--os-version", "0.2.2"):
        refused = run_cli(lan, "stand")
        waived = run_cli(lan, "--allow-unsupported-robot", "tail", "telemetry", "--once")
        time.sleep(0.3)
        sent = got(record)
    with udp_edge(lan, record, "--model", "asimov_2"):
        other = run_cli(lan, "tail", "telemetry", "--once")
    # A name that does not resolve (the namespace has no way out: no query leaves it).
    unknown = run_cli(lan | {"MENLO_UDP_HOST": "no-such-robot.invalid"}, "stand")
    assert unknown.returncode == 2
    assert unknown.stderr.startswith("asimov: error: cannot resolve the robot's address")
    assert len(unknown.stderr.splitlines()) == 1
    assert refused.returncode == 3
    (line,) = refused.stderr.splitlines()
    assert "robot_model 'asimov_1' on Robot OS '0.2.2'" in line and "nothing was sent" in line
    assert f"http://{EDGE}:3000" not in line or "/api/version" in line
    assert sent == []
    assert waived.returncode == 0, waived.stderr
    assert other.returncode == 3
    assert "robot_model 'asimov_2' on Robot OS '0.2.3'" in other.stderr


def test_state_from_another_address_is_dropped_and_no_state_names_this_machine(
    lan: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "received.ndjson"
    # The robot sends its state elsewhere (port 9851); an impostor at HERE sends to ours.
    with udp_edge(lan, record, "--udp-state-port", "9851"), _impostor(to_port=8851):
        result = run_cli(lan, "--discovery-timeout", "2", "tail", "telemetry", "--json")
    assert result.returncode == 3 and result.stdout == ""
    (line,) = result.stderr.splitlines()
    assert f"no state from {EDGE} within 2 s" in line
    assert f"set it to {toward(EDGE)} (port 8851)" in line  # this machine's address toward it
    assert "from other addresses were dropped" in line


def toward(host: str) -> str:
    """The source address the kernel picks for this machine toward `host`."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.connect((host, 9))  # a UDP connect sends nothing
        return str(sock.getsockname()[0])


@contextlib.contextmanager
def _impostor(*, to_port: int) -> Iterator[None]:
    """Valid RobotStates sent to HERE:to_port from HERE (not the robot's address) every 10 ms."""
    import threading

    state = maker_state.RobotState(sequence=1, protocol_version=1, firmware_epoch_id=7)
    state.joint_pos.extend([0.0] * 25)
    stop = threading.Event()

    def send() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.bind((HERE, 0))
            while not stop.wait(0.01):
                state.sequence += 1
                sock.sendto(state.SerializeToString(), (HERE, to_port))

    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(5)


def test_one_receiver_a_busy_state_port_and_stop_beside_a_dashboard(
    lan: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "received.ndjson"
    with udp_edge(lan, record), Dashboard(lan) as dashboard:
        dashboard.wait_for(" FRESH ")
        busy = run_cli(lan, "tail", "telemetry", "--once")
        second = run_cli(lan, "walk", "--vx", "0.1", "--duration", "1")
        dashboard.hold(b"w", 1.0)
        mark = dashboard.mark()
        stop = run_cli(lan, "stop", "--json")
        dashboard.wait_for("stopped by asimov stop on this machine", since=mark)
        time.sleep(0.3)
        commands = on_the_lane(got_when(record, 3))
        dashboard.press(b"\x03")
        code = dashboard.finish()
    assert busy.returncode == 3
    (line,) = busy.stderr.splitlines()
    assert "UDP port 8851 on this machine is held by another process" in line
    assert second.returncode == 3 and "held by another process" in second.stderr  # nothing sent
    assert code == 0, dashboard.tail()
    assert stop.returncode == 0, stop.stderr
    assert json.loads(stop.stdout)["notice_sent"] is True  # to the dashboard, on this machine
    assert any(c.arm == "policy" and c.command.policy.vx > 0 for c in commands)  # the dashboard
    stopped = [c for c in commands if c.command.firmware_epoch_id == 0]  # no state: epoch 0
    assert len(stopped) == 2 and all(c.is_zero for c in stopped)
    assert len({c.line["sender"] for c in stopped}) == 1  # both from stop, beside the dashboard


def test_a_restart_releases_a_walk_on_the_lane(lan: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "received.ndjson"
    with udp_edge(lan, record, "--set", "restart_after_s=3"):
        walk = run_cli(lan, "walk", "--vx", "0.2", "--hold", "--json")
        time.sleep(0.3)
        commands = on_the_lane(got(record))
    assert walk.returncode == 1, walk.stderr
    assert "robot restarted (firmware_epoch_id" in walk.stderr
    assert commands[-1].is_zero  # the walk ended with its zero velocity
