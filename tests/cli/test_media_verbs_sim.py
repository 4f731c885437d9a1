"""photo, listen and play-sound against the simulator's camera, microphone and speaker.

What the files hold is checked against what the simulator made (its test
picture, its 440 Hz tone) and what its speaker heard; Ctrl-C is a real SIGINT
to a real `asimov --sim` child.
"""

from __future__ import annotations

import datetime
import json
import re
import signal
import time
import wave
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import Run, spawn
from PIL import Image
from terminal import Terminal

from asimov_cli.media.stamp import read_stamp
from asimov_cli.media.tone import dominant_frequency
from asimov_cli.media.wav import WavWriter
from asimov_cli.sim import SimRobot
from asimov_cli.sim.camera import imu_roll_pitch
from asimov_cli.sim.camera import test_picture as picture


def tone_wav(path: Path, seconds: float, hz: float = 440.0, rate: int = 16000) -> None:
    t = np.arange(int(seconds * rate)) / rate
    with path.open("wb") as file:
        WavWriter(file, rate, 1).append((np.sin(2 * np.pi * hz * t) * 8000).astype("<i2").tobytes())


def read_wav(path: Path) -> tuple[int, int, np.ndarray]:
    with wave.open(str(path)) as reading:
        data = reading.readframes(reading.getnframes())
        return reading.getframerate(), reading.getnchannels(), np.frombuffer(data, "<i2")


def wait_until(condition: object, limit: float = 30.0) -> None:
    give_up = time.monotonic() + limit
    while not (callable(condition) and condition()):
        assert time.monotonic() < give_up, "the child never got there"
        time.sleep(0.05)


@pytest.fixture
def work(tmp_path: Path) -> Path:
    """A folder of the test's own (tmp_path also holds the CLI tests' config folders)."""
    folder = tmp_path / "work"
    folder.mkdir()
    return folder


# ----------------------------------------------------------------- photo
def test_a_photo_holds_the_sims_test_picture_pixel_for_pixel(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path
) -> None:
    path = tmp_path / "shot.png"
    result = run("--sim", "photo", "-o", str(path), "--json")
    assert result.exit_code == 0, result.stderr
    shown = json.loads(result.stdout)
    assert shown["file"] == str(path) and shown["bytes"] == path.stat().st_size
    assert (shown["format"], shown["width"], shown["height"]) == ("PNG", 320, 240)
    assert (shown["camera"], shown["robot"], shown["sequence"]) == ("camera", "sim", 1)
    assert shown["age_ms"] >= 0
    with Image.open(path) as saved:
        pixels = np.asarray(saved.convert("RGB"))
    stamp = read_stamp(pixels)
    assert stamp is not None
    robot = sim_robots[0]
    roll, pitch = imu_roll_pitch(robot.body.gravity())
    assert any(
        np.array_equal(pixels, picture(320, 240, roll, pitch, robot.mode.value, n, stamp))
        for n in range(1, 200)
    )


def test_a_photo_by_default_is_named_after_the_robot_and_the_time(
    run: Run, work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(work)
    before = datetime.datetime.now().replace(microsecond=0)
    first = run("--sim", "photo")
    second = run("--sim", "photo", "--camera", "camera", "--json")
    assert first.exit_code == second.exit_code == 0, first.stderr + second.stderr
    match = re.fullmatch(
        r"saved (sim-(\d{8}-\d{6})\.png): 320x240, [\d,]+ bytes; the frame was \d+ ms old "
        r'\(camera "camera"\)\n',
        first.stdout,
    )
    assert match is not None, first.stdout
    taken = datetime.datetime.strptime(match.group(2), "%Y%m%d-%H%M%S")
    assert before <= taken <= datetime.datetime.now()
    names = sorted(p.name for p in work.iterdir())
    assert match.group(1) in names and json.loads(second.stdout)["file"] in names
    assert len(names) == 2  # the second photo of the same second got a name of its own


def test_a_jpeg_photo_and_force(run: Run, work: Path) -> None:
    path = work / "shot.JPG"
    path.write_bytes(b"old")
    result = run("--sim", "photo", "-o", str(path), "--force")
    assert result.exit_code == 0, result.stderr
    with Image.open(path) as saved:
        assert (saved.format, saved.size) == ("JPEG", (320, 240))
    assert sorted(p.name for p in work.iterdir()) == ["shot.JPG"]  # no temporary file left


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (["--sim-set", "camera_fps=0", "photo", "--timeout", "0.2"], 3, "published no camera"),
        (["photo", "--camera", "back"], 2, "no camera named 'back'; its cameras: camera"),
    ],
)
def test_no_camera_or_a_wrong_name_is_one_line(
    run: Run, work: Path, args: list[str], code: int, message: str
) -> None:
    result = run("--sim", *args, "-o", str(work / "x.png"))
    assert result.exit_code == code
    assert result.stderr.count("\n") == 1 and message in result.stderr, result.stderr
    assert list(work.iterdir()) == []


