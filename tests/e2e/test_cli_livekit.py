"""The `asimov` CLI against a real livekit-server, as a user runs it: separate processes.

`asimov sim` is the robot, a participant in the room; `asimov tail` and
`asimov stand` are the client. The test process is inside the harness's network
namespace, so every process it starts is too. Each test checks what the user
saw (stdout, stderr, exit code) or what crossed the wire (the robot's
`--record` of the commands it decoded, read back with the maker's package).
"""

from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import harness
import pytest
from asimov_protocol.v1 import edge_cloud_pb2 as maker

pytestmark = pytest.mark.livekit

BOUND_S = 40.0  # an upper bound for a command to finish; not a latency claim


@pytest.fixture
def env(livekit: harness.LiveKitServer, room_name: str, tmp_path: Path) -> dict[str, str]:
    """The environment a user would set for this room (and no profile of theirs)."""
    keep = {k: v for k, v in os.environ.items() if not k.startswith(("LIVEKIT_", "ASIMOV_"))}
    config = tmp_path / "config"
    config.mkdir()
    return keep | {
        "LIVEKIT_URL": livekit.url,
        "LIVEKIT_API_KEY": livekit.api_key,
        "LIVEKIT_API_SECRET": livekit.api_secret,
        "ASIMOV_ROOM": room_name,
        "ASIMOV_CONFIG_DIR": str(config),
        "NO_COLOR": "1",
    }


def asimov(*args: str) -> list[str]:
    return [sys.executable, "-m", "asimov_cli", *args]


def run(
    env: dict[str, str], *args: str, timeout: float = BOUND_S
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        asimov(*args), env=env, capture_output=True, text=True, timeout=timeout, check=False
    )


