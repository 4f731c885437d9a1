"""`MediaRecorder`: the robot's camera and microphone into a session's recording.

    async with MediaRecorder(recorder, transport.media, camera=None, camera_fps=5, audio=True):
        ...  # the session runs; frames and audio go to the file in the background

Entering never waits: the camera and the microphone are subscribed in
background tasks, through the link's `MediaLink` like any other reader (the
dashboard's panel may watch the same camera). A link without media (the UDP
lane), a robot with no camera or microphone within `track_wait_s`, or no
camera of the `--camera` name: the recording goes on without it, with one
warning in the log (stderr), never a failure.

Frames are taken evenly, at most `camera_fps` a second (`FramePicker`), and
JPEG-encoded in a worker thread, one at a time: a frame taken while the last
one is still encoding waits, and a newer one replaces it (newest wins), so the
event loop that runs the session never waits for an encoder. Audio is every
chunk, grouped into messages of about `AUDIO_GROUP_S`. Leaving writes the last
frame being encoded and the audio held, then the `media` metadata record:
which tracks were recorded, the frame limit and the counts.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable
from types import TracebackType

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.recording.format import CAMERA_TOPIC, MEDIA_METADATA, MICROPHONE_TOPIC, TRACK_KEY
from asimov_cli.recording.media_codec import encode_audio, encode_frame
from asimov_cli.recording.writer import Recorder
from asimov_cli.session.errors import AsimovError, RecordingFailed
from asimov_cli.session.media import MediaLink, MediaSubscription

log = logging.getLogger(__name__)

DEFAULT_CAMERA_FPS = 5.0
AUDIO_GROUP_S = 0.1
TRACK_WAIT_S = 10.0
"""How long the recorder waits for the robot's camera or microphone track before saying so."""


class FramePicker:
    """Which frames to keep for at most `fps` a second, evenly spread.

    The frames taken sit on a grid of 1/fps s (a frame within a tenth of a
    period of its slot counts, for a camera's jitter): from a 10 fps camera,
    5 fps takes every other frame, 4 fps two of every five. After a gap (the
    camera stalled) the grid starts again at the next frame.
    """

    def __init__(self, fps: float) -> None:
        if not 0 < fps < float("inf"):
            raise ValueError(f"a camera frame rate must be positive, got {fps}")
        self.period_us = 1e6 / fps
        self._due: float | None = None

    def take(self, time_us: int) -> bool:
        """True to keep the frame received at `time_us` (µs, never going back)."""
        slack = self.period_us / 10
        if self._due is not None and time_us < self._due - slack:
            return False
        if self._due is None or time_us - self._due >= self.period_us:
            self._due = time_us + self.period_us
        else:
            self._due += self.period_us
        return True


