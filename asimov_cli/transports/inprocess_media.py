"""The camera, microphone and speaker of the in-process link (`--sim`).

The simulator's pixels and samples reach the client as they would over a
network, through the same `MediaLink` contract: later loop turns, never inline;
newest-wins video per reader; every audio chunk in order; and a speaker that
takes audio at about real time (it runs at most `SPEAKER_AHEAD_S` ahead of the
clock, as LiveKit's audio source queue does).
"""

from __future__ import annotations

import asyncio
import contextlib
import time

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import NoCamera, NoMicrophone, ObserveOnly, UsageError
from asimov_cli.session.media import (
    DEFAULT_MEDIA_TIMEOUT_S,
    AudioHandler,
    CameraOut,
    MediaLink,
    MediaSubscription,
    MicrophoneOut,
    RobotMedia,
    Speaker,
    SpeakerEndHandler,
    SpeakerHandler,
    VideoHandler,
)
from asimov_cli.wire.codec import now_us

SPEAKER_AHEAD_S = 0.2
CLIENT_IDENTITY = "sim-client"  # who the speaker's audio comes from, as the robot sees it
SPEAKER_TRACK = "asimov-speaker"


class InProcessMedia:
    """Both ends of the in-process link's media: `client` (a MediaLink), `robot` (RobotMedia)."""

    def __init__(self, *, watch_only: bool = False) -> None:
        self.watch_only = watch_only
        self.client = _ClientMedia(self)
        self.robot = _RobotMedia(self)
        self.cameras: dict[str, _Camera] = {}
        self.microphone: str | None = None
        self.listeners: list[_Listener] = []
        self.on_speaker: SpeakerHandler | None = None
        self.on_speaker_end: SpeakerEndHandler | None = None
        self.changed = asyncio.Event()  # a track was published: waiting readers look again

    def published(self) -> None:
        self.changed.set()
        self.changed = asyncio.Event()


class _Watcher:
    """One reader of one camera: newest-wins, delivered on a later loop turn."""

    def __init__(self, camera: _Camera, on_frame: VideoHandler) -> None:
        self._camera = camera
        self._on_frame = on_frame
        self._pending: VideoFrame | None = None
        self.open = True

    def offer(self, frame: VideoFrame) -> None:
        scheduled = self._pending is not None
        self._pending = frame  # replaces one not yet delivered
        if not scheduled:
            asyncio.get_running_loop().call_soon(self._deliver)

    def _deliver(self) -> None:
        frame, self._pending = self._pending, None
        if frame is not None and self.open:
            self._on_frame(frame)

    async def close(self) -> None:
        self.open = False
        with contextlib.suppress(ValueError):
            self._camera.watchers.remove(self)


class _Camera(CameraOut):
    def __init__(self, name: str) -> None:
        self.name = name
        self.watchers: list[_Watcher] = []
        self.sequence = 0

    @property
    def watched(self) -> bool:
        return bool(self.watchers)

    def push(self, rgb: bytes, width: int, height: int) -> None:
        if not self.watchers:
            return  # nobody subscribed: nothing is decoded or kept, as over LiveKit
        self.sequence += 1
        frame = VideoFrame(width, height, bytes(rgb), now_us(), self.name, self.sequence)
        for watcher in list(self.watchers):
            watcher.offer(frame)


class _Listener:
    def __init__(self, media: InProcessMedia, on_chunk: AudioHandler) -> None:
        self._media = media
        self.on_chunk = on_chunk
        self.open = True

    def deliver(self, chunk: AudioChunk) -> None:
        if self.open:
            self.on_chunk(chunk)

    async def close(self) -> None:
        self.open = False
        with contextlib.suppress(ValueError):
            self._media.listeners.remove(self)


class _Microphone(MicrophoneOut):
    def __init__(self, media: InProcessMedia, name: str, sample_rate: int, channels: int) -> None:
        self._media = media
        self.name = name
        self.sample_rate = sample_rate
        self.channels = channels

    @property
    def heard(self) -> bool:
        return bool(self._media.listeners)

    async def push(self, pcm: bytes) -> None:
        listeners = list(self._media.listeners)
        if not listeners:
            return
        chunk = AudioChunk(self.sample_rate, self.channels, bytes(pcm), now_us(), self.name)
        loop = asyncio.get_running_loop()
        for listener in listeners:
            loop.call_soon(listener.deliver, chunk)


