"""The media verbs' work on the in-process link, with the robot's side driven by the test.

What photo, listen and play-sound do with a MediaLink: the frame taken, the
WAV written (and how it ends), the sound the robot heard (and when it stopped
hearing it). The CLI tests run the same code through `asimov --sim`.
"""

from __future__ import annotations

import asyncio
import wave
from pathlib import Path

import numpy as np
import pytest

from asimov_cli.commands.listen import record_microphone
from asimov_cli.commands.photo import next_frame
from asimov_cli.commands.play_sound import checked_wav, play_file
from asimov_cli.media.frames import AudioChunk
from asimov_cli.media.wav import WavWriter
from asimov_cli.session.errors import (
    AudioFormatChanged,
    NoCamera,
    NoMicrophone,
    ObserveOnly,
    UsageError,
)
from asimov_cli.session.media import MediaLink, MediaSubscription, Speaker
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.transports.inprocess_media import InProcessMedia


def pixels(n: int) -> bytes:
    return bytes([n]) * (4 * 3 * 3)  # 4x3


def chunk_pcm(n: int, frames: int = 160, channels: int = 1) -> bytes:
    return np.full(frames * channels, n, "<i2").tobytes()


def read_wav(path: Path) -> tuple[int, int, bytes]:
    with wave.open(str(path)) as reading:
        return reading.getframerate(), reading.getnchannels(), reading.readframes(10**7)


async def until(condition: object, limit: float = 5.0) -> None:
    """Let the loop run until `condition()` holds (bounded, so a broken test ends)."""
    loop = asyncio.get_running_loop()
    give_up = loop.time() + limit
    while not (callable(condition) and condition()):
        assert loop.time() < give_up, "never happened"
        await asyncio.sleep(0.001)


# ----------------------------------------------------------------- photo
async def test_a_photo_is_the_next_frame_never_one_from_before() -> None:
    link = InProcessLink()
    camera = await link.robot.media.open_camera("front", 4, 3)
    camera.push(pixels(1), 4, 3)  # before the photo: nobody watches, nothing is kept
    taking = asyncio.create_task(next_frame(link.client.media, camera=None, timeout=5))
    await until(lambda: camera.watched)
    camera.push(pixels(2), 4, 3)
    frame = await taking
    assert (frame.rgb, frame.track, frame.width, frame.height) == (pixels(2), "front", 4, 3)
    assert not camera.watched  # the subscription is closed once the frame is taken


async def test_a_photo_of_a_named_camera_and_of_one_the_robot_lacks() -> None:
    link = InProcessLink()
    front = await link.robot.media.open_camera("front", 4, 3)
    wrist = await link.robot.media.open_camera("wrist", 4, 3)
    taking = asyncio.create_task(next_frame(link.client.media, camera="wrist", timeout=5))
    await until(lambda: wrist.watched)
    front.push(pixels(1), 4, 3)
    wrist.push(pixels(2), 4, 3)
    assert (await taking).track == "wrist"
    with pytest.raises(UsageError, match="its cameras: front, wrist"):
        await next_frame(link.client.media, camera="back", timeout=0.05)


async def test_a_camera_that_sends_no_frame_is_no_camera() -> None:
    link = InProcessLink()
    with pytest.raises(NoCamera, match=r"published no camera within 0\.05 s"):
        await next_frame(link.client.media, camera=None, timeout=0.05)
    camera = await link.robot.media.open_camera("front", 4, 3)
    with pytest.raises(NoCamera, match=r"the robot's camera sent no frame within 0\.05 s") as late:
        await next_frame(link.client.media, camera=None, timeout=0.05)
    assert late.value.exit_code == 3 and not camera.watched


# ---------------------------------------------------------------- listen
async def test_listen_writes_exactly_the_duration_from_the_first_chunks(tmp_path: Path) -> None:
    link = InProcessLink()
    mic = await link.robot.media.open_microphone("mic", 16000, 1)
    path = tmp_path / "heard.wav"
    seen: list[int] = []

    async def speak() -> None:
        await until(lambda: mic.heard)
        for n in range(1, 20):
            await mic.push(chunk_pcm(n))
            await asyncio.sleep(0)

    robot = asyncio.create_task(speak())
    listened = await record_microphone(
        link.client.media,
        path,
        duration=0.05,  # 800 frames: five chunks of 160
        progress=lambda writer, pcm: seen.append(writer.frames),
    )
    robot.cancel()
    rate, channels, data = read_wav(path)
    assert (rate, channels) == (16000, 1)
    assert data == b"".join(chunk_pcm(n) for n in range(1, 6))
    assert (listened.frames, listened.track, listened.ended_by) == (800, "mic", "duration")
    assert listened.size == path.stat().st_size
    assert seen == [160, 320, 480, 640, 800]


