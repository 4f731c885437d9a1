"""The robot's camera, microphone and speaker as a participant in a LiveKit room.

A camera is a `VideoSource` published as a camera track; each pushed RGB24
frame goes to the SDK without waiting (its encoder drops what it cannot keep
up with). A microphone is a PCM audio track (asimov_cli/transports/
livekit_audio.py). The speaker is every audio track another participant
publishes: the robot's room is joined without auto-subscribe, so once
`on_speaker` is given each is subscribed by hand and read at 48 kHz, its
chunks named "identity/track"; `on_end` follows when it is unpublished or its
participant leaves.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from typing import Any

from livekit import rtc
from livekit.rtc.participant import PublishTrackError

from asimov_cli.media.frames import PCM_SAMPLE_BYTES, AudioChunk
from asimov_cli.model.text import escape_control
from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import LinkError, UsageError
from asimov_cli.session.media import (
    CameraOut,
    MicrophoneOut,
    RobotMedia,
    SpeakerEndHandler,
    SpeakerHandler,
)
from asimov_cli.transports.livekit_audio import AudioOut, channels_of, check_format, read_audio

log = logging.getLogger(__name__)


class _Camera(CameraOut):
    def __init__(self, name: str, source: rtc.VideoSource) -> None:
        self.name = name
        self.source = source
        self.pushed = 0
        self.closed = False  # the endpoint closed: frames are dropped

    def push(self, rgb: bytes, width: int, height: int) -> None:
        if len(rgb) != width * height * 3:
            raise ValueError(f"an RGB24 frame of {width}x{height} is {width * height * 3} bytes")
        if self.closed:
            return
        self.source.capture_frame(rtc.VideoFrame(width, height, rtc.VideoBufferType.RGB24, rgb))
        self.pushed += 1


class _Microphone(MicrophoneOut):
    def __init__(self, out: AudioOut) -> None:
        self.out = out

    async def push(self, pcm: bytes) -> None:
        out = self.out
        if out.closed:  # the endpoint closed: dropped, at the pace it would have played
            await asyncio.sleep(len(pcm) / (PCM_SAMPLE_BYTES * out.channels * out.sample_rate))
            return
        await out.push(pcm)


class LiveKitRobotMedia(RobotMedia):
    """Media of a `LiveKitRobotEndpoint`: `attach` it to the room before connecting."""

    def __init__(self, timeout: float) -> None:
        self._timeout = timeout
        self._room: rtc.Room | None = None
        self._cameras: list[tuple[_Camera, rtc.LocalTrackPublication]] = []
        self._microphones: list[_Microphone] = []
        self._on_chunk: SpeakerHandler | None = None
        self._on_end: SpeakerEndHandler | None = None
        self._heard: dict[str, asyncio.Task[None]] = {}  # "identity/track" -> its reader

    def attach(self, room: rtc.Room) -> None:
        self._room = room
        room.on("track_published", self._on_track_published)
        room.on("track_subscribed", self._on_track_subscribed)
        room.on("track_unpublished", self._on_track_gone)
        room.on("track_unsubscribed", self._on_track_unsubscribed)
        room.on("participant_disconnected", self._on_participant_left)

    def joined(self) -> None:
        """Once connected: the tracks already in the room are subscribed too."""
        self._subscribe_all()

    def _joined_room(self) -> rtc.Room:
        room = self._room
        if room is None or not room.isconnected():
            raise LinkError("the robot is not in its room: open the endpoint first")
        return room

    async def open_camera(self, name: str, width: int, height: int) -> CameraOut:
        if width <= 0 or height <= 0:
            raise UsageError(f"a camera of {width}x{height} pixels")
        room = self._joined_room()
        source = rtc.VideoSource(width, height)
        track = rtc.LocalVideoTrack.create_video_track(name, source)
        options = rtc.TrackPublishOptions(source=rtc.TrackSource.SOURCE_CAMERA, simulcast=False)
        try:
            publication = await wait_for(
                room.local_participant.publish_track(track, options), self._timeout
            )
        except TimeoutError:
            raise LinkError(f"publishing the camera {name!r} timed out") from None
        except PublishTrackError as exc:
            raise LinkError(f"cannot publish the camera {name!r}: {exc.message}") from None
        camera = _Camera(name, source)
        self._cameras.append((camera, publication))
        return camera

    async def open_microphone(self, name: str, sample_rate: int, channels: int) -> MicrophoneOut:
        check_format(sample_rate, channels)
        out = AudioOut(self._joined_room(), name, sample_rate, channels, self._timeout)
        await out.publish()
        microphone = _Microphone(out)
        self._microphones.append(microphone)
        return microphone

    # -------------------------------------------------------------- speaker
    def on_speaker(self, on_chunk: SpeakerHandler, on_end: SpeakerEndHandler) -> None:
        self._on_chunk, self._on_end = on_chunk, on_end
        if self._room is not None and self._room.isconnected():
            self._subscribe_all()

    def _subscribe_all(self) -> None:
        room = self._room
        if room is None or self._on_chunk is None:
            return
        for participant in room.remote_participants.values():
            for publication in participant.track_publications.values():
                self._on_track_published(publication, participant)

    def _on_track_published(
        self, publication: rtc.RemoteTrackPublication, participant: rtc.RemoteParticipant
    ) -> None:
        if self._on_chunk is None or publication.kind != rtc.TrackKind.KIND_AUDIO:
            return
        if publication.track is not None:
            self._on_track_subscribed(publication.track, publication, participant)
        elif not publication.subscribed:
            publication.set_subscribed(True)

    def _on_track_subscribed(
        self,
        track: rtc.Track,
        publication: rtc.RemoteTrackPublication,
        participant: rtc.RemoteParticipant,
    ) -> None:
        if self._on_chunk is None or publication.kind != rtc.TrackKind.KIND_AUDIO:
            return
        key = f"{participant.identity}/{publication.name}"
        if key in self._heard:
            return
        reader = asyncio.get_running_loop().create_task(
            read_audio(track, channels_of(publication), key, self._hear)
        )
        self._heard[key] = reader
        reader.add_done_callback(lambda done: self._reader_done(key, done))

    def _hear(self, chunk: AudioChunk) -> None:
        if self._on_chunk is not None:
            self._on_chunk(chunk)

    def _on_track_gone(self, publication: rtc.RemoteTrackPublication, participant: Any) -> None:
        self._end(f"{participant.identity}/{publication.name}")

    def _on_track_unsubscribed(
        self, track: Any, publication: rtc.RemoteTrackPublication, participant: Any
    ) -> None:
        self._end(f"{participant.identity}/{publication.name}")

    def _on_participant_left(self, participant: rtc.RemoteParticipant) -> None:
        prefix = f"{participant.identity}/"
        for key in [k for k in self._heard if k.startswith(prefix)]:
            self._end(key)

    def _end(self, key: str) -> None:
        reader = self._heard.pop(key, None)
        if reader is None:
            return
        reader.cancel()
        if self._on_end is not None:
            try:
                self._on_end(key)
            except Exception:
                log.exception("the speaker's end handler failed for %s", escape_control(key))

    def _reader_done(self, key: str, reader: asyncio.Task[None]) -> None:
        if self._heard.get(key) is reader:
            self._end(key)  # the stream ended by itself

    async def close(self) -> None:
        """Stop hearing and close the sources, before the room is left."""
        self._on_chunk = self._on_end = None
        readers, self._heard = list(self._heard.values()), {}
        for reader in readers:
            reader.cancel()
        if readers:
            await asyncio.wait(readers, timeout=2.0)
        for microphone in self._microphones:
            await microphone.out.close()
        for camera, _ in self._cameras:
            camera.closed = True
            with contextlib.suppress(Exception):
                await camera.source.aclose()
        self._cameras, self._microphones = [], []
