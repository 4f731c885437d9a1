"""Camera, microphone and speaker over a real livekit-server, both sides of the link.

The robot is a bare `LiveKitRobotEndpoint` that publishes a picture of solid
colour blocks at 10 fps and a tone on its microphone, and hears the speaker.
The client is a `LiveKitTransport`: what its `media` delivers is checked
against what was sent (sizes and colours of the decoded frames, the dominant
frequency of the audio), and what it plays is checked where the robot hears
it. Timeouts are generous bounds, never assertions.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager

import harness
import numpy as np
import numpy.typing as npt
import pytest

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.session.errors import AuthError, ObserveOnly, UsageError
from asimov_cli.transports.livekit import (
    LiveKitRobotEndpoint,
    LiveKitTransport,
    mint_token,
)
from asimov_cli.transports.livekit_media import SPEAKER_TRACK

ROBOT = "robot-media"
BOUND_S = 15.0
WIDTH, HEIGHT = 320, 240
# Four solid quadrants: top-left red, top-right green, bottom-left blue, bottom-right white.
QUADRANTS = {
    (0, 0): (220, 30, 30),
    (0, 1): (30, 200, 40),
    (1, 0): (30, 40, 210),
    (1, 1): (235,) * 3,
}
MIC_HZ, MIC_RATE = 660.0, 16000
SPEAKER_HZ, SPEAKER_RATE = 880.0, 24000
TOLERANCE = 30  # per channel, on a block's median after VP8


class _Sink:
    """What a client transport reports, kept for the asserts (no session: media only)."""

    def __init__(self) -> None:
        self.lost: list[Exception] = []

    def on_telemetry(self, payload: bytes, received_us: int) -> None: ...
    def on_event(self, payload: bytes, received_us: int) -> None: ...
    def on_link_lost(self, error: Exception) -> None:
        self.lost.append(error)

    def on_link_interrupted(self, reason: str) -> None: ...
    def on_notice(self, topic: str, payload: bytes, sender: str) -> None: ...
    def on_source_ended(self) -> None: ...
    def backlog(self) -> int:
        return 0

    def readers(self) -> int:
        return 0


def picture() -> bytes:
    rgb = np.zeros((HEIGHT, WIDTH, 3), dtype=np.uint8)
    for (row, col), colour in QUADRANTS.items():
        rgb[
            row * HEIGHT // 2 : (row + 1) * HEIGHT // 2, col * WIDTH // 2 : (col + 1) * WIDTH // 2
        ] = colour
    return rgb.tobytes()


def tone(hz: float, rate: int, seconds: float, start: int = 0) -> bytes:
    n = np.arange(start, start + int(rate * seconds))
    return (np.sin(2 * np.pi * hz * n / rate) * 8000).astype("<i2").tobytes()


def dominant_hz(chunks: list[AudioChunk]) -> float:
    rate = chunks[0].sample_rate
    samples: npt.NDArray[np.float64] = np.concatenate([c.array()[:, 0] for c in chunks]).astype(
        float
    )
    spectrum = np.abs(np.fft.rfft(samples * np.hanning(len(samples))))
    return float(np.fft.rfftfreq(len(samples), 1 / rate)[int(np.argmax(spectrum))])


async def until(predicate: Callable[[], bool], what: str) -> None:
    deadline = time.monotonic() + BOUND_S
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what} did not happen within {BOUND_S:g} s")
        await asyncio.sleep(0.02)


@asynccontextmanager
async def robot(server: harness.LiveKitServer, room: str) -> AsyncIterator[LiveKitRobotEndpoint]:
    """A robot in `room` with a camera at 10 fps and a microphone tone, both pushed in real time."""
    token = mint_token(server.api_key, server.api_secret, room, ROBOT, robot=True)
    endpoint = LiveKitRobotEndpoint(server.url, token)
    await endpoint.open(lambda payload, received_us, lossy=False: None)
    media = endpoint.media
    assert media is not None
    camera = await media.open_camera("camera", WIDTH, HEIGHT)
    microphone = await media.open_microphone("microphone", MIC_RATE, 1)
    pixels = picture()

    async def push_camera() -> None:
        while True:
            camera.push(pixels, WIDTH, HEIGHT)
            await asyncio.sleep(0.1)

    async def push_microphone() -> None:
        sent = 0
        while True:
            await microphone.push(tone(MIC_HZ, MIC_RATE, 0.02, sent))
            sent += MIC_RATE // 50

    tasks = [asyncio.create_task(push_camera()), asyncio.create_task(push_microphone())]
    try:
        yield endpoint
    finally:
        for task in tasks:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
        await endpoint.close()


def client(
    server: harness.LiveKitServer, room: str, identity: str, **grants: bool
) -> LiveKitTransport:
    token = mint_token(server.api_key, server.api_secret, room, identity, **grants)
    watch_only = grants.get("can_publish_data") is False
    return LiveKitTransport(server.url, token, discovery_timeout=BOUND_S, watch_only=watch_only)


def published_by(endpoint: LiveKitRobotEndpoint, identity: str) -> list[str]:
    """The media tracks `identity` publishes, as the robot's room sees them."""
    room = endpoint._room
    assert room is not None
    participant = room.remote_participants.get(identity)
    return [] if participant is None else [p.name for p in participant.track_publications.values()]


