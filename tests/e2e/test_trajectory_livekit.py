"""`asimov play-trajectory` against `asimov sim` over a real livekit-server: the stream, its end.

What the robot received is read from its `--record` and decoded with the
maker's classes. A trajectory session auto-DAMPs after 200 ms without a packet,
so the gap the robot saw between packets is checked, up to and including the
STAND that ends the session; and that another terminal's `asimov damp` ends the
stream with no STAND, and holds. Bounds are generous; nothing here is a latency claim.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import test_cli_livekit
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from test_cli_livekit import BOUND_S, asimov, robot, run

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SESSION_TIMEOUT_US = 200_000


def received(record: Path, modes: int = 1) -> list[tuple[int, maker.CloudCommand]]:
    """(received_us, command) for every command the robot decoded, in order.

    Waits (bounded) until the last one is a mode command, and `modes` have come:
    the CLI may exit as soon as the server has taken its final packet, before
    the robot wrote it.
    """
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        lines = record.read_text().splitlines() if record.exists() else []
        kinds = [json.loads(line)["kind"] for line in lines]
        if kinds and kinds[-1] == "mode" and kinds.count("mode") >= modes:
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


@contextlib.contextmanager
def playing(env: dict[str, str]) -> Iterator[subprocess.Popen[str]]:
    """`play-trajectory pose_change.csv --json`, returned half a second into its stream.

    Its SIGINT is the default (a test's Ctrl-C reaches it); killed if still running.
    """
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
        yield player
    finally:
        if player.poll() is None:
            player.kill()
            player.communicate(timeout=10)


def test_ctrl_c_mid_trajectory_sends_stand_at_once(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)), playing(env) as player:
        player.send_signal(signal.SIGINT)
        out, err = player.communicate(timeout=BOUND_S)
        commands = received(record)
    assert player.returncode == 130, err
    assert "Traceback" not in err
    check_session(commands)
    assert len(commands) < 200  # it stopped early, not at the end of the file
    assert json.loads(out.splitlines()[-1])["summary"]["reason"] == "interrupted"


def test_damp_from_a_second_process_holds_and_ends_the_trajectory_without_stand(
    env: dict[str, str], tmp_path: Path
) -> None:
    # A trajectory packet starts a session even from DAMP (facts §3), and a
    # 50 Hz stream sends one long before 10 Hz telemetry can report a DAMP:
    # without the notice, the next packet undoes another client's DAMP.
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)), playing(env) as player:
        damp = run(env, "damp", "--yes", "--json")
        out, err = player.communicate(timeout=BOUND_S)
        commands = received(record, modes=2)
    assert damp.returncode == 0, damp.stderr
    damped = json.loads(damp.stdout)
    assert damped["mode"] == "DAMP" and damped["notice_sent"] is True
    assert player.returncode == 4, err
    assert "Traceback" not in err
    assert err.splitlines()[-1].startswith("asimov: error: stopped by ")
    assert err.splitlines()[-1].endswith(", who sent DAMP")
    summary = json.loads(out.splitlines()[-1])["summary"]
    assert summary["final_sequence"] is None  # no STAND after someone's DAMP
    kinds = [command.WhichOneof("command") for _, command in commands]
    modes = [command.mode.mode for _, command in commands if command.HasField("mode")]
    assert modes == [maker.MODE_DAMP, maker.MODE_DAMP]  # the damp's two, and no STAND
    assert [c.sequence for _, c in commands if c.HasField("mode")] == damped["sequences"]
    assert kinds[-1] == "mode" and set(kinds[:-1]) == {"trajectory", "mode"}
    late = kinds[kinds.index("mode") :].count("trajectory")
    assert late < 25, f"{late} packets after the DAMP"  # those in flight; not seconds of them
