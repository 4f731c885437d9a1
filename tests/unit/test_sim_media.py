"""The simulator's media loop over the in-process link, seen through the client's MediaLink."""

from __future__ import annotations

import asyncio
import io
import json
from collections.abc import Callable

import numpy as np
import pytest

from asimov_cli.commands.connection import sim_config
from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.media.stamp import read_stamp
from asimov_cli.media.tone import dominant_frequency, rms_dbfs
from asimov_cli.session.errors import NoCamera, NoMicrophone, UsageError
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.sim.camera import imu_roll_pitch
from asimov_cli.sim.camera import test_picture as picture
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.transports.inprocess_media import CLIENT_IDENTITY, SPEAKER_TRACK

TIMEOUT = 10.0


class Sink:
    """A client that takes telemetry and ignores it."""

    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        pass

    def on_event(self, payload: bytes, received_us: int) -> None:
        pass

    def on_link_lost(self, error: Exception) -> None:
        raise AssertionError(f"link lost: {error}")

    def on_link_interrupted(self, reason: str) -> None:
        raise AssertionError(f"link interrupted: {reason}")

    def on_notice(self, topic: str, payload: bytes, sender: str) -> None:
        pass

    def on_source_ended(self) -> None:
        pass

    def backlog(self) -> int:
        return 0

    def readers(self) -> int:
        return 1


async def until(condition: Callable[[], object], what: str) -> None:
    try:
        async with asyncio.timeout(TIMEOUT):
            while not condition():
                await asyncio.sleep(0.01)
    except TimeoutError:
        raise AssertionError(f"timed out waiting for {what}") from None


async def running(
    config: SimConfig | None = None, sink: io.StringIO | None = None
) -> tuple[InProcessLink, SimRobot, SimRunner]:
    link = InProcessLink()
    await link.client.open(Sink())
    robot = SimRobot(config or SimConfig())
    runner = SimRunner(robot, link.robot, speaker_sink=sink)
    await runner.start()
    return link, robot, runner


async def test_a_watcher_gets_the_test_picture_of_the_robots_state_with_its_stamp() -> None:
    link, robot, runner = await running()
    try:
        frames: list[VideoFrame] = []
        watch = await link.client.media.watch_camera(frames.append, timeout=TIMEOUT)
        await until(lambda: len(frames) >= 3, "three frames")
        await watch.close()
    finally:
        await runner.stop()
    assert link.client.media.cameras() == ["camera"]
    roll, pitch = imu_roll_pitch(robot.body.gravity())
    for frame in frames:
        assert (frame.track, frame.width, frame.height) == ("camera", 320, 240)
        pixels = frame.array()
        stamp = read_stamp(pixels)
        assert stamp is not None and abs(stamp - frame.received_us % 2**48) < 1_000_000
        candidates = (
            picture(320, 240, roll, pitch, "STAND", n, stamp) for n in range(1, 10 * int(TIMEOUT))
        )
        assert any(np.array_equal(pixels, expected) for expected in candidates)


async def test_a_listener_gets_the_quiet_tone_at_16_khz_mono() -> None:
    link, _, runner = await running()
    try:
        chunks: list[AudioChunk] = []
        listening = await link.client.media.listen(chunks.append, timeout=TIMEOUT)
        await until(lambda: len(chunks) >= 25, "half a second of audio")
        await listening.close()
    finally:
        await runner.stop()
    assert {(c.track, c.sample_rate, c.channels) for c in chunks} == {("microphone", 16000, 1)}
    assert {c.samples_per_channel for c in chunks} == {320}
    audio = np.concatenate([c.array() for c in chunks])
    assert abs(dominant_frequency(audio, 16000) - 440.0) < 0.5
    assert rms_dbfs(audio) == pytest.approx(-30.0, abs=0.5)


async def test_the_knobs_set_the_camera_size_and_the_tone() -> None:
    config = SimConfig(
        camera_width=800, camera_height=600, mic_tone_hz=1000.0, mic_sample_rate=48000
    )
    link, _, runner = await running(config)
    try:
        frames: list[VideoFrame] = []
        chunks: list[AudioChunk] = []
        await link.client.media.watch_camera(frames.append, timeout=TIMEOUT)
        await link.client.media.listen(chunks.append, timeout=TIMEOUT)
        await until(lambda: frames and len(chunks) >= 10, "a frame and audio")
    finally:
        await runner.stop()
    assert (frames[0].width, frames[0].height) == (800, 600)  # drawn in a thread
    assert read_stamp(frames[0].array()) is not None
    audio = np.concatenate([c.array() for c in chunks])
    assert chunks[0].sample_rate == 48000
    assert abs(dominant_frequency(audio, 48000) - 1000.0) < 1.0