def quadrant_colours(frame: VideoFrame) -> dict[tuple[int, int], tuple[int, ...]]:
    pixels = frame.array()
    h, w = frame.height // 2, frame.width // 2
    return {
        (row, col): tuple(
            int(v)
            for v in np.median(
                pixels[
                    row * h + h // 4 : row * h + 3 * h // 4, col * w + w // 4 : col * w + 3 * w // 4
                ],
                axis=(0, 1),
            )
        )
        for row, col in QUADRANTS
    }


@pytest.mark.livekit
async def test_camera_and_microphone_arrive_and_the_speaker_is_heard(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    async with robot(livekit, room_name) as endpoint:
        heard: list[AudioChunk] = []
        ended: list[str] = []
        assert endpoint.media is not None
        endpoint.media.on_speaker(heard.append, ended.append)
        link = client(livekit, room_name, "operator")
        await link.open(_Sink())
        try:
            media = link.media
            assert media is not None
            robot_side = link._remote_robot()
            assert robot_side is not None
            await until(lambda: len(robot_side.track_publications) == 2, "both tracks announced")
            # Nothing is decoded before a reader asks (auto_subscribe is off).
            assert not any(p.subscribed for p in robot_side.track_publications.values())
            assert media.cameras() == ["camera"]
            with pytest.raises(UsageError, match=r"no camera named 'rear'; its cameras: camera"):
                await media.watch_camera(lambda f: None, camera="rear", timeout=2.0)

            frames: list[VideoFrame] = []
            watching = await media.watch_camera(frames.append, camera="camera")
            await until(lambda: len(frames) >= 3, "three camera frames")
            chunks: list[AudioChunk] = []
            listening = await media.listen(chunks.append)
            await until(lambda: sum(c.duration_s for c in chunks) >= 1.0, "a second of audio")

            last = frames[-1]
            assert (last.width, last.height, last.track) == (WIDTH, HEIGHT, "camera")
            assert [f.sequence for f in frames[:3]] == [1, 2, 3]
            for where, got in quadrant_colours(last).items():
                want = QUADRANTS[where]
                assert all(abs(g - w) <= TOLERANCE for g, w in zip(got, want, strict=True)), (
                    where,
                    got,
                    want,
                )
            assert {(c.sample_rate, c.channels, c.track) for c in chunks} == {
                (48000, 1, "microphone")
            }
            assert abs(dominant_hz(chunks[-50:]) - MIC_HZ) < 15

            await watching.close()
            await listening.close()
            # The last reader gone, the tracks are unsubscribed again.
            await until(
                lambda: not any(p.subscribed for p in robot_side.track_publications.values()),
                "the tracks unsubscribed",
            )

            speaker = await media.open_speaker(SPEAKER_RATE, 1)
            await until(lambda: published_by(endpoint, "operator") == [SPEAKER_TRACK], "published")
            for start in range(0, SPEAKER_RATE, 1000):  # a second in odd-sized pieces
                await speaker.play(tone(SPEAKER_HZ, SPEAKER_RATE, 1000 / SPEAKER_RATE, start))
            await speaker.drain()
            await until(lambda: sum(c.duration_s for c in heard) >= 0.5, "the robot hearing it")
            await speaker.close()
            await until(lambda: ended == [f"operator/{SPEAKER_TRACK}"], "on_end")
        finally:
            await link.close()
    assert {c.track for c in heard} == {f"operator/{SPEAKER_TRACK}"}
    loud = [c for c in heard if np.abs(c.array()).max() > 1000]
    assert abs(dominant_hz(loud[-25:]) - SPEAKER_HZ) < 15


@pytest.mark.livekit
async def test_a_watchers_camera_survives_a_robot_restart_and_it_may_not_speak(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    watcher = client(livekit, room_name, "watcher", can_publish_data=False)
    mute = client(livekit, room_name, "no-media", can_publish=False)
    frames: list[VideoFrame] = []
    async with robot(livekit, room_name) as endpoint:
        await watcher.open(_Sink())
        await mute.open(_Sink())
        assert watcher.media is not None and mute.media is not None
        watching = await watcher.media.watch_camera(frames.append)
        await until(lambda: bool(frames), "a frame for the watcher")
        with pytest.raises(ObserveOnly, match="observe credential"):
            await watcher.media.open_speaker(16000, 1)
        with pytest.raises(AuthError, match="canPublish"):
            await mute.media.open_speaker(16000, 1)
        await asyncio.sleep(0.5)  # a track published anyway would be announced by now
        assert published_by(endpoint, "watcher") == []
        assert published_by(endpoint, "no-media") == []
    try:
        # The robot left; it comes back (same identity) with a smaller camera of the same name.
        await until(lambda: watcher.media is not None and not watcher.media.cameras(), "gone")
        before = len(frames)
        token = mint_token(livekit.api_key, livekit.api_secret, room_name, ROBOT, robot=True)
        back = LiveKitRobotEndpoint(livekit.url, token)
        await back.open(lambda payload, received_us, lossy=False: None)
        try:
            assert back.media is not None
            camera = await back.media.open_camera("camera", WIDTH // 2, HEIGHT // 2)
            small = bytes(WIDTH // 2 * HEIGHT // 2 * 3)
            deadline = time.monotonic() + BOUND_S
            while not any(f.width == WIDTH // 2 for f in frames[before:]):
                assert time.monotonic() < deadline, "no frame from the robot that came back"
                camera.push(small, WIDTH // 2, HEIGHT // 2)
                await asyncio.sleep(0.1)
        finally:
            await back.close()
        sequences = [f.sequence for f in frames]
        assert sequences == sorted(sequences)  # one reader, one count, across the restart
        await watching.close()
    finally:
        await watcher.close()
        await mute.close()
