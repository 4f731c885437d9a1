"""`asimov sim --udp`: the simulated edge on its LAN, as a raw client of the lane sees it.

The edge runs as a child process (`python -m asimov_cli sim --udp ...`) on
127.0.0.1 with ports the kernel chose free (never 8850/8851/3000, which another
process may hold); the test is the client: a raw socket on the state port,
raw RobotCommand datagrams built with the maker's classes, and a plain HTTP
GET of /api/version. Bad options are checked in-process: one line, exit 2,
nothing listening.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as maker_cmd
from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from cli_helpers import Run

from asimov_cli.sim.sdk_robot import ROBOT_MODEL, ROBOT_OS_VERSION

LOCAL = "127.0.0.1"
UDP = ("sim", "--udp", "--bind", LOCAL, "--state-host", LOCAL)


def free_port(kind: socket.SocketKind) -> int:
    with socket.socket(socket.AF_INET, kind) as sock:
        sock.bind((LOCAL, 0))
        return int(sock.getsockname()[1])


def command(sequence: int, mode: int, vx: float | None = None) -> bytes:
    """What the maker's SDK sends (epoch 0, as `asimov stop` beside a dashboard does too)."""
    cmd = maker_cmd.RobotCommand(
        mode=mode, sequence=sequence, protocol_version=1, firmware_epoch_id=0
    )
    if vx is not None:
        cmd.command_control = maker_common.COMMAND_CONTROL_POLICY
        cmd.policy.vx = vx
    return cmd.SerializeToString()


def until_mode(state: socket.socket, name: str) -> maker_state.RobotState:
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        frame = maker_state.RobotState.FromString(state.recv(65536))
        if maker_common.ControlMode.Name(frame.current_mode) == name:
            return frame
    raise AssertionError(f"the edge never reported {name}")


