"""`LiveKitMedia`: the robot's camera, microphone and speaker for a `LiveKitTransport`.

The robot's video and audio tracks are those its participant publishes, as
the SDK keeps them (`participant.track_publications`: the ones there at the
join, then `track_published` and `track_unpublished`). Rooms are joined
without auto-subscribe, so nothing is decoded until a reader asks: the first
reader of a track subscribes it and starts one stream (video converted to
RGB24 by the SDK's native code, audio at 48 kHz: asimov_cli/transports/
livekit_audio.py), its readers share it (asimov_cli/transports/media_fanout.py),
and the last to leave unsubscribes it. A reader is bound to a track by name:
when the robot leaves the stream stops (its readers see no frames); when it
comes back and publishes the same name again, or the client joins the room
again, the stream starts again for the readers still there.

The speaker is an audio track of this client's, `asimov-speaker`; an observe
credential may not publish one (ObserveOnly), nor a token without canPublish
(AuthError), and nothing is published then.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable
from typing import Any

from livekit import rtc
from livekit.rtc.room import EventTypes

from asimov_cli.model.text import escape_control
from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import AuthError, LinkError, NoCamera, NoMicrophone, ObserveOnly
from asimov_cli.session.media import (
    DEFAULT_MEDIA_TIMEOUT_S,
    AudioHandler,
    MediaLink,
    MediaSubscription,
    Speaker,
    VideoHandler,
)
from asimov_cli.transports.livekit_audio import AudioOut, channels_of, check_format, read_audio
from asimov_cli.transports.media_fanout import Changes, Feed, wait_for_track
from asimov_cli.wire.codec import now_us

SPEAKER_TRACK = "asimov-speaker"
VIDEO = rtc.TrackKind.KIND_VIDEO
AUDIO = rtc.TrackKind.KIND_AUDIO

log = logging.getLogger(__name__)

_ROOM_EVENTS: tuple[EventTypes, ...] = (
    "participant_connected",
    "participant_disconnected",
    "data_track_published",  # the robot is found by its data track
    "track_published",
    "track_unpublished",
    "track_subscribed",
    "track_unsubscribed",
    "disconnected",
)


class _Binding:
    """A feed's publication, the track it was subscribed as, and the task decoding it."""

    def __init__(self, publication: rtc.RemoteTrackPublication) -> None:
        self.publication = publication
        self.track: rtc.Track | None = None
        self.task: asyncio.Task[None] | None = None