async def test_a_client_speakers_tone_ends_up_in_the_log_and_on_the_robot() -> None:
    sink = io.StringIO()
    link, robot, runner = await running(sink=sink)
    try:
        speaker = await link.client.media.open_speaker(48000, 1)
        t = np.arange(48000 // 2) / 48000
        pcm = np.round(8000 * np.sin(2 * np.pi * 880.0 * t)).astype("<i2").tobytes()
        for start in range(0, len(pcm), 1920):
            await speaker.play(pcm[start : start + 1920])
        await speaker.drain()
        await speaker.close()
        await until(lambda: robot.heard, "the speaker's record")
    finally:
        await runner.stop()
    (heard,) = robot.heard
    line = json.loads(sink.getvalue())
    assert line == heard.as_record()
    assert line["track"] == f"{CLIENT_IDENTITY}/{SPEAKER_TRACK}"
    assert (line["sample_rate"], line["channels"]) == (48000, 1)
    assert line["duration_s"] == pytest.approx(0.5) and line["sound_s"] == pytest.approx(0.5)
    assert line["dominant_hz"] == pytest.approx(880.0, abs=0.5)


async def test_a_speaker_still_playing_when_the_robot_stops_is_logged_then() -> None:
    link, robot, runner = await running()
    speaker = await link.client.media.open_speaker(16000, 1)
    await speaker.play(bytes(640))
    await asyncio.sleep(0.05)
    await runner.stop()
    assert [h.track for h in robot.heard] == [f"{CLIENT_IDENTITY}/{SPEAKER_TRACK}"]
    assert robot.heard[0].dominant_hz is None  # silence


async def test_nobody_watching_or_listening_costs_no_drawing_and_no_audio() -> None:
    link, _, runner = await running()
    try:
        await asyncio.sleep(0.35)
        assert runner.media is not None
        assert (runner.media.frames_sent, runner.media.chunks_sent) == (0, 0)
        frames: list[VideoFrame] = []
        watch = await link.client.media.watch_camera(frames.append, timeout=TIMEOUT)
        await until(lambda: frames, "a frame")
        await watch.close()
        sent = runner.media.frames_sent
        await asyncio.sleep(0.35)
        assert runner.media.frames_sent == sent  # no longer watched: no longer drawn
    finally:
        await runner.stop()


async def test_zero_fps_and_zero_rate_publish_no_camera_and_no_microphone() -> None:
    link, _, runner = await running(SimConfig(camera_fps=0, mic_sample_rate=0))
    try:
        with pytest.raises(NoCamera):
            await link.client.media.watch_camera(lambda f: None, timeout=0.1)
        with pytest.raises(NoMicrophone):
            await link.client.media.listen(lambda c: None, timeout=0.1)
    finally:
        await runner.stop()


async def test_the_robot_runs_on_when_its_link_cannot_publish_media() -> None:
    link = InProcessLink()

    async def refuse(*args: object) -> None:
        raise RuntimeError("no media here")

    link.robot.media.open_camera = refuse  # type: ignore[method-assign,assignment]
    link.robot.media.open_microphone = refuse  # type: ignore[method-assign,assignment]
    await link.client.open(Sink())
    runner = SimRunner(SimRobot(SimConfig(telemetry_hz=50.0)), link.robot)
    await runner.start()
    try:
        await until(lambda: runner.frames_pushed >= 3, "telemetry")
        assert runner.media is not None and runner.media.camera is None
        assert runner.failure is None
    finally:
        await runner.stop()


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("camera_fps=-1", "camera_fps must be within 0..60"),
        ("camera_width=100", "camera_width must be within 192..1920"),
        ("camera_height=40", "camera_height must be within 48..1080"),
        ("camera_height=60", "too flat for its time stamp: camera_height must be at least 80"),
        ("mic_sample_rate=4000", "mic_sample_rate must be within 8000..48000"),
        ("mic_tone_hz=9000", "mic_tone_hz must be below half of mic_sample_rate (16000)"),
    ],
)
def test_bad_media_knobs_are_refused(setting: str, message: str) -> None:
    with pytest.raises(UsageError, match=message.replace("(", r"\(").replace(")", r"\)")):
        sim_config((setting,))