def test_the_edge_sends_state_obeys_commands_and_answers_its_version(tmp_path: Path) -> None:
    record = tmp_path / "commands.jsonl"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as state:
        state.bind((LOCAL, 0))
        state.settimeout(20)
        state_port = state.getsockname()[1]
        command_port, version_port = free_port(socket.SOCK_DGRAM), free_port(socket.SOCK_STREAM)
        args = (
            *UDP,
            *("--udp-command-port", str(command_port), "--udp-state-port"),
            *(str(state_port), "--version-port", str(version_port)),
            *("--os-version", "0.2.7", "--duration", "3", "--record", str(record)),
        )
        child = subprocess.Popen(
            [sys.executable, "-m", "asimov_cli", *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        try:
            first, source = state.recvfrom(65536)
            assert source == (LOCAL, command_port)  # from the command socket
            assert maker_state.RobotState.FromString(first).sequence >= 1
            frames, end = 0, time.monotonic() + 1.0
            while time.monotonic() < end:
                state.recv(65536)
                frames += 1
            assert frames > 50  # ~200 a second; loose, for a busy machine

            url = f"http://{LOCAL}:{version_port}/api/version"
            with urllib.request.urlopen(url, timeout=5) as answer:
                version = json.loads(answer.read())
            assert version == {"robot_model": ROBOT_MODEL, "robot_os_version": "0.2.7"}

            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as client:
                client.bind((LOCAL, 0))
                sender = f"{LOCAL}:{client.getsockname()[1]}"
                client.sendto(command(1, maker_common.CONTROL_MODE_MOVE, vx=0.2), source)
                assert until_mode(state, "CONTROL_MODE_MOVE").last_cmd_sequence == 1
                client.sendto(command(2, maker_common.CONTROL_MODE_DAMP), source)
                until_mode(state, "CONTROL_MODE_DAMP")
            _out, err = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
                child.communicate()
    assert child.returncode == 0, err
    lines = err.decode().splitlines()
    start = lines[0]
    assert f"listening for RobotCommand on {LOCAL}:{command_port}" in start
    assert f"sending RobotState at 200 Hz to {LOCAL}:{state_port}" in start
    assert f"GET /api/version on {LOCAL}:{version_port} answers asimov_1 0.2.7" in start
    assert "UDP is unauthenticated" in start
    assert lines[-1].startswith("asimov sim: left after 2 commands")
    logged = [json.loads(line) for line in record.read_text().splitlines()]
    assert [(c["path"], c["sender"], c["applied"]) for c in logged] == [("udp", sender, True)] * 2
    assert [c["mode_after"] for c in logged] == ["MOVE", "DAMP"]


def test_a_udp_only_edge_never_loads_livekit() -> None:
    probe = (
        "import atexit, json, sys; "
        "atexit.register(lambda: print(json.dumps(sorted(sys.modules)), file=sys.stderr)); "
        "sys.argv = ['asimov', *sys.argv[1:]]; "
        "from asimov_cli.entry import main; main()"
    )
    ports = (free_port(socket.SOCK_DGRAM), free_port(socket.SOCK_DGRAM))
    done = subprocess.run(
        [
            *(sys.executable, "-c", probe, *UDP, "--duration", "0.2"),
            *("--udp-command-port", str(ports[0]), "--udp-state-port", str(ports[1])),
            *("--version-port", str(free_port(socket.SOCK_STREAM))),
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    loaded = json.loads(done.stderr.splitlines()[-1])
    assert "asimov_cli.transports.udp_robot" in loaded
    assert not [name for name in loaded if name.split(".")[0] == "livekit"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("sim", "--udp"), "--udp needs --state-host HOST"),
        (("sim", "--udp", "--state-host", "::1"), "--state-host cannot resolve '::1'"),
        ((*UDP, "--bind", "robot.local"), "--bind wants an IP address to listen on"),
        ((*UDP, "--version-port", "0"), "--version-port must be a port from 1 to 65535, got 0"),
        ((*UDP, "--version-port", "70000"), "--version-port must be a port from 1 to 65535"),
        ((*UDP, "--udp-command-port", "-1"), "--udp-command-port must be a port from 1 to 65535"),
        ((*UDP, "--udp-state-port", "65536"), "--udp-state-port must be a port from 1 to 65535"),
        ((*UDP, "--protocol", "cloud"), "--udp carries the SDK protocol"),
        ((*UDP, "--set", "protocol=cloud"), "--udp carries the SDK protocol"),
        ((*UDP, "--model", ""), "--model must be printable text"),
        ((*UDP, "--os-version", "0.2.3\x1b[2J"), "--os-version must be printable text"),
        ((*UDP, "--manager", "0"), "--manager serves the robot's LiveKit room"),
        (("sim", "--bind", LOCAL), "--bind is for the UDP lane: give --udp too"),
        (("sim", "--state-host", LOCAL), "--state-host is for the UDP lane"),
        (("sim", "--version-port", "3000"), "--version-port is for the UDP lane"),
        ((*UDP, "--url", "ws://127.0.0.1:9"), "no credentials for ws://127.0.0.1:9"),
    ],
)
def test_bad_udp_options_are_one_line_and_exit_2(
    run: Run, args: tuple[str, ...], message: str
) -> None:
    result = run(*args)
    assert result.exit_code == 2, result.stderr
    assert result.stderr.startswith(f"asimov: error: {message}"), result.stderr
    assert len(result.stderr.splitlines()) == 1
    assert result.stdout == ""


def test_a_busy_command_port_is_one_line_before_any_state_is_sent(run: Run) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind((LOCAL, 0))
        port = taken.getsockname()[1]
        result = run(
            *UDP,
            *(
                "--udp-command-port",
                str(port),
                "--version-port",
                str(free_port(socket.SOCK_STREAM)),
            ),
            "--duration",
            "5",
        )
    assert result.exit_code == 1
    assert (
        result.stderr
        == f"asimov: error: cannot listen for commands on UDP {LOCAL}:{port}: "
        + (result.stderr.split(": ", 4)[-1])
    )
    assert len(result.stderr.splitlines()) == 1


def test_a_busy_version_port_is_one_line_before_anything_listens(run: Run) -> None:
    with socket.socket() as taken:
        taken.bind((LOCAL, 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = run(*UDP, "--version-port", str(port), "--duration", "5")
    assert result.exit_code == 1
    assert result.stderr.startswith(
        f"asimov: error: --version-port cannot listen on {LOCAL}:{port}"
    )
    assert len(result.stderr.splitlines()) == 1


def test_help_says_what_each_udp_option_does(run: Run) -> None:
    result = run("sim", "--help", env={"COLUMNS": "200"})
    assert result.exit_code == 0
    text = " ".join(result.stdout.split())
    for option in (
        "--udp ",
        "--bind",
        "--state-host",
        "--udp-command-port",
        "--udp-state-port",
        "--version-port",
        "--os-version",
        "--model",
    ):
        assert option in text, option
    assert f"(default {ROBOT_OS_VERSION};" in text
    assert f"(default {ROBOT_MODEL})" in text
    assert "RobotState datagrams out at 200 Hz" in text


def test_with_a_room_that_fails_the_udp_lane_closes_and_nothing_was_sent(run: Run) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as state:
        state.bind((LOCAL, 0))
        state.setblocking(False)
        command_port, version_port = free_port(socket.SOCK_DGRAM), free_port(socket.SOCK_STREAM)
        result = run(
            *UDP,
            *("--udp-state-port", str(state.getsockname()[1])),
            *("--udp-command-port", str(command_port), "--version-port", str(version_port)),
            *("--url", "ws://127.0.0.1:9", "--api-key", "devkey", "--api-secret", "secret"),
            *("--room", "robot-sim", "--connect-timeout", "2", "--duration", "5"),
        )
        with pytest.raises(BlockingIOError):
            state.recv(65536)  # no state went out
    assert result.exit_code == 1
    assert result.stderr.startswith(
        "asimov: error: cannot reach LiveKit server at ws://127.0.0.1:9"
    )
    assert len(result.stderr.splitlines()) == 1
    for port, kind in ((command_port, socket.SOCK_DGRAM), (version_port, socket.SOCK_STREAM)):
        with socket.socket(socket.AF_INET, kind) as again:
            again.bind((LOCAL, port))  # both were closed when the room failed