class LiveKitMedia(MediaLink):
    """The media of the room `room()` returns, from the participant `robot()` returns.

    `attach(room)` is called for every room the transport joins, before it
    connects; `close()` when the transport closes.
    """

    def __init__(
        self,
        room: Callable[[], rtc.Room | None],
        robot: Callable[[], rtc.RemoteParticipant | None],
        *,
        watch_only: bool,
        publish_timeout: float,
    ) -> None:
        self._room = room
        self._robot = robot
        self._watch_only = watch_only
        self._publish_timeout = publish_timeout
        self._changes = Changes()
        self._feeds: dict[tuple[int, str], Feed] = {}
        self._bindings: dict[tuple[int, str], _Binding] = {}
        self._tasks: set[asyncio.Task[None]] = set()
        self._speakers: list[_LiveKitSpeaker] = []

    def attach(self, room: rtc.Room) -> None:
        """Follow the tracks of `room` (a new room after a rejoin)."""
        for event in _ROOM_EVENTS:
            room.on(event, self._on_room_event)
        room.on("track_subscription_failed", self._on_subscription_failed)

    def _on_room_event(self, *_: Any) -> None:
        self._refresh()

    def _on_subscription_failed(
        self, participant: rtc.RemoteParticipant, sid: str, error: str
    ) -> None:
        log.warning(
            "subscribing to %s's track %s failed: %s",
            escape_control(participant.identity),
            sid,
            escape_control(error),
        )

    # ------------------------------------------------------------- tracks
    def _publications(self, kind: int) -> list[rtc.RemoteTrackPublication]:
        robot = self._robot()
        if robot is None:
            return []
        return [p for p in robot.track_publications.values() if p.kind == kind]

    def _names(self, kind: int) -> list[str]:
        names: list[str] = []
        for publication in self._publications(kind):
            if publication.name not in names:
                names.append(publication.name)
        return names

    def cameras(self) -> list[str]:
        return self._names(VIDEO)

    def _robot_name(self) -> str:
        robot = self._robot()
        return robot.identity if robot is not None else "?"

    async def watch_camera(
        self,
        on_frame: VideoHandler,
        *,
        camera: str | None = None,
        timeout: float = DEFAULT_MEDIA_TIMEOUT_S,
    ) -> MediaSubscription:
        name = await wait_for_track(
            self.cameras, camera, self._changes, timeout, robot=self._robot_name()
        )
        if name is None:
            raise NoCamera(
                f"robot {escape_control(self._robot_name())} published no video track "
                f"within {timeout:g} s"
            )
        reader = self._feed(VIDEO, name).add_frame_reader(on_frame)
        self._refresh()
        return reader

    async def listen(
        self, on_chunk: AudioHandler, *, timeout: float = DEFAULT_MEDIA_TIMEOUT_S
    ) -> MediaSubscription:
        names = lambda: self._names(AUDIO)  # noqa: E731
        name = await wait_for_track(names, None, self._changes, timeout)
        if name is None:
            raise NoMicrophone(
                f"robot {escape_control(self._robot_name())} published no audio track "
                f"within {timeout:g} s"
            )
        reader = self._feed(AUDIO, name).add_chunk_reader(on_chunk)
        self._refresh()
        return reader

    def _feed(self, kind: int, name: str) -> Feed:
        key = (kind, name)
        feed = self._feeds.get(key)
        if feed is None:
            feed = self._feeds[key] = Feed(name, lambda _: self._refresh())
        return feed

    def _refresh(self) -> None:
        """Bind every feed with readers to its publication now; stop the others."""
        for key, feed in list(self._feeds.items()):
            kind, name = key
            if not feed.readers:
                self._unbind(key, unsubscribe=True)
                del self._feeds[key]
                continue
            publication = next((p for p in self._publications(kind) if p.name == name), None)
            binding = self._bindings.get(key)
            if binding is not None and binding.publication is not publication:
                self._unbind(key, unsubscribe=publication is not None)
                binding = None
            if publication is None:
                continue
            if binding is None:
                binding = self._bindings[key] = _Binding(publication)
                if not publication.subscribed:
                    _subscribe(publication, True)  # the stream starts at track_subscribed
            track = publication.track
            if track is not binding.track:
                self._stop(binding)
                binding.track = track
                if track is not None:
                    binding.task = self._start(kind, feed, publication, track)
        self._changes.changed()

    def _start(
        self, kind: int, feed: Feed, publication: rtc.RemoteTrackPublication, track: rtc.Track
    ) -> asyncio.Task[None]:
        loop = asyncio.get_running_loop()
        if kind == VIDEO:
            task = loop.create_task(_read_video(track, feed))
        else:
            task = loop.create_task(
                read_audio(track, channels_of(publication), feed.name, feed.chunk)
            )
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    def _stop(self, binding: _Binding) -> None:
        task, binding.task, binding.track = binding.task, None, None
        if task is not None:
            task.cancel()

    def _unbind(self, key: tuple[int, str], *, unsubscribe: bool) -> None:
        binding = self._bindings.pop(key, None)
        if binding is None:
            return
        self._stop(binding)
        if unsubscribe:
            _subscribe(binding.publication, False)

    # ------------------------------------------------------------ speaker
    async def open_speaker(self, sample_rate: int, channels: int) -> Speaker:
        if self._watch_only:
            raise ObserveOnly(
                "an observe credential may not use the robot's speaker: nothing was published"
            )
        check_format(sample_rate, channels)
        room = self._room()
        if room is None or not room.isconnected():
            raise LinkError("not connected to the robot's room: the speaker cannot be opened")
        me = room.local_participant
        allowed = me.permissions.can_publish_sources
        if not me.permissions.can_publish or (
            allowed and rtc.TrackSource.SOURCE_MICROPHONE not in allowed
        ):
            raise AuthError(
                f"the LiveKit server does not let {escape_control(me.identity)} publish audio "
                "in this room (the token lacks canPublish): the speaker cannot be used"
            )
        out = AudioOut(room, SPEAKER_TRACK, sample_rate, channels, self._publish_timeout)
        await out.publish()
        speaker = _LiveKitSpeaker(out, self._speakers)
        self._speakers.append(speaker)
        return speaker

    async def close(self) -> None:
        """Stop every stream and unpublish the speakers (before the room is left)."""
        for speaker in list(self._speakers):
            await speaker.close()
        for feed in self._feeds.values():
            feed.frame_readers.clear()
            feed.chunk_readers.clear()
        self._refresh()
        tasks = list(self._tasks)
        for task in tasks:
            task.cancel()
        if tasks:
            await asyncio.wait(tasks, timeout=2.0)


class _LiveKitSpeaker(Speaker):
    def __init__(self, out: AudioOut, speakers: list[_LiveKitSpeaker]) -> None:
        self._out = out
        self._speakers = speakers

    async def play(self, pcm: bytes) -> None:
        await self._out.push(pcm)

    def silence(self) -> None:
        self._out.silence()

    async def drain(self) -> None:
        await self._out.drain()

    async def close(self) -> None:
        with contextlib.suppress(ValueError):
            self._speakers.remove(self)
        await self._out.close()


def _subscribe(publication: rtc.RemoteTrackPublication, subscribed: bool) -> None:
    """Ask the server for the track (or to stop); a publication already gone is not an error."""
    try:
        publication.set_subscribed(subscribed)
    except Exception as error:  # the SDK asserts on a handle its room has dropped
        log.debug("set_subscribed(%s) on %s failed: %r", subscribed, publication.sid, error)


async def _read_video(track: rtc.Track, feed: Feed) -> None:
    """Decode `track` to RGB24 (in the SDK's native code) for `feed`'s readers."""
    # capacity=1: a frame not taken yet is replaced, so this task never lags.
    stream = rtc.VideoStream(track, format=rtc.VideoBufferType.RGB24, capacity=1)
    try:
        async for event in stream:
            frame = event.frame
            rgb = bytes(frame.data)
            if len(rgb) != frame.width * frame.height * 3:
                log.debug("skipping a %dx%d frame of %d bytes", frame.width, frame.height, len(rgb))
                continue
            feed.frame(frame.width, frame.height, rgb, now_us())
    finally:
        with contextlib.suppress(Exception):
            await wait_for(stream.aclose(), 1.0)
