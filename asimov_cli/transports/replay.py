"""`ReplayTransport`: an MCAP recording as the robot, for `--replay FILE.mcap`.

Once the command opens its first stream, the recording's telemetry (for the
SDK protocol, its RobotState frames) and events are delivered to the session
with the times they were received then, at the recorded pace divided by
`speed` (`math.inf`: as fast as the readers take them, so that `tail --json`
converts a file losslessly). The commands it holds are what the recording
client sent; they are not played. When the file ends the streams end
(`on_source_ended`), or it starts over with `loop`. A damaged file plays
up to the damage, then ends the link with BadRecording (exit 2).

The robot's protocol (`protocol`) is read from the file when it opens: its
metadata, else its channels; a file from before the SDK protocol is cloud. A
file that mixes the two is refused (BadRecording), at open when that shows
before its first message, else when the replay reaches it.

The recorded camera frames and microphone audio (`/camera`, `/microphone`)
play on the same timeline, to the readers of `media` (replay_media.py); a
JPEG is decoded in a worker thread, and only while someone watches.

A recording takes no commands: `send_command` raises ReadOnlySource.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import time
from collections.abc import Awaitable, Callable
from pathlib import Path

from asimov_cli.recording.format import (
    ASIMOV_METADATA,
    CAMERA_TOPIC,
    EVENTS_TOPIC,
    MEDIA_SCHEMA_NAMES,
    MICROPHONE_TOPIC,
    PROTOCOL_KEY,
    STATE_TOPIC,
    TELEMETRY_TOPIC,
    RecordedMessage,
)
from asimov_cli.recording.media_codec import decode_audio, decode_frame
from asimov_cli.recording.reader import RecordingReader, read_outline
from asimov_cli.session.errors import BadRecording, ReadOnlySource
from asimov_cli.session.media import MediaLink
from asimov_cli.session.transport import Transport, TransportSink
from asimov_cli.transports.replay_media import ReplayMedia
from asimov_cli.wire.protocols import WireProtocol

log = logging.getLogger(__name__)

# The replay starts when the command opens its first stream (at most this long after opening),
READERS_WAIT_S = 10.0
# and a moment later, for the command's other streams.
READERS_GRACE_S = 0.05
# As fast as possible still lets the slowest reader keep up: wait while it is this far behind,
MAX_BACKLOG = 16
# but not for a reader that stopped reading altogether.
MAX_BACKLOG_WAIT_S = 1.0
# The topics played, each to the sink's method for it; `commands` (what the client sent) is not.
_FRAME_TOPICS = (TELEMETRY_TOPIC, STATE_TOPIC)
_PLAYED = frozenset((*_FRAME_TOPICS, EVENTS_TOPIC, *MEDIA_SCHEMA_NAMES))


class ReplayTransport(Transport):
    """Plays the recording at `path` to a session; see the module docstring."""

    def __init__(
        self,
        path: Path,
        *,
        speed: float = 1.0,
        loop: bool = False,
        monotonic: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
    ) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be positive, got {speed}")
        self.path = path
        self.speed = speed
        self.loop = loop
        self.passes = 0  # how many times the recording was played to its end
        self._monotonic = monotonic
        self._sleep = sleep
        self._reader: RecordingReader | None = None  # the pass being played, or the last
        self._player: asyncio.Task[None] | None = None
        self._protocol = WireProtocol.CLOUD
        self._media: ReplayMedia | None = None
        self._bad_media_noted = False

    @property
    def protocol(self) -> WireProtocol:
        """The protocol of the robot that was recorded, read from the file at open."""
        return self._protocol

    @property
    def description(self) -> str:
        return f"the recording {self.path}"

    @property
    def is_recording(self) -> bool:
        return True

    @property
    def media(self) -> MediaLink | None:
        """The recorded camera and microphone (replay_media.py), once open."""
        return self._media

    def metadata(self) -> dict[str, str]:
        """The recording's own `asimov` metadata, once read, and the file."""
        recorded = self._reader.metadata.get(ASIMOV_METADATA, {}) if self._reader else {}
        return {
            **recorded,
            PROTOCOL_KEY: str(self._protocol),
            "source": "replay",
            "replay_of": str(self.path),
        }

    async def open(self, sink: TransportSink) -> None:
        # BadRecording for a missing or non-MCAP file, or one that mixes the protocols.
        outline = read_outline(self.path)
        self._protocol = outline.protocol
        self._media = ReplayMedia(self.description, outline.media, complete=outline.indexed)
        self._reader = RecordingReader(self.path)
        self._player = asyncio.create_task(self._play(sink, self._reader))

    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        raise ReadOnlySource(f"{self.description} cannot take commands")

    async def close(self) -> None:
        if self._player is not None:
            self._player.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._player
            self._player = None
        if self._reader is not None:
            self._reader.close()

    async def _play(self, sink: TransportSink, reader: RecordingReader) -> None:
        await self._wait_for_readers(sink)
        while True:
            try:
                played = await self._play_once(sink, reader)
            except BadRecording as error:  # the protocols mixed further into the file
                reader.close()
                sink.on_link_lost(error)
                return
            reader.close()
            if self._media is not None:
                self._media.ended()
            if reader.damage is not None:
                sink.on_link_lost(BadRecording(f"{self.path}: {reader.damage}"))
                return
            self.passes += 1
            if not self.loop or played == 0:
                sink.on_source_ended()
                return
            reader = self._reader = RecordingReader(self.path)

    async def _play_once(self, sink: TransportSink, reader: RecordingReader) -> int:
        """Deliver one pass over the file; the number of messages delivered."""
        played = 0
        start_log_ns = start_mono = 0.0
        for message in reader.messages():
            if message.topic not in _PLAYED:
                continue
            if math.isinf(self.speed):
                await self._keep_pace_with_readers(sink)
            elif played == 0:
                start_log_ns, start_mono = message.log_time_ns, self._monotonic()
            else:
                due = start_mono + (message.log_time_ns - start_log_ns) / 1e9 / self.speed
                delay = due - self._monotonic()
                if delay > 0:
                    await self._sleep(delay)
            received_us = message.log_time_ns // 1000
            if message.topic in _FRAME_TOPICS:
                sink.on_telemetry(message.data, received_us)
            elif message.topic == EVENTS_TOPIC:
                sink.on_event(message.data, received_us)
            else:
                await self._play_media(message, reader)
            played += 1
        return played

    async def _play_media(self, message: RecordedMessage, reader: RecordingReader) -> None:
        """One recorded frame or block of audio, to the readers there are (none: not decoded)."""
        media = self._media
        assert media is not None  # set by open
        if not media.knows(message.topic):  # a file cut short: its channels come as they come
            media.found(message.topic, reader.media_channels.get(message.topic, {}))
        received_us = message.log_time_ns // 1000
        try:
            if message.topic == CAMERA_TOPIC and media.watchers:
                frame = await asyncio.to_thread(
                    decode_frame, message.data, received_us=received_us, sequence=0
                )
                media.deliver_frame(frame)
            elif message.topic == MICROPHONE_TOPIC and media.listeners:
                track = media.track(MICROPHONE_TOPIC)
                chunk = decode_audio(message.data, received_us=received_us, track=track)
                media.deliver_audio(chunk)
        except Exception as error:  # a message asimov did not write: skipped, said once
            if not self._bad_media_noted:
                self._bad_media_noted = True
                log.warning("%s: a %s message skipped: %s", self.path, message.topic, error)

    async def _wait_for_readers(self, sink: TransportSink) -> None:
        """Start once the command reads: a recording's first frames must not go unseen."""
        give_up = self._monotonic() + READERS_WAIT_S
        while not self._has_readers(sink) and self._monotonic() < give_up:
            await asyncio.sleep(0.001)
        # The command's other streams open alongside its first (diag reads both).
        await asyncio.sleep(READERS_GRACE_S)

    def _has_readers(self, sink: TransportSink) -> bool:
        """Someone reads the telemetry or events, or watches the camera or microphone."""
        return sink.readers() > 0 or (self._media is not None and self._media.readers > 0)

    async def _keep_pace_with_readers(self, sink: TransportSink) -> None:
        await asyncio.sleep(0)  # let every reader run once per message
        give_up = self._monotonic() + MAX_BACKLOG_WAIT_S
        while sink.backlog() > MAX_BACKLOG and self._monotonic() < give_up:
            await asyncio.sleep(0.001)
