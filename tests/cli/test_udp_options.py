"""Bad input on the UDP lane: one line on stderr, exit 2, and nothing sent to the robot.

The "robot" is a bare UDP socket on 127.0.0.1 standing for its command port:
after each refusal it has received nothing. The version gate is never asked
either: these are refused before any connection is made.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator
from pathlib import Path

import pytest
from cli_helpers import Run


@pytest.fixture
def command_port() -> Iterator[socket.socket]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        sock.setblocking(False)
        yield sock


def received(sock: socket.socket) -> list[bytes]:
    got = []
    while True:
        try:
            got.append(sock.recv(65536))
        except BlockingIOError:
            return got


@pytest.fixture
def store(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    home = tmp_path / "menlo"
    home.mkdir(mode=0o700, exist_ok=True)
    monkeypatch.setenv("MENLO_HOME", str(home))
    return home / "robots.toml"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--udp-state-port", "70000"],
            "--udp-state-port must be a port from 1 to 65535, got 70000",
        ),
        (["--udp-state-port", "0"], "--udp-state-port must be a port from 1 to 65535, got 0"),
        (["--mode", "hybrid"], "mode hybrid needs the robot's manager for its room"),
        (["--mode", "lan"], "--mode must be one of udp, hybrid, livekit, got 'lan'"),
        (["--protocol", "cloud"], "mode udp speaks the sdk protocol, not cloud"),
        (["--room", "r1"], "--room names a LiveKit room; the UDP lane has none"),
    ],
)
def test_a_bad_lane_option_is_one_line_and_exit_2(
    run: Run, command_port: socket.socket, args: list[str], message: str
) -> None:
    port = str(command_port.getsockname()[1])
    result = run("--udp", "127.0.0.1", "--udp-command-port", port, *args, "stop")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"asimov: error: {message}")
    assert len(result.stderr.splitlines()) == 1
    assert received(command_port) == []


def test_an_address_that_is_not_one_and_a_mode_without_its_address(run: Run) -> None:
    bad = run("--udp", "10.0.0.5:8850", "stop")
    assert bad.exit_code == 2
    assert (
        bad.stderr == "asimov: error: --udp: '10.0.0.5:8850' is not a host name or IPv4 address\n"
    )
    no_host = run("--mode", "udp", "stop")
    assert no_host.exit_code == 2
    assert no_host.stderr.startswith("asimov: error: mode udp needs the robot's address on its LAN")
    assert len(no_host.stderr.splitlines()) == 1


def test_a_saved_entry_whose_mode_lacks_a_field_is_named(run: Run, store: Path) -> None:
    store.write_text('[robots.half]\nmode = "hybrid"\nudp_host = "127.0.0.1"\n')
    store.chmod(0o600)
    result = run("--robot", "half", "stop")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: saved robot half uses mode hybrid, which needs manager_url, and the "
        "entry has none: `asimov robots add half --manager URL` saves it\n"
    )


def test_the_lane_options_are_refused_on_the_simulator(run: Run) -> None:
    result = run("--sim", "--udp-state-port", "9851", "stop")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: --sim cannot be used with --udp-state-port: it is for the UDP lane\n"
    )
