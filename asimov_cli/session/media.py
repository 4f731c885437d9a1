"""The robot's camera, microphone and speaker on a link: the interfaces, both sides.

A client `Transport` that carries media (LiveKit, hybrid's room, the
in-process link of `--sim`, a recording) answers `Transport.media` with a
`MediaLink`; the UDP lane alone answers None. The robot's side of a link
(`RobotEndpoint.media`) is a `RobotMedia`: what the simulator publishes its
camera and microphone through, and hears the speaker from.

Rules every implementation keeps, so that a reader is the same code on all:
- handlers are called on the event loop thread, and must be quick;
- video is newest-wins: a frame that arrives while the previous one has not
  been delivered replaces it (a slow reader misses frames, never lags);
- audio is every chunk, in order;
- several readers may watch the same camera or microphone at once (the
  dashboard's panel and the recorder), each with its own subscription;
- nothing is cached: a subscription delivers what arrives after it began.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import Protocol

from asimov_cli.media.frames import AudioChunk, VideoFrame

VideoHandler = Callable[[VideoFrame], None]
AudioHandler = Callable[[AudioChunk], None]

DEFAULT_MEDIA_TIMEOUT_S = 5.0


class MediaSubscription(Protocol):
    """One reader's subscription to a camera or the microphone."""

    async def close(self) -> None:
        """Stop delivering to this reader; safe to call twice. The others go on."""


class Speaker(abc.ABC):
    """An audio track this client publishes, which the robot plays on its speaker."""

    @abc.abstractmethod
    async def play(self, pcm: bytes) -> None:
        """Queue interleaved int16 PCM at the speaker's rate and channels.

        Returns once the link has taken it: about real time, so a caller that
        loops over a file paces itself.
        """

    @abc.abstractmethod
    def silence(self) -> None:
        """Drop whatever is queued and not yet played: the speaker goes quiet now."""

    @abc.abstractmethod
    async def drain(self) -> None:
        """Wait until everything queued has been played out."""

    @abc.abstractmethod
    async def close(self) -> None:
        """Unpublish the track; safe to call twice."""


class MediaLink(abc.ABC):
    """The robot's camera and microphone as this client receives them, and its speaker."""

    @abc.abstractmethod
    def cameras(self) -> list[str]:
        """The names of the robot's video tracks known now, in the order they appeared."""

    @abc.abstractmethod
    async def watch_camera(
        self,
        on_frame: VideoHandler,
        *,
        camera: str | None = None,
        timeout: float = DEFAULT_MEDIA_TIMEOUT_S,
    ) -> MediaSubscription:
        """Deliver the robot's camera frames from now on.

        `camera` names the video track; None takes the robot's first. Waits up
        to `timeout` seconds for the track to be published: NoCamera (exit 3)
        when none is; UsageError (exit 2) listing the names when the robot has
        video tracks and none is named `camera`. Frames themselves are not
        waited for: a reader that needs one waits on its handler.
        """

    @abc.abstractmethod
    async def listen(
        self, on_chunk: AudioHandler, *, timeout: float = DEFAULT_MEDIA_TIMEOUT_S
    ) -> MediaSubscription:
        """Deliver the robot's microphone from now on, every chunk in order.

        Waits up to `timeout` seconds for its audio track: NoMicrophone (exit 3).
        """

    @abc.abstractmethod
    async def open_speaker(self, sample_rate: int, channels: int) -> Speaker:
        """Publish an audio track of this client's at `sample_rate` and `channels`.

        ObserveOnly (exit 3) with nothing published when the link may only watch.
        """


# ------------------------------------------------------------ the robot's side
class CameraOut(abc.ABC):
    """A video track the robot publishes."""

    @abc.abstractmethod
    def push(self, rgb: bytes, width: int, height: int) -> None:
        """Offer one RGB24 frame; never blocks (a link that is behind drops frames)."""

    @property
    def watched(self) -> bool:
        """False when the link knows nobody watches (in process): the robot may skip drawing."""
        return True


class MicrophoneOut(abc.ABC):
    """An audio track the robot publishes."""

    @abc.abstractmethod
    async def push(self, pcm: bytes) -> None:
        """Send interleaved int16 PCM at the track's rate; may wait while the link is behind."""

    @property
    def heard(self) -> bool:
        """False when the link knows nobody listens (in process)."""
        return True


SpeakerHandler = Callable[[AudioChunk], None]
"""Audio a client published to the robot; `chunk.track` says whose ("identity/track")."""
SpeakerEndHandler = Callable[[str], None]
"""Called with the same "identity/track" when that client's audio track is gone."""


class RobotMedia(abc.ABC):
    """What the robot's side of a link offers for media."""

    @abc.abstractmethod
    async def open_camera(self, name: str, width: int, height: int) -> CameraOut:
        """Publish a video track named `name`."""

    @abc.abstractmethod
    async def open_microphone(self, name: str, sample_rate: int, channels: int) -> MicrophoneOut:
        """Publish an audio track named `name`."""

    @abc.abstractmethod
    def on_speaker(self, on_chunk: SpeakerHandler, on_end: SpeakerEndHandler) -> None:
        """Hear every audio track a client publishes; one pair of handlers per robot."""
