"""Recordings that end badly, in real child processes: signals, SIGKILL, a disk that fills up."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from cli_helpers import FAST, spawn

from asimov_cli.recording.reader import RecordingReader


def read_back(path: Path) -> tuple[list[int], RecordingReader]:
    """The telemetry sequences a recording holds, and its reader (complete, damage)."""
    with RecordingReader(path) as reader:
        sequences = [
            maker.EdgeTelemetry.FromString(m.data).sequence
            for m in reader.messages()
            if m.topic == "telemetry"
        ]
    return sequences, reader


def wait_for_frames(path: Path, seconds: float) -> None:
    """Let a recording child run `seconds` after its file appeared."""
    deadline = time.monotonic() + 20
    while not path.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(seconds)


@pytest.mark.parametrize(
    ("args", "signum", "code"),
    [
        (["record"], signal.SIGINT, 0),
        (["record"], signal.SIGTERM, 0),
        (["tail", "telemetry", "--json", "--record"], signal.SIGTERM, 143),
        (["walk", "--vx", "0.2", "--duration", "30", "--record"], signal.SIGINT, 130),
    ],
)
def test_a_signal_finishes_a_complete_indexed_file(
    tmp_path: Path, args: list[str], signum: signal.Signals, code: int
) -> None:
    path = tmp_path / "r.mcap"
    if args[0] == "record":
        argv = [*FAST, "record", str(path)]
    else:
        *verb, flag = args
        argv = [*FAST, flag, str(path), *verb]
    with spawn(argv) as child:
        try:
            wait_for_frames(path, 1.0)
            child.send_signal(signum)
            _out, err = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
    assert child.returncode == code, err.decode()
    sequences, reader = read_back(path)
    assert reader.complete and reader.damage is None, reader.damage
    assert len(sequences) >= 20 and sequences == sorted(sequences)
    assert b"Traceback" not in err


def test_a_recording_killed_mid_run_keeps_all_but_its_last_seconds(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    with spawn([*FAST, "record", str(path)]) as child:
        try:
            wait_for_frames(path, 5.0)
            child.kill()  # SIGKILL: no cleanup at all
            child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
    sequences, reader = read_back(path)
    assert not reader.complete
    assert reader.damage is not None and "cut short" in reader.damage
    # Chunks go to disk every 2 s: of ~5 s at 50 Hz, at least the first 2 s are there.
    assert len(sequences) >= 100, len(sequences)
    assert sequences == list(range(sequences[0], sequences[0] + len(sequences)))
    # A replay plays them all, then says what is wrong with the file (exit 2).
    replay = subprocess.run(
        [sys.executable, "-m", "asimov_cli", "--replay", str(path), "--replay-speed", "max",
         "tail", "telemetry", "--json"],
        capture_output=True, timeout=60, check=False,
    )  # fmt: skip
    assert replay.returncode == 2
    assert [json.loads(line)["sequence"] for line in replay.stdout.splitlines()] == sequences
    assert b"cut short" in replay.stderr and b"Traceback" not in replay.stderr


def unavailable(reason: str) -> None:
    """Skip on a developer's machine; in CI (as root, like the e2e tests) it must run."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI must run the full-disk test: {reason}")
    pytest.skip(reason)


def test_a_full_disk_stops_the_walk_with_a_zero_and_exit_1(tmp_path: Path) -> None:
    """The walk records to a 16 KiB tmpfs mounted in a mount namespace of its own."""
    if shutil.which("unshare") is None:
        unavailable("needs unshare(1) for a private tmpfs")
    disk = tmp_path / "disk"
    disk.mkdir()
    walk = [sys.executable, "-m", "asimov_cli", *FAST, "--record", f"{disk}/w.mcap",
            "walk", "--vx", "0.2", "--duration", "30", "--json"]  # fmt: skip
    script = f'mount -t tmpfs -o size=16k none "{disk}" && exec "$@"'
    result = subprocess.run(
        ["unshare", "-m", "sh", "-c", script, "sh", *walk],
        capture_output=True, timeout=60, check=False,
    )  # fmt: skip
    if result.returncode != 0 and (b"mount:" in result.stderr or b"unshare:" in result.stderr):
        unavailable(f"cannot mount a tmpfs here: {result.stderr.decode().strip()}")
    assert result.returncode == 1, result.stderr.decode()
    *sent, summary = [json.loads(line) for line in result.stdout.splitlines()]
    assert sent[-1]["final"] is True and (sent[-1]["vx"], sent[-1]["vy"]) == (0.0, 0.0)
    assert summary["summary"]["final_confirmed"] is True  # the robot applied the zero
    assert "No space left on device" in summary["summary"]["reason"]
    assert result.stderr.decode().splitlines()[-1] == (
        f"asimov: error: recording to {disk}/w.mcap failed: No space left on device"
    )
    assert summary["summary"]["elapsed_s"] < 30