# ---------------------------------------------------------------- listen
def test_listen_records_the_sims_tone_for_exactly_the_duration(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "heard.wav"
    result = run("--sim", "listen", "-o", str(path), "--duration", "1", "--json")
    assert result.exit_code == 0, result.stderr
    rate, channels, samples = read_wav(path)
    assert (rate, channels, samples.size) == (16000, 1, 16000)
    assert abs(dominant_frequency(samples, rate) - 440.0) < 1.0
    assert json.loads(result.stdout) == {
        "file": str(path),
        "sample_rate": 16000,
        "channels": 1,
        "frames": 16000,
        "duration_s": 1.0,
        "bytes": 44 + 32000,
        "track": "microphone",
        "ended_by": "duration",
    }
    assert result.stderr == ""  # the progress line is for a terminal


def test_the_sims_microphone_at_another_rate_is_recorded_at_that_rate(
    run: Run, tmp_path: Path
) -> None:
    path = tmp_path / "heard.wav"
    result = run(
        "--sim", "--sim-set", "mic_sample_rate=48000", "--sim-set", "mic_tone_hz=1000",
        "listen", "-o", str(path), "--duration", "0.5",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    rate, _, samples = read_wav(path)
    assert (rate, samples.size) == (48000, 24000)
    assert abs(dominant_frequency(samples, rate) - 1000.0) < 2.0
    assert result.stdout == (
        f'recorded 0.5 s of 48000 Hz mono to {path} (48,044 bytes; microphone "microphone")\n'
    )


def test_no_microphone_is_exit_3_and_no_file(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "heard.wav"
    result = run("--sim", "--sim-set", "mic_sample_rate=0", "listen", "-o", str(path),
                 "--timeout", "0.2")  # fmt: skip
    assert result.exit_code == 3
    assert result.stderr.count("\n") == 1 and "published no microphone" in result.stderr
    assert not path.exists()


def frames_in(path: Path) -> int:
    try:
        with wave.open(str(path)) as reading:
            return reading.getnframes()
    except (FileNotFoundError, EOFError, wave.Error):
        return 0


def test_ctrl_c_ends_listen_with_a_valid_wav_of_everything_before_it(tmp_path: Path) -> None:
    path = tmp_path / "heard.wav"
    with spawn(["--sim", "listen", "-o", str(path), "--json"]) as child:
        try:
            wait_until(lambda: frames_in(path) >= 8000)  # half a second in, read while written
            seen = frames_in(path)
            child.send_signal(signal.SIGINT)
            out, err = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
    assert child.returncode == 0, err.decode()  # as `asimov record`: Ctrl-C is how it ends
    assert b"Traceback" not in err
    rate, channels, samples = read_wav(path)
    assert (rate, channels) == (16000, 1) and samples.size >= seen
    assert path.stat().st_size == 44 + samples.size * 2
    assert abs(dominant_frequency(samples, rate) - 440.0) < 1.0
    shown = json.loads(out)
    assert (shown["ended_by"], shown["frames"]) == ("signal", samples.size)


# ------------------------------------------------------------ play-sound
def test_play_sound_is_heard_by_the_sims_speaker(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path
) -> None:
    sound = tmp_path / "tone.wav"
    tone_wav(sound, 0.5, hz=660.0)
    result = run("--sim", "play-sound", str(sound))
    assert result.exit_code == 0, result.stderr
    [heard] = sim_robots[0].heard
    assert heard.track == "sim-client/asimov-speaker"
    assert (heard.sample_rate, heard.channels) == (16000, 1)
    assert heard.duration_s == pytest.approx(0.5, abs=0.01)
    assert heard.dominant_hz is not None and abs(heard.dominant_hz - 660.0) < 2.0


def test_ctrl_c_silences_play_sound_and_exits_130(tmp_path: Path) -> None:
    sound = tmp_path / "long.wav"
    tone_wav(sound, 30.0)
    with spawn(["--sim", "-v", "play-sound", str(sound), "--json"]) as child:
        try:
            assert child.stderr is not None
            while b"speaker track published" not in child.stderr.readline():
                pass
            child.send_signal(signal.SIGINT)
            out, err = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
    assert child.returncode == 130, err.decode()
    assert b"Traceback" not in err
    shown = json.loads(out)
    assert shown["ended_by"] == "signal" and 0 <= shown["played_s"] < 30.0
    assert shown["duration_s"] == 30.0


# ------------------------------------------------------------ on a terminal
def test_listen_shows_its_time_and_level_on_a_terminal(work: Path) -> None:
    path = work / "heard.wav"
    with Terminal(work, ["--sim", "listen", "-o", str(path), "--duration", "1"]) as term:
        assert term.wait() == 0
        screen = term.text()
    # The sim's tone is -30 dBFS; the line is rewritten in place, then erased.
    assert re.search(r"00:00\.\d / 00:01\.0   -30 dBFS", screen), screen
    assert "recorded 1.0 s of 16000 Hz mono" in screen


def test_play_sound_shows_a_bar_on_a_terminal(work: Path) -> None:
    sound = work / "tone.wav"
    tone_wav(sound, 1.0)
    with Terminal(work, ["--sim", "play-sound", str(sound)]) as term:
        assert term.wait() == 0
        screen = term.text()
    assert re.search(r"playing .*/ 1\.0 s", screen), screen
    assert f"played {sound} (1.0 s, 16000 Hz mono) on the robot's speaker" in screen
