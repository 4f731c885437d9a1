"""The camera and microphone of a recording, for `--replay`: `ReplayMedia`, a MediaLink.

The replay (replay.py) hands it each `/camera` frame and `/microphone` block
when it plays it, on the same timeline as the telemetry; it delivers them to
the readers subscribed then, as any link does: later loop turns, newest-wins
video per reader, every audio block in order, nothing cached. The frames carry
the time they were received at when recorded, as the telemetry does.

Which camera and microphone there are comes from the file's channels: a
complete file's summary names them all at open, so a recording without a
camera is NoCamera at once (NoMicrophone likewise). A file cut short has no
summary: its media channels are found as the replay reaches them, and a
reader waits for one up to its timeout, or until the replay ended.

A recording has no speaker: `open_speaker` is ReadOnlySource (exit 2).
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Mapping

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.model.waits import wait_for
from asimov_cli.recording.format import CAMERA_TOPIC, MICROPHONE_TOPIC, TRACK_KEY
from asimov_cli.session.errors import NoCamera, NoMicrophone, ReadOnlySource, UsageError
from asimov_cli.session.media import (
    DEFAULT_MEDIA_TIMEOUT_S,
    AudioHandler,
    MediaLink,
    MediaSubscription,
    Speaker,
    VideoHandler,
)
from asimov_cli.transports.media_fanout import FrameReader

_DEFAULT_TRACK = {CAMERA_TOPIC: "camera", MICROPHONE_TOPIC: "microphone"}


class _Listener:
    """One reader of the microphone: every block, in order, on later loop turns."""

    def __init__(self, media: ReplayMedia, on_chunk: AudioHandler) -> None:
        self._media = media
        self._on_chunk = on_chunk

    def offer(self, chunk: AudioChunk) -> None:
        asyncio.get_running_loop().call_soon(self._deliver, chunk)

    def _deliver(self, chunk: AudioChunk) -> None:
        if self in self._media.listeners:
            self._on_chunk(chunk)

    async def close(self) -> None:
        with contextlib.suppress(ValueError):
            self._media.listeners.remove(self)


class ReplayMedia(MediaLink):
    """A recording's camera and microphone; see the module docstring.

    `channels` are the media channels known at open (topic -> the channel's
    metadata); `complete` says they are all there are (the file's summary).
    """

    def __init__(
        self, description: str, channels: Mapping[str, Mapping[str, str]], *, complete: bool
    ) -> None:
        self._description = description
        self._tracks: dict[str, str] = {}  # topic -> track name
        self._complete = complete
        self._changed = asyncio.Event()
        self.watchers: list[FrameReader] = []
        self.listeners: list[_Listener] = []
        self._sequence = 0
        for topic, metadata in channels.items():
            self.found(topic, metadata)

    # ------------------------------------------------------- the replay's side
    def knows(self, topic: str) -> bool:
        """Whether the channel `topic` was found (at open, or since)."""
        return topic in self._tracks

    def found(self, topic: str, metadata: Mapping[str, str]) -> None:
        """The replay reached a media channel (a file cut short names them as they come)."""
        if topic in _DEFAULT_TRACK and topic not in self._tracks:
            self._tracks[topic] = metadata.get(TRACK_KEY) or _DEFAULT_TRACK[topic]
            self._wake()

    def ended(self) -> None:
        """The replay played the whole file: no channel will be found any more."""
        self._complete = True
        self._wake()

    def track(self, topic: str) -> str:
        """The track name of media channel `topic` (its default when not found)."""
        return self._tracks.get(topic, _DEFAULT_TRACK[topic])

    @property
    def readers(self) -> int:
        """Subscriptions open now (the replay starts once someone reads)."""
        return len(self.watchers) + len(self.listeners)

    def deliver_frame(self, frame: VideoFrame) -> None:
        """A recorded frame, to every camera reader now."""
        self._sequence += 1
        numbered = VideoFrame(
            frame.width, frame.height, frame.rgb, frame.received_us, frame.track, self._sequence
        )
        for watcher in list(self.watchers):
            watcher.offer(numbered)

    def deliver_audio(self, chunk: AudioChunk) -> None:
        """A recorded block of audio, to every microphone reader now."""
        for listener in list(self.listeners):
            listener.offer(chunk)

    def _wake(self) -> None:
        self._changed.set()
        self._changed = asyncio.Event()

    # -------------------------------------------------------------- MediaLink
    def cameras(self) -> list[str]:
        camera = self._tracks.get(CAMERA_TOPIC)
        return [camera] if camera is not None else []

    async def _wait_for(self, topic: str, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while topic not in self._tracks and not self._complete:
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            with contextlib.suppress(TimeoutError):
                await wait_for(self._changed.wait(), left)
        return topic in self._tracks

    async def watch_camera(
        self,
        on_frame: VideoHandler,
        *,
        camera: str | None = None,
        timeout: float = DEFAULT_MEDIA_TIMEOUT_S,
    ) -> MediaSubscription:
        if not await self._wait_for(CAMERA_TOPIC, timeout):
            raise NoCamera(f"{self._description} holds no camera frames")
        if camera is not None and camera not in self.cameras():
            raise UsageError(
                f"{self._description} has no camera named {camera!r}; its camera: "
                f"{', '.join(self.cameras())}"
            )
        watcher = FrameReader(on_frame, self.watchers.remove)  # newest-wins, a later turn
        self.watchers.append(watcher)
        return watcher

    async def listen(
        self, on_chunk: AudioHandler, *, timeout: float = DEFAULT_MEDIA_TIMEOUT_S
    ) -> MediaSubscription:
        if not await self._wait_for(MICROPHONE_TOPIC, timeout):
            raise NoMicrophone(f"{self._description} holds no microphone audio")
        listener = _Listener(self, on_chunk)
        self.listeners.append(listener)
        return listener

    async def open_speaker(self, sample_rate: int, channels: int) -> Speaker:
        raise ReadOnlySource(f"{self._description} has no speaker to play to; nothing was sent")