async def test_a_duration_that_ends_inside_a_chunk_cuts_that_chunk(tmp_path: Path) -> None:
    link = InProcessLink()
    mic = await link.robot.media.open_microphone("mic", 8000, 2)
    path = tmp_path / "heard.wav"
    listening = asyncio.create_task(record_microphone(link.client.media, path, duration=0.025))
    await until(lambda: mic.heard)
    await mic.push(chunk_pcm(1, 160, 2))
    await mic.push(chunk_pcm(2, 160, 2))
    listened = await listening
    assert read_wav(path) == (8000, 2, chunk_pcm(1, 160, 2) + chunk_pcm(2, 40, 2))
    assert listened.frames == 200


async def test_a_signal_ends_listen_with_every_chunk_that_came_before(tmp_path: Path) -> None:
    link = InProcessLink()
    mic = await link.robot.media.open_microphone("mic", 16000, 1)
    path = tmp_path / "heard.wav"
    listening = asyncio.create_task(
        record_microphone(link.client.media, path, by_signal=lambda: True)
    )
    await until(lambda: mic.heard)
    await mic.push(chunk_pcm(1))
    await until(path.exists)
    for n in (2, 3, 4):
        await mic.push(chunk_pcm(n))  # delivered on the next loop turn...
    await asyncio.sleep(0)
    listening.cancel()  # ...and the signal lands before the recorder took them
    listened = await listening
    assert listened.ended_by == "signal"
    assert read_wav(path)[2] == b"".join(chunk_pcm(n) for n in (1, 2, 3, 4))
    assert not mic.heard


async def test_a_cancel_that_is_no_signal_is_passed_on(tmp_path: Path) -> None:
    link = InProcessLink()
    mic = await link.robot.media.open_microphone("mic", 16000, 1)
    listening = asyncio.create_task(
        record_microphone(link.client.media, tmp_path / "a.wav", by_signal=lambda: False)
    )
    await until(lambda: mic.heard)
    listening.cancel()
    with pytest.raises(asyncio.CancelledError):
        await listening
    assert not mic.heard


async def test_a_change_of_rate_stops_listen_and_keeps_a_valid_file(tmp_path: Path) -> None:
    media = InProcessMedia()
    await media.robot.open_microphone("mic", 16000, 1)
    path = tmp_path / "heard.wav"
    listening = asyncio.create_task(record_microphone(media.client, path))
    await until(lambda: media.listeners)
    deliver = media.listeners[0].deliver
    deliver(AudioChunk(16000, 1, chunk_pcm(1), 1, "mic"))
    deliver(AudioChunk(48000, 2, chunk_pcm(2, 160, 2), 2, "mic"))
    with pytest.raises(AudioFormatChanged, match="from 16000 Hz mono to 48000 Hz stereo after"):
        await listening
    assert read_wav(path) == (16000, 1, chunk_pcm(1))


async def test_no_microphone_or_no_audio_is_exit_3_and_leaves_no_file(tmp_path: Path) -> None:
    link = InProcessLink()
    path = tmp_path / "heard.wav"
    with pytest.raises(NoMicrophone, match="published no microphone"):
        await record_microphone(link.client.media, path, timeout=0.05)
    await link.robot.media.open_microphone("mic", 16000, 1)
    with pytest.raises(NoMicrophone, match=r"sent no audio within 0\.05 s") as silent:
        await record_microphone(link.client.media, path, timeout=0.05)
    assert silent.value.exit_code == 3 and not path.exists()


async def test_a_microphone_that_goes_quiet_ends_listen_with_what_it_had(tmp_path: Path) -> None:
    link = InProcessLink()
    mic = await link.robot.media.open_microphone("mic", 16000, 1)
    path = tmp_path / "heard.wav"
    listening = asyncio.create_task(record_microphone(link.client.media, path, timeout=0.3))
    await until(lambda: mic.heard)
    await mic.push(chunk_pcm(7))
    with pytest.raises(NoMicrophone, match=r"sent nothing for 0.3 s: stopped; .* holds the 0.0 s"):
        await listening
    assert read_wav(path)[2] == chunk_pcm(7)


# ------------------------------------------------------------ play-sound
def tone_file(path: Path, seconds: float, rate: int = 16000, channels: int = 1) -> bytes:
    t = np.arange(int(seconds * rate)) / rate
    mono = (np.sin(2 * np.pi * 440 * t) * 8000).astype("<i2")
    samples = np.repeat(mono, channels).tobytes()
    with path.open("wb") as file:
        writer = WavWriter(file, rate, channels)
        writer.append(samples)
    return samples