class _ClientMedia(MediaLink):
    def __init__(self, media: InProcessMedia) -> None:
        self._media = media

    def cameras(self) -> list[str]:
        return list(self._media.cameras)

    async def _wait_for(self, ready: object, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while True:
            if callable(ready) and ready():
                return True
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            with contextlib.suppress(TimeoutError):
                await wait_for(self._media.changed.wait(), left)

    async def watch_camera(
        self,
        on_frame: VideoHandler,
        *,
        camera: str | None = None,
        timeout: float = DEFAULT_MEDIA_TIMEOUT_S,
    ) -> MediaSubscription:
        cameras = self._media.cameras
        wanted = (lambda: camera in cameras) if camera is not None else (lambda: bool(cameras))
        if not await self._wait_for(wanted, timeout):
            if not cameras:
                raise NoCamera(f"the simulated robot published no camera within {timeout:g} s")
            names = ", ".join(cameras)
            raise UsageError(f"the robot has no camera named {camera!r}; its cameras: {names}")
        track = cameras[camera] if camera is not None else next(iter(cameras.values()))
        watcher = _Watcher(track, on_frame)
        track.watchers.append(watcher)
        return watcher

    async def listen(
        self, on_chunk: AudioHandler, *, timeout: float = DEFAULT_MEDIA_TIMEOUT_S
    ) -> MediaSubscription:
        if not await self._wait_for(lambda: self._media.microphone is not None, timeout):
            raise NoMicrophone(f"the simulated robot published no microphone within {timeout:g} s")
        listener = _Listener(self._media, on_chunk)
        self._media.listeners.append(listener)
        return listener

    async def open_speaker(self, sample_rate: int, channels: int) -> Speaker:
        if self._media.watch_only:
            raise ObserveOnly("an observe credential may not use the robot's speaker")
        return _Speaker(self._media, sample_rate, channels)


class _Speaker(Speaker):
    """Hands audio to the robot's speaker handler at about real time."""

    def __init__(self, media: InProcessMedia, sample_rate: int, channels: int) -> None:
        self._media = media
        self._rate = sample_rate
        self._channels = channels
        self._played_until = time.monotonic()  # when what was handed over ends playing
        self._closed = False
        self.track = f"{CLIENT_IDENTITY}/{SPEAKER_TRACK}"

    async def play(self, pcm: bytes) -> None:
        if self._closed:
            raise RuntimeError("the speaker is closed")
        chunk = AudioChunk(self._rate, self._channels, bytes(pcm), now_us(), self.track)
        now = time.monotonic()
        self._played_until = max(self._played_until, now) + chunk.duration_s
        handler = self._media.on_speaker
        if handler is not None:
            asyncio.get_running_loop().call_soon(handler, chunk)
        ahead = self._played_until - now - SPEAKER_AHEAD_S
        if ahead > 0:
            await asyncio.sleep(ahead)

    def silence(self) -> None:
        self._played_until = time.monotonic()  # what was handed over is all it heard

    async def drain(self) -> None:
        left = self._played_until - time.monotonic()
        if left > 0:
            await asyncio.sleep(left)

    async def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        end = self._media.on_speaker_end
        if end is not None:
            asyncio.get_running_loop().call_soon(end, self.track)


class _RobotMedia(RobotMedia):
    def __init__(self, media: InProcessMedia) -> None:
        self._media = media

    async def open_camera(self, name: str, width: int, height: int) -> CameraOut:
        camera = self._media.cameras.setdefault(name, _Camera(name))
        self._media.published()
        return camera

    async def open_microphone(self, name: str, sample_rate: int, channels: int) -> MicrophoneOut:
        self._media.microphone = name
        self._media.published()
        return _Microphone(self._media, name, sample_rate, channels)

    def on_speaker(self, on_chunk: SpeakerHandler, on_end: SpeakerEndHandler) -> None:
        self._media.on_speaker = on_chunk
        self._media.on_speaker_end = on_end
