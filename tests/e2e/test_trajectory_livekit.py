"""`asimov play-trajectory` against `asimov sim` over a real livekit-server: the stream, its end.

What the robot received is read from its `--record` and decoded with the
maker's classes. A trajectory session auto-DAMPs after 200 ms without a packet,
so the gap the robot saw between packets is checked, up to and including the
STAND that ends the session. Bounds are generous; nothing here is a latency claim.
"""

from __future__ import annotations

import itertools
import json
import signal
import subprocess
import time
from pathlib import Path

import pytest
import test_cli_livekit
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from test_cli_livekit import BOUND_S, asimov, robot, run

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SESSION_TIMEOUT_US = 200_000


def received(record: Path) -> list[tuple[int, maker.CloudCommand]]:
    """(received_us, command) for every command the robot decoded, in order.

    Waits (bounded) until the last one is a mode command: the CLI may exit as
    soon as the server has taken its final packet, before the robot wrote it.
    """
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        lines = record.read_text().splitlines() if record.exists() else []
        if lines and json.loads(lines[-1])["kind"] == "mode":
            break
        time.sleep(0.05)
    lines = [json.loads(line) for line in record.read_text().splitlines()]
    return [
        (line["received_us"], maker.CloudCommand.FromString(bytes.fromhex(line["payload_hex"])))
        for line in lines
    ]


def check_session(commands: list[tuple[int, maker.CloudCommand]]) -> None:
    """Trajectory packets, then one STAND, with no 200 ms gap anywhere in between."""
    kinds = [command.WhichOneof("command") for _, command in commands]
    assert kinds[-1] == "mode" and kinds[:-1] == ["trajectory"] * (len(kinds) - 1)
    assert commands[-1][1].mode.mode == maker.MODE_STAND
    times = [at for at, _ in commands]
    gaps = [b - a for a, b in itertools.pairwise(times)]
    assert max(gaps) < SESSION_TIMEOUT_US, f"largest gap {max(gaps) / 1000:.1f} ms"
    sequences = [command.sequence for _, command in commands]
    assert sequences == sorted(sequences) and len(set(sequences)) == len(sequences)
    for _, command in commands[:-1]:
        (segment,) = command.trajectory.full.segments
        assert len(segment.positions) == 25 and segment.duration == pytest.approx(0.02)


def test_a_trajectory_streams_and_ends_in_stand(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):
        result = run(env, "play-trajectory", str(EXAMPLES / "wave.json"), "--json")
        commands = received(record)
    assert result.returncode == 0, result.stderr
    check_session(commands)
    sent = [json.loads(line) for line in result.stdout.splitlines()][:-1]
    assert [c.sequence for _, c in commands] == [line["sequence"] for line in sent]


def test_ctrl_c_mid_trajectory_sends_stand_at_once(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):
        player = subprocess.Popen(
            asimov("play-trajectory", str(EXAMPLES / "pose_change.csv"), "--json"),
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        try:
            assert player.stdout is not None
            for _ in range(25):  # half a second of the stream
                assert json.loads(player.stdout.readline())["sent"] == "trajectory"
            player.send_signal(signal.SIGINT)
            out, err = player.communicate(timeout=BOUND_S)
            commands = received(record)
        finally:
            if player.poll() is None:
                player.kill()
                player.communicate(timeout=10)
    assert player.returncode == 130, err
    assert "Traceback" not in err
    check_session(commands)
    assert len(commands) < 200  # it stopped early, not at the end of the file
    assert json.loads(out.splitlines()[-1])["summary"]["reason"] == "interrupted"
