"""photo, listen and play-sound as a user runs them: bad input, refusals, and the sim's speaker."""

from __future__ import annotations

import json
import struct
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from cli_helpers import Run

from asimov_cli.media.wav import WavWriter
from asimov_cli.sim import SimRobot


def tone_wav(path: Path, seconds: float = 0.2, rate: int = 16000, channels: int = 1) -> bytes:
    t = np.arange(int(seconds * rate)) / rate
    samples = np.repeat((np.sin(2 * np.pi * 440 * t) * 8000).astype("<i2"), channels).tobytes()
    with path.open("wb") as file:
        WavWriter(file, rate, channels).append(samples)
    return samples


def one_error_line(stderr: str, *parts: str) -> None:
    assert stderr.startswith("asimov: error: ") and stderr.count("\n") == 1, stderr
    for part in parts:
        assert part in stderr, stderr


# ------------------------------------------------------------ bad input, before connecting
@pytest.mark.parametrize(
    ("args", "parts"),
    [
        (["photo", "-o", "x.gif"], ["must end in .png, .jpg or .jpeg", "'.gif'"]),
        (["photo", "-o", "no/such/dir/x.png"], ["the folder no/such/dir is missing"]),
        (["photo", "-o", "shots.png"], ["shots.png is a folder; name a file"]),
        (["listen", "-o", "x.mp3"], ["x.mp3: `asimov listen` writes WAV: name a .wav file"]),
        (["listen", "-o", "x.wav", "--duration", "0"], []),
        (["play-sound", "missing.wav"], ["cannot read missing.wav: No such file or directory"]),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_robot_started(
    run: Run,
    sim_robots: list[SimRobot],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    args: list[str],
    parts: list[str],
) -> None:
    work = tmp_path / "work"
    (work / "shots.png").mkdir(parents=True)
    monkeypatch.chdir(work)
    result = run("--sim", *args)
    assert result.exit_code == 2
    if parts:
        one_error_line(result.stderr, *parts)
    assert sim_robots == [] and result.stdout == ""
    assert [p.name for p in work.iterdir()] == ["shots.png"]


@pytest.mark.parametrize("verb", [["photo", "-o", "taken.png"], ["listen", "-o", "taken.wav"]])
def test_an_existing_file_is_kept_without_force(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path, verb: list[str]
) -> None:
    target = tmp_path / verb[-1]
    target.write_bytes(b"precious")
    result = run("--sim", *verb[:-1], str(target))
    assert result.exit_code == 2
    one_error_line(result.stderr, "exists; pass --force to replace it")
    assert target.read_bytes() == b"precious" and sim_robots == []


def fmt_chunk(tag: int, bits: int, channels: int = 1, rate: int = 16000) -> bytes:
    align = channels * bits // 8
    body = struct.pack("<HHIIHH", tag, channels, rate, rate * align, align, bits)
    return b"fmt " + struct.pack("<I", len(body)) + body


def riff(*chunks: bytes) -> bytes:
    body = b"WAVE" + b"".join(chunks)
    return b"RIFF" + struct.pack("<I", len(body)) + body


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"ID3\x04 not a wav at all, an mp3 perhaps", "is not a WAV file (no RIFF/WAVE header)"),
        (riff(fmt_chunk(3, 32), b"data\x08\0\0\0" + bytes(8)), "floating point audio, not PCM"),
        (riff(fmt_chunk(7, 8), b"data\x04\0\0\0" + bytes(4)), "holds µ-law audio, not PCM"),
        (riff(fmt_chunk(1, 16), b"data\0\0\0\0"), "is empty"),
        (riff(fmt_chunk(1, 16), b"data\xff\0\0\0" + bytes(20)), "is truncated"),
    ],
)
def test_a_file_that_is_not_a_playable_wav_is_refused_before_connecting(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path, content: bytes, reason: str
) -> None:
    path = tmp_path / "sound.wav"
    path.write_bytes(content)
    result = run("--sim", "play-sound", str(path))
    assert result.exit_code == 2
    one_error_line(result.stderr, f"{path} ", reason)
    assert sim_robots == []


def test_play_sound_refuses_a_recording_as_the_robot(run: Run, tmp_path: Path) -> None:
    sound = tmp_path / "tone.wav"
    tone_wav(sound)
    result = run("--replay", str(tmp_path / "r.mcap"), "play-sound", str(sound))
    assert result.exit_code == 2
    one_error_line(result.stderr, "`asimov play-sound` sends commands", "nothing was sent")


# --------------------------------------------------------------- an observe credential
class _Manager(BaseHTTPRequestHandler):
    """A robot's manager that answers every token request with the observe role."""

    requests: ClassVar[list[str]] = []

    def do_POST(self) -> None:
        self.requests.append(self.path)
        self.rfile.read(int(self.headers.get("Content-Length") or 0))
        answer = {
            "url": "ws://127.0.0.1:9",  # never joined: the refusal comes first
            "room": "robot-menlo-0001",
            "token": "x.y.z",
            "identity": "sdk-obs-lab",
            "role": "observe",
        }
        body = json.dumps(answer).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, format: str, *args: object) -> None:
        pass


@pytest.fixture
def observe_manager() -> Iterator[tuple[str, list[str]]]:
    requests: ClassVar[list[str]] = []
    handler = type("Handler", (_Manager,), {"requests": requests})
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}", requests
    server.shutdown()
    server.server_close()


def test_an_observe_credential_is_refused_exit_3_with_nothing_published(
    run: Run, tmp_path: Path, observe_manager: tuple[str, list[str]]
) -> None:
    url, requests = observe_manager
    sound = tmp_path / "tone.wav"
    tone_wav(sound)
    result = run("--manager", url, "play-sound", str(sound), env={"MENLO_CREDENTIAL": "c-obs-1"})
    assert result.exit_code == 3
    one_error_line(result.stderr, "observe role", "nothing was sent")
    assert requests == ["/api/livekit/token"]  # one mint, no join
    assert "c-obs-1" not in result.stderr + result.stdout


# ------------------------------------------------------------------ on the simulator
def test_play_sound_on_the_sim_ends_once_played_and_says_so(run: Run, tmp_path: Path) -> None:
    sound = tmp_path / "tone.wav"
    tone_wav(sound, 0.3, rate=22050, channels=2)
    result = run("--sim", "play-sound", str(sound), "--json")
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout) == {
        "file": str(sound),
        "sample_rate": 22050,
        "channels": 2,
        "bits": 16,
        "duration_s": 0.3,
        "played_s": 0.3,
        "ended_by": "end",
    }
    human = run("--sim", "play-sound", str(sound))
    assert human.stdout == f"played {sound} (0.3 s, 22050 Hz stereo) on the robot's speaker\n"
    assert human.stderr == ""  # no bar: stderr is not a terminal