class Heard:
    """The robot's speaker: every chunk it was handed, and the tracks that ended."""

    def __init__(self, link: InProcessLink) -> None:
        self.chunks: list[AudioChunk] = []
        self.ended: list[str] = []
        link.robot.media.on_speaker(self.chunks.append, self.ended.append)

    @property
    def pcm(self) -> bytes:
        return b"".join(chunk.pcm for chunk in self.chunks)


async def test_play_sound_hands_the_robot_the_whole_file_at_its_rate(tmp_path: Path) -> None:
    link = InProcessLink()
    heard = Heard(link)
    path = tmp_path / "tone.wav"
    samples = tone_file(path, 0.3, rate=22050, channels=2)
    progress: list[float] = []
    played = await play_file(link.client.media, path, checked_wav(path), progress=progress.append)
    await asyncio.sleep(0)
    assert heard.pcm == samples
    assert {(c.sample_rate, c.channels, c.track) for c in heard.chunks} == {
        (22050, 2, "sim-client/asimov-speaker")
    }
    assert played == pytest.approx(0.3, abs=1e-3) and progress[-1] == played
    assert progress == sorted(progress)
    assert heard.ended == ["sim-client/asimov-speaker"]


class SpyMedia(MediaLink):
    """The in-process link's media, with the calls made to its speaker written down."""

    def __init__(self, inner: MediaLink) -> None:
        self.inner = inner
        self.calls: list[str] = []

    def cameras(self) -> list[str]:
        return self.inner.cameras()

    async def watch_camera(self, *args: object, **kwargs: object) -> MediaSubscription:
        raise AssertionError("not for play-sound")

    async def listen(self, *args: object, **kwargs: object) -> MediaSubscription:
        raise AssertionError("not for play-sound")

    async def open_speaker(self, sample_rate: int, channels: int) -> Speaker:
        return _SpySpeaker(await self.inner.open_speaker(sample_rate, channels), self.calls)


class _SpySpeaker(Speaker):
    def __init__(self, inner: Speaker, calls: list[str]) -> None:
        self.inner, self.calls = inner, calls

    async def play(self, pcm: bytes) -> None:
        self.calls.append("play")
        await self.inner.play(pcm)

    def silence(self) -> None:
        self.calls.append("silence")
        self.inner.silence()

    async def drain(self) -> None:
        self.calls.append("drain")
        await self.inner.drain()

    async def close(self) -> None:
        self.calls.append("close")
        await self.inner.close()


async def test_a_cancelled_play_silences_at_once_and_nothing_more_is_heard(tmp_path: Path) -> None:
    link = InProcessLink()
    heard = Heard(link)
    path = tmp_path / "long.wav"
    tone_file(path, 30.0)
    spy = SpyMedia(link.client.media)
    playing = asyncio.create_task(play_file(spy, path, checked_wav(path)))
    await until(lambda: len(heard.chunks) >= 5)
    playing.cancel()
    with pytest.raises(asyncio.CancelledError):
        await playing
    assert spy.calls[-2:] == ["silence", "close"] and "drain" not in spy.calls
    await asyncio.sleep(0.05)  # anything still queued would have reached the robot by now
    count = len(heard.chunks)
    await asyncio.sleep(0.3)
    assert len(heard.chunks) == count == spy.calls.count("play")
    assert sum(c.duration_s for c in heard.chunks) < 1.0  # of 30 s: a fraction went out
    assert heard.ended == ["sim-client/asimov-speaker"]


async def test_an_observe_link_publishes_no_speaker(tmp_path: Path) -> None:
    media = InProcessMedia(watch_only=True)
    path = tmp_path / "tone.wav"
    tone_file(path, 0.1)
    with pytest.raises(ObserveOnly):
        await play_file(media.client, path, checked_wav(path))


async def test_a_recording_that_ends_ends_listen_with_what_it_had(tmp_path: Path) -> None:
    link = InProcessLink()
    mic = await link.robot.media.open_microphone("mic", 16000, 1)
    path = tmp_path / "heard.wav"
    over = False
    listening = asyncio.create_task(
        record_microphone(link.client.media, path, source_ended=lambda: over)
    )
    await until(lambda: mic.heard)
    await mic.push(chunk_pcm(3))
    await until(path.exists)
    over = True  # the replay played its last message
    listened = await listening
    assert (listened.ended_by, listened.frames) == ("source", 160)
    assert read_wav(path)[2] == chunk_pcm(3)