class Robot:
    """A running `asimov sim` process and the lines it has written to stderr."""

    def __init__(self, process: subprocess.Popen[str], ready: str = "asimov sim: robot ") -> None:
        self.process = process
        self.ready = ready  # the start of the line that says it is up
        self.stderr: list[str] = []
        self.joined = threading.Event()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.process.stderr is not None
        for line in self.process.stderr:
            self.stderr.append(line)
            if line.startswith(self.ready):
                self.joined.set()

    def leave(self) -> int:
        """Ctrl-C, as a user would stop it; returns its exit code."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
        try:
            return self.process.wait(20)
        finally:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait(5)
            self._reader.join(5)
            if self.process.stderr is not None:
                self.process.stderr.close()


@contextmanager
def robot(env: dict[str, str], *args: str, ready: str = "asimov sim: robot ") -> Iterator[Robot]:
    """`asimov sim ARGS` in the room, once it has joined and published its track.

    `ready` is the start of the line the simulator writes once it is up.
    """
    process = subprocess.Popen(
        asimov("sim", *args),
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # SIGINT is ignored in processes started from a non-interactive shell.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    sim = Robot(process, ready)
    try:
        if not sim.joined.wait(BOUND_S):
            pytest.fail(f"asimov sim did not join: {''.join(sim.stderr)}")
        yield sim
    finally:
        sim.leave()


def _reap(process: subprocess.Popen[str]) -> None:
    """Kill `process` if it still runs, and close its pipes."""
    if process.poll() is None:
        process.kill()
    process.communicate(timeout=10)


def frames(stdout: str) -> list[dict[str, object]]:
    return [json.loads(line) for line in stdout.splitlines()]


def test_tail_telemetry_json_shows_the_robots_frames(env: dict[str, str]) -> None:
    with robot(env):
        result = run(env, "tail", "telemetry", "--json", "--count", "10")
    assert result.returncode == 0, result.stderr
    lines = frames(result.stdout)
    assert len(lines) == 10
    sequences = [int(line["sequence"]) for line in lines]  # type: ignore[call-overload]
    assert sequences == sorted(sequences) and len(set(sequences)) == 10
    for line in lines:
        assert len(line["joint_pos"]) == 25  # type: ignore[arg-type]
        assert line["fw_mode"] == "FW_MODE_STAND"
        assert isinstance(line["received_us"], int)


def test_stand_arrives_at_the_robot_byte_exact(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--start-mode", "DAMP", "--record", str(record)):
        before_us = time.time_ns() // 1000
        result = run(env, "stand", "--json")
        after_us = time.time_ns() // 1000
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert {k: out[k] for k in ("sent", "mode_before", "mode")} == {
        "sent": "MODE_STAND",
        "mode_before": "DAMP",
        "mode": "STAND",
    }
    received = [json.loads(line) for line in record.read_text().splitlines()]
    assert len(received) == 1
    command = maker.CloudCommand.FromString(bytes.fromhex(received[0]["payload_hex"]))
    assert command.WhichOneof("command") == "mode"
    assert command.mode.mode == maker.MODE_STAND
    assert command.sequence == out["sequence"]
    assert command.sequence >= (before_us // 10_000) & 0xFFFFFFFF  # seeded from the clock
    assert before_us <= command.timestamp_us <= after_us
    assert received[0]["applied"] is True


def test_tail_events_shows_diagnostics_and_errors(env: dict[str, str]) -> None:
    with robot(env, "--set", "error_every_s=0.5"):
        result = run(env, "tail", "events", "--json", "--count", "6")
    assert result.returncode == 0, result.stderr
    lines = frames(result.stdout)
    kinds = {next(k for k in ("error", "diagnostics", "controller") if line[k]) for line in lines}
    assert {"error", "diagnostics"} <= kinds
    diagnostics = next(line["diagnostics"] for line in lines if line["diagnostics"])
    assert diagnostics["cloud_connected"] is True  # type: ignore[index]


def test_tail_resumes_by_itself_when_the_robot_restarts(env: dict[str, str]) -> None:
    first = robot(env, "--seed", "1")
    sim = first.__enter__()
    tail = subprocess.Popen(
        asimov("tail", "telemetry", "--json", "--count", "30", "--field", "sequence"),
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert tail.stdout is not None
        seen = [json.loads(tail.stdout.readline()) for _ in range(5)]
        first.__exit__(None, None, None)
        assert sim.process.returncode == 130, "".join(sim.stderr)
        with robot(env, "--seed", "2"):
            out, err = tail.communicate(timeout=BOUND_S)
    finally:
        sim.leave()  # a no-op once it has left
        _reap(tail)
    assert tail.returncode == 0, err
    sequences = [line["sequence"] for line in seen + frames(out)]
    assert len(sequences) == 30
    # The restarted robot counts from the start again: the stream went on across it.
    assert any(b < a for a, b in itertools.pairwise(sequences))
    assert "error" not in err


def test_robot_leaving_ends_tail_with_a_clear_error(env: dict[str, str]) -> None:
    with robot(env) as sim:
        tail = subprocess.Popen(
            asimov("tail", "telemetry", "--json"),  # the default timeouts
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert tail.stdout is not None
        tail.stdout.readline()
        sim.leave()
        try:
            _, err = tail.communicate(timeout=BOUND_S)
        finally:
            _reap(tail)
    assert tail.returncode == 1
    assert err.splitlines()[-1] == (
        f"asimov: error: robot asimov-sim left room {env['ASIMOV_ROOM']} "
        "and did not return within 10 s"
    )
    assert "Traceback" not in err


def test_wrong_room_is_no_robot_within_the_discovery_timeout(env: dict[str, str]) -> None:
    with robot(env):
        result = run(
            env, "--room", "nobody-here", "--discovery-timeout", "1.5", "tail", "telemetry"
        )
    assert result.returncode == 3
    assert result.stderr.startswith("asimov: error: no robot in room nobody-here")
    assert "within 1.5 s" in result.stderr
    assert result.stdout == ""


def test_a_token_signed_with_the_wrong_secret_is_rejected(env: dict[str, str]) -> None:
    with robot(env):
        result = run(env, "--api-secret", "not-the-secret", "tail", "telemetry")
    assert result.returncode == 1
    assert result.stderr.startswith("asimov: error: ")
    assert "token" in result.stderr and "rejected" in result.stderr
    assert len(result.stderr.splitlines()) == 1, result.stderr


def test_a_server_that_is_down_is_unreachable_within_the_timeout(
    env: dict[str, str], livekit: harness.LiveKitServer
) -> None:
    result = run(env, "--url", livekit.dead_url, "--connect-timeout", "2", "tail", "telemetry")
    assert result.returncode == 1
    assert result.stderr.startswith(
        f"asimov: error: cannot reach LiveKit server at {livekit.dead_url}"
    )
    assert len(result.stderr.splitlines()) == 1, result.stderr


def test_a_robot_removed_from_the_room_says_so_and_exits_1(env: dict[str, str]) -> None:
    with robot(env) as first:
        # A second robot with the same identity makes the server remove the first.
        with robot(env, "--seed", "2"):
            first.process.wait(BOUND_S)
        code = first.leave()
    assert code == 1
    errors = [line for line in first.stderr if line.startswith("asimov: error: ")]
    assert errors == [
        f"asimov: error: robot asimov-sim was disconnected from room {env['ASIMOV_ROOM']} "
        "(DUPLICATE_IDENTITY)\n"
    ]
