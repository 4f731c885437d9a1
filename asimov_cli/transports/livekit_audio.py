"""Audio over LiveKit, both ways: publishing a PCM track, and reading one as `AudioChunk`s.

LiveKit carries audio as Opus at 48 kHz, and the rate the publisher captured
at is not on the wire. So a reader is given 48 kHz (`DELIVERED_RATE`, what
the codec carries, with nothing resampled away) and the publication's channel
count when it says (the stereo feature), else mono. A publisher keeps its own
rate and channels: `AudioOut` takes interleaved int16 PCM in any amount, cuts
it into 20 ms frames and waits while LiveKit's queue is full, so a caller
that loops over a file runs at about real time.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable

from livekit import rtc
from livekit.rtc._proto.track_pb2 import AudioTrackFeature
from livekit.rtc.participant import PublishTrackError

from asimov_cli.media.frames import PCM_SAMPLE_BYTES, AudioChunk
from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import LinkError, UsageError
from asimov_cli.transports.media_fanout import PcmFramer
from asimov_cli.wire.codec import now_us

DELIVERED_RATE = 48000
"""The rate every received LiveKit audio track is delivered at (Opus's own)."""
QUEUE_MS = 200
"""How far ahead of the clock a publisher may run (LiveKit's audio source queue)."""
MIN_RATE, MAX_RATE = 8000, 96000
MAX_CHANNELS = 2

log = logging.getLogger(__name__)


def channels_of(publication: rtc.TrackPublication) -> int:
    """2 when the publication says it is stereo, else 1."""
    return 2 if AudioTrackFeature.TF_STEREO in publication.audio_features else 1


def check_format(sample_rate: int, channels: int) -> None:
    """UsageError unless LiveKit can publish PCM at `sample_rate` and `channels`."""
    if not MIN_RATE <= sample_rate <= MAX_RATE:
        raise UsageError(
            f"a sample rate of {sample_rate} Hz is outside {MIN_RATE} to {MAX_RATE} Hz"
        )
    if not 1 <= channels <= MAX_CHANNELS:
        raise UsageError(f"{channels} channels: LiveKit carries mono or stereo audio")


async def read_audio(
    track: rtc.Track, channels: int, name: str, deliver: Callable[[AudioChunk], None]
) -> None:
    """Decode `track` until it ends (or the task is cancelled), delivering chunks named `name`."""
    stream = rtc.AudioStream(track, sample_rate=DELIVERED_RATE, num_channels=channels)
    try:
        async for event in stream:
            frame = event.frame
            pcm = bytes(frame.data)
            if pcm:
                deliver(AudioChunk(frame.sample_rate, frame.num_channels, pcm, now_us(), name))
    finally:
        with contextlib.suppress(Exception):
            await wait_for(stream.aclose(), 1.0)


class AudioOut:
    """An audio track this participant publishes, fed with interleaved int16 PCM."""

    def __init__(
        self, room: rtc.Room, name: str, sample_rate: int, channels: int, timeout: float
    ) -> None:
        self.name = name
        self.sample_rate = sample_rate
        self.channels = channels
        self._room = room
        self._timeout = timeout
        self._source = rtc.AudioSource(sample_rate, channels, queue_size_ms=QUEUE_MS)
        self._framer = PcmFramer(sample_rate, channels)
        self._publication: rtc.LocalTrackPublication | None = None
        self._generation = 0  # silence() bumps it: a play under way stops feeding
        self.closed = False

    async def publish(self) -> None:
        """Publish the track (source: microphone); LinkError when the server refuses."""
        track = rtc.LocalAudioTrack.create_audio_track(self.name, self._source)
        options = rtc.TrackPublishOptions(source=rtc.TrackSource.SOURCE_MICROPHONE, dtx=False)
        try:
            self._publication = await wait_for(
                self._room.local_participant.publish_track(track, options), self._timeout
            )
        except TimeoutError:
            raise LinkError(
                f"publishing the audio track {self.name!r} timed out after {self._timeout:g} s"
            ) from None
        except PublishTrackError as exc:
            raise LinkError(
                f"cannot publish the audio track {self.name!r}: {exc.message}"
            ) from None

    async def push(self, pcm: bytes) -> None:
        """Queue `pcm`; returns once LiveKit has taken all of it (or silence() dropped it)."""
        if self.closed:
            raise LinkError(f"the audio track {self.name!r} is closed")
        if len(pcm) % (PCM_SAMPLE_BYTES * self.channels):
            raise UsageError(
                f"{len(pcm)} bytes is not a whole number of {self.channels}-channel samples"
            )
        generation = self._generation
        for frame in self._framer.frames(pcm):
            if generation != self._generation or self.closed:
                return
            await self._capture(frame)

    async def _capture(self, frame: bytes) -> None:
        samples = len(frame) // (PCM_SAMPLE_BYTES * self.channels)
        audio = rtc.AudioFrame(frame, self.sample_rate, self.channels, samples)
        await self._source.capture_frame(audio)

    def silence(self) -> None:
        """Drop what is queued and not played yet."""
        self._generation += 1
        self._framer.clear()
        self._source.clear_queue()

    async def drain(self) -> None:
        """Send what is left (padded to 10 ms) and wait until everything has played."""
        rest = self._framer.flush()
        if rest and not self.closed:
            await self._capture(rest)
        await self._source.wait_for_playout()

    async def close(self) -> None:
        """Unpublish the track; safe to call twice, and after the room is gone."""
        if self.closed:
            return
        self.closed = True
        self._generation += 1
        publication, self._publication = self._publication, None
        if publication is not None and self._room.isconnected():
            with contextlib.suppress(Exception):
                await wait_for(
                    self._room.local_participant.unpublish_track(publication.sid), self._timeout
                )
        with contextlib.suppress(Exception):
            await self._source.aclose()