class MediaRecorder:
    """Records a link's camera and microphone beside a session; see the module docstring."""

    def __init__(
        self,
        recorder: Recorder,
        media: MediaLink | None,
        *,
        camera: str | None = None,
        camera_fps: float = DEFAULT_CAMERA_FPS,
        audio: bool = True,
        track_wait_s: float = TRACK_WAIT_S,
    ) -> None:
        self._recorder = recorder
        self._media = media
        self._camera = camera
        self._picker = FramePicker(camera_fps) if camera_fps > 0 else None
        self.camera_fps = camera_fps
        self.audio = audio
        self._wait_s = track_wait_s
        self._tasks: list[asyncio.Task[None]] = []
        self._subscriptions: list[MediaSubscription] = []
        self.camera_track: str | None = None  # once a frame was recorded
        self.microphone_track: str | None = None
        self.frames = 0  # frames written
        self.frames_replaced = 0  # taken, then replaced by a newer one while encoding
        self.audio_s = 0.0  # seconds of audio written
        self._encoding: asyncio.Future[bytes] | None = None
        self._waiting: VideoFrame | None = None  # taken while another was encoding
        self._held: list[AudioChunk] = []
        self._stopped = False

    # ----------------------------------------------------------- lifecycle
    async def __aenter__(self) -> MediaRecorder:
        wanted = [what for what, on in (("camera", self._picker), ("microphone", self.audio)) if on]
        if not wanted:
            return self
        if self._media is None:
            log.warning("recording without the %s: this link carries none", " or ".join(wanted))
            return self
        if self._picker is not None:
            self._tasks.append(asyncio.create_task(self._watch(self._media)))
        if self.audio:
            self._tasks.append(asyncio.create_task(self._listen(self._media)))
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for task in self._tasks:
            task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task
        for subscription in self._subscriptions:
            await subscription.close()
        while self._encoding is not None:  # the frame being encoded, then the one waiting
            with contextlib.suppress(asyncio.CancelledError):
                await asyncio.wait({self._encoding})  # its callback, _encoded, wrote it
        self._flush_audio()
        if not self._stopped:
            self._write(lambda: self._recorder.add_metadata(MEDIA_METADATA, self.summary()))
        self._stopped = True

    def summary(self) -> dict[str, str]:
        """What was recorded, as the `media` metadata record says it."""
        return {
            "camera": self.camera_track or ("none" if self._picker is not None else "off"),
            "camera_fps_limit": f"{self.camera_fps:g}",
            "camera_frames": str(self.frames),
            "microphone": self.microphone_track or ("none" if self.audio else "off"),
            "audio_s": f"{self.audio_s:.3f}",
        }

    # -------------------------------------------------------------- camera
    async def _watch(self, media: MediaLink) -> None:
        try:
            subscription = await media.watch_camera(
                self._on_frame, camera=self._camera, timeout=self._wait_s
            )
        except AsimovError as error:  # NoCamera, or none of that name (the names listed)
            log.warning("recording without the camera: %s", error)
            return
        self._subscriptions.append(subscription)

    def _on_frame(self, frame: VideoFrame) -> None:
        if self._stopped or self._picker is None or not self._picker.take(frame.received_us):
            return
        if self._encoding is not None:
            if self._waiting is not None:
                self.frames_replaced += 1
            self._waiting = frame  # newest wins
            return
        self._encode(frame)

    def _encode(self, frame: VideoFrame) -> None:
        loop = asyncio.get_running_loop()
        self._encoding = loop.run_in_executor(None, encode_frame, frame)
        self._encoding.add_done_callback(lambda done: self._encoded(done, frame))

    def _encoded(self, done: asyncio.Future[bytes], frame: VideoFrame) -> None:
        self._encoding = None
        if not done.cancelled() and done.exception() is None and not self._stopped:
            payload = done.result()

            def add() -> None:
                if self.camera_track is None:
                    self.camera_track = frame.track
                    self._recorder.open_media_channel(CAMERA_TOPIC, {TRACK_KEY: frame.track})
                self._recorder.add_media(
                    CAMERA_TOPIC, payload, frame.received_us, frame.received_us
                )
                self.frames += 1

            self._write(add)
        elif not done.cancelled() and done.exception() is not None:
            log.warning("a camera frame was not recorded: %s", done.exception())
        waiting, self._waiting = self._waiting, None
        if waiting is not None and not self._stopped:
            self._encode(waiting)

    # ---------------------------------------------------------- microphone
    async def _listen(self, media: MediaLink) -> None:
        try:
            subscription = await media.listen(self._on_chunk, timeout=self._wait_s)
        except AsimovError as error:
            log.warning("recording without the microphone: %s", error)
            return
        self._subscriptions.append(subscription)

    def _on_chunk(self, chunk: AudioChunk) -> None:
        if self._stopped:
            return
        if self._held and (
            self._held[0].sample_rate != chunk.sample_rate
            or self._held[0].channels != chunk.channels
        ):
            self._flush_audio()
        self._held.append(chunk)
        if sum(c.duration_s for c in self._held) >= AUDIO_GROUP_S - 1e-9:
            self._flush_audio()

    def _flush_audio(self) -> None:
        """Write the chunks held as one RawAudio: logged when the last came, stamped its start."""
        held, self._held = self._held, []
        if not held or self._stopped:
            return
        first, last = held[0], held[-1]
        duration = sum(c.duration_s for c in held)
        start_us = last.received_us - round(duration * 1e6)
        payload = encode_audio(
            b"".join(c.pcm for c in held), first.sample_rate, first.channels, start_us
        )

        def add() -> None:
            if self.microphone_track is None:
                self.microphone_track = first.track
                metadata = {
                    TRACK_KEY: first.track,
                    "sample_rate": str(first.sample_rate),
                    "channels": str(first.channels),
                }
                self._recorder.open_media_channel(MICROPHONE_TOPIC, metadata)
            self._recorder.add_media(
                MICROPHONE_TOPIC, payload, last.received_us, start_us, seconds=duration
            )
            self.audio_s += duration

        self._write(add)

    # --------------------------------------------------------------- writes
    def _write(self, write: Callable[[], object]) -> None:
        """Run one write; a failed file stops the media and is the session's fault."""
        try:
            write()
        except RecordingFailed as error:
            self._stopped = True
            if self._recorder.on_failure is not None:
                self._recorder.on_failure(error)
