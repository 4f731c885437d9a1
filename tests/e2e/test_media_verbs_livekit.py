"""The camera, microphone and speaker verbs over a real livekit-server, against `asimov sim`.

The robot is `asimov sim` in the room, as a process of its own: its camera is
the test picture (asimov_cli/sim/camera.py) through VP8, its microphone a
440 Hz tone through Opus, and what its speaker hears goes to `--speaker-log`.
What the user got is checked in the file each verb wrote: the photo's pixels
against the test picture (within the codec's error) and its send-time stamp,
the WAV's rate and dominant frequency, the speaker log's tone and duration.
"""

from __future__ import annotations

import json
import math
import time
import wave
from pathlib import Path

import numpy as np
import pytest
import test_cli_livekit
from PIL import Image
from test_cli_livekit import robot, run

from asimov_cli.media.stamp import band_height, read_stamp, unwrap_stamp
from asimov_cli.media.tone import dominant_frequency
from asimov_cli.sim.camera import GROUND, SKY, horizon_rows
from asimov_cli.sim.media_pump import CAMERA_TRACK
from asimov_cli.wire.codec import now_us

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room

CODEC_ERROR = 24  # mean absolute difference per channel VP8 leaves on the flat regions


def _region_error(pixels: np.ndarray, colour: tuple[int, int, int], mask: np.ndarray) -> float:
    return float(np.abs(pixels[mask].astype(np.int16) - np.array(colour)).mean())


def _tone_wav(path: Path, hz: float, seconds: float, rate: int = 16000) -> None:
    t = np.arange(int(rate * seconds)) / rate
    samples = (0.3 * 32767 * np.sin(2 * math.pi * hz * t)).astype("<i2")
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(samples.tobytes())


def _heard(log: Path, timeout: float = 10.0) -> list[dict[str, object]]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if log.exists() and log.read_text().strip():
            return [json.loads(line) for line in log.read_text().splitlines()]
        time.sleep(0.1)
    return []


def test_photo_listen_and_play_sound_reach_the_robots_camera_microphone_and_speaker(
    env: dict[str, str], tmp_path: Path
) -> None:
    log = tmp_path / "speaker.ndjson"
    photo, wav, tone = tmp_path / "robot.png", tmp_path / "mic.wav", tmp_path / "tone.wav"
    with robot(env, "--identity", "robot-media", "--speaker-log", str(log)):
        started_us = now_us()
        shot = run(env, "photo", "-o", str(photo), "--json")
        assert shot.returncode == 0, shot.stderr
        taken = json.loads(shot.stdout)
        heard = run(env, "listen", "-o", str(wav), "--duration", "1.5")
        assert heard.returncode == 0, heard.stderr
        _tone_wav(tone, 880.0, 1.0)
        played = run(env, "play-sound", str(tone))
        assert played.returncode == 0, played.stderr
        spoken = _heard(log)

    # The photo: the robot's test picture, sky above the horizon and ground below it.
    assert taken["file"] == str(photo) and taken["camera"] == CAMERA_TRACK
    pixels = np.asarray(Image.open(photo).convert("RGB"))
    assert pixels.shape == (240, 320, 3)
    rows = np.arange(240)[:, None] + 0.5
    horizon = horizon_rows(320, 240, 0.0, 0.0)[None, :]  # standing still: the IMU is level
    stamp_top = 240 - band_height(320) - 8  # the ground stops where the stamp's band starts
    sky = (rows < horizon - 12) & (rows > 40)  # away from the text boxes and the horizon
    ground = (rows > horizon + 12) & (rows < stamp_top)
    assert sky.sum() > 5000 and ground.sum() > 5000
    assert _region_error(pixels, SKY, np.broadcast_to(sky, (240, 320))) < CODEC_ERROR
    assert _region_error(pixels, GROUND, np.broadcast_to(ground, (240, 320))) < CODEC_ERROR
    # A frame sent after the command began, never one from before it.
    stamp = read_stamp(pixels)
    assert stamp is not None
    assert started_us - 100_000 <= unwrap_stamp(stamp, started_us) <= now_us()

    # listen: the robot's microphone as LiveKit delivers it (48 kHz mono), its 440 Hz tone.
    with wave.open(str(wav), "rb") as recorded:
        rate, channels = recorded.getframerate(), recorded.getnchannels()
        samples = np.frombuffer(recorded.readframes(recorded.getnframes()), dtype="<i2")
    assert (rate, channels) == (48000, 1)
    assert len(samples) == pytest.approx(1.5 * rate, rel=0.02)
    assert dominant_frequency(samples.reshape(-1, 1), rate) == pytest.approx(440.0, abs=3.0)

    # play-sound: the simulator's speaker heard an 880 Hz second from this client.
    assert len(spoken) == 1, spoken
    assert str(spoken[0]["track"]).endswith("/asimov-speaker")
    assert spoken[0]["dominant_hz"] == pytest.approx(880.0, abs=5.0)
    assert spoken[0]["sound_s"] == pytest.approx(1.0, abs=0.25)
