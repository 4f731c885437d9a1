"""The readers of a robot's camera and microphone on a network link, without the network.

A link (LiveKit) decodes one stream per track and hands what it decodes to a
`Feed`, which fans it out to that track's readers by the rules of
asimov_cli/session/media.py: video newest-wins per reader, delivered on a
later loop turn; audio every chunk, in order. Which track a reader gets
(`wait_for_track`) and how PCM is cut into the frames an audio source takes
(`PcmFramer`) are decided here too, so that all of it is tested without a
server.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Callable

from asimov_cli.media.frames import PCM_SAMPLE_BYTES, AudioChunk, VideoFrame
from asimov_cli.model.text import escape_control
from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import UsageError
from asimov_cli.session.media import AudioHandler, VideoHandler

NAME_GRACE_S = 0.5
"""How long after the robot's first track a named one may still appear before the name is wrong."""

log = logging.getLogger(__name__)


class FrameReader:
    """One reader of a camera: the newest frame wins, delivered on a later loop turn."""

    def __init__(self, on_frame: VideoHandler, leave: Callable[[FrameReader], None]) -> None:
        self._on_frame = on_frame
        self._leave = leave
        self._pending: VideoFrame | None = None
        self.open = True

    def offer(self, frame: VideoFrame) -> None:
        """Hand over `frame`; one not delivered yet is replaced by it."""
        scheduled = self._pending is not None
        self._pending = frame
        if not scheduled:
            asyncio.get_running_loop().call_soon(self._deliver)

    def _deliver(self) -> None:
        frame, self._pending = self._pending, None
        if frame is None or not self.open:
            return
        try:
            self._on_frame(frame)
        except Exception:  # one reader's bug must not stop the others' frames
            log.exception("a camera reader failed")

    async def close(self) -> None:
        """Stop delivering to this reader; safe to call twice."""
        if self.open:
            self.open = False
            self._pending = None
            self._leave(self)


class ChunkReader:
    """One reader of the microphone: every chunk, in order."""

    def __init__(self, on_chunk: AudioHandler, leave: Callable[[ChunkReader], None]) -> None:
        self._on_chunk = on_chunk
        self._leave = leave
        self.open = True

    def deliver(self, chunk: AudioChunk) -> None:
        """Hand `chunk` over now (the caller is on the loop thread)."""
        if not self.open:
            return
        try:
            self._on_chunk(chunk)
        except Exception:
            log.exception("a microphone reader failed")

    async def close(self) -> None:
        """Stop delivering to this reader; safe to call twice."""
        if self.open:
            self.open = False
            self._leave(self)


class Feed:
    """The readers of one of the robot's tracks (by name) and what its stream delivered.

    `on_empty` is called when its last reader leaves: the link stops decoding.
    """

    def __init__(self, name: str, on_empty: Callable[[Feed], None]) -> None:
        self.name = name
        self._on_empty = on_empty
        self.frame_readers: list[FrameReader] = []
        self.chunk_readers: list[ChunkReader] = []
        self.sequence = 0  # frames delivered on this track, from 1

    @property
    def readers(self) -> int:
        return len(self.frame_readers) + len(self.chunk_readers)

    def add_frame_reader(self, on_frame: VideoHandler) -> FrameReader:
        reader = FrameReader(on_frame, self._leave_frames)
        self.frame_readers.append(reader)
        return reader

    def add_chunk_reader(self, on_chunk: AudioHandler) -> ChunkReader:
        reader = ChunkReader(on_chunk, self._leave_chunks)
        self.chunk_readers.append(reader)
        return reader

    def frame(self, width: int, height: int, rgb: bytes, received_us: int) -> VideoFrame:
        """Number one decoded frame and offer it to every reader."""
        self.sequence += 1
        frame = VideoFrame(width, height, rgb, received_us, self.name, self.sequence)
        for reader in list(self.frame_readers):
            reader.offer(frame)
        return frame

    def chunk(self, chunk: AudioChunk) -> None:
        """Deliver one decoded chunk to every reader."""
        for reader in list(self.chunk_readers):
            reader.deliver(chunk)

    def _leave_frames(self, reader: FrameReader) -> None:
        with contextlib.suppress(ValueError):
            self.frame_readers.remove(reader)
        self._left()

    def _leave_chunks(self, reader: ChunkReader) -> None:
        with contextlib.suppress(ValueError):
            self.chunk_readers.remove(reader)
        self._left()

    def _left(self) -> None:
        if not self.readers:
            self._on_empty(self)


class Changes:
    """Wakes whoever waits for the robot's tracks each time they change."""

    def __init__(self) -> None:
        self._event = asyncio.Event()

    def changed(self) -> None:
        self._event.set()
        self._event = asyncio.Event()

    async def wait(self, timeout: float) -> None:
        """Until the next change, or `timeout` seconds."""
        with contextlib.suppress(TimeoutError):
            await wait_for(self._event.wait(), max(0.0, timeout))


def no_such_camera(wanted: str, known: list[str], robot: str) -> UsageError:
    """The error for `--camera NAME` that is none of the robot's video tracks."""
    names = ", ".join(escape_control(name) or "''" for name in known)
    return UsageError(
        f"robot {escape_control(robot)} has no camera named {escape_control(wanted)!r}; "
        f"its cameras: {names}"
    )


async def wait_for_track(
    names: Callable[[], list[str]],
    wanted: str | None,
    changes: Changes,
    timeout: float,
    *,
    robot: str = "?",
    grace: float = NAME_GRACE_S,
) -> str | None:
    """The track to read: `wanted`, or the first of `names()` when None.

    None when no track appeared within `timeout`. When the robot has tracks
    and none is named `wanted`, UsageError (listing them) once `grace` seconds
    have passed since the first was seen: tracks already published are
    announced one by one after the join.
    """
    deadline = time.monotonic() + timeout
    named_by: float | None = None
    while True:
        known = names()
        if wanted is None and known:
            return known[0]
        if wanted is not None and wanted in known:
            return wanted
        now = time.monotonic()
        if known and named_by is None:
            named_by = now + grace
        if named_by is not None and now >= min(named_by, deadline):
            assert wanted is not None
            raise no_such_camera(wanted, known, robot)
        if now >= deadline:
            return None
        await changes.wait(min(deadline, named_by or deadline) - now)


class PcmFramer:
    """Cuts interleaved int16 PCM into frames of `frame_ms`, keeping what is left for the next."""

    def __init__(self, sample_rate: int, channels: int, frame_ms: int = 20) -> None:
        if sample_rate <= 0 or channels <= 0:
            raise ValueError(f"audio at {sample_rate} Hz, {channels} channels")
        self.sample_rate = sample_rate
        self.channels = channels
        self._sample_bytes = PCM_SAMPLE_BYTES * channels
        self._tick = max(1, sample_rate // 100)  # samples in 10 ms
        self.frame_samples = max(1, sample_rate * frame_ms // 1000)
        self._rest = bytearray()

    def frames(self, pcm: bytes) -> list[bytes]:
        """The whole frames `pcm` completes, in order; a partial one waits for more."""
        self._rest += pcm
        size = self.frame_samples * self._sample_bytes
        whole = len(self._rest) // size * size
        out = [bytes(self._rest[start : start + size]) for start in range(0, whole, size)]
        del self._rest[:whole]
        return out

    def flush(self) -> bytes:
        """What is left, padded with silence to a whole 10 ms (b"" when nothing is)."""
        rest, self._rest = bytes(self._rest), bytearray()
        samples = len(rest) // self._sample_bytes
        if samples == 0:
            return b""
        padded = -(-samples // self._tick) * self._tick
        return rest[: samples * self._sample_bytes] + bytes((padded - samples) * self._sample_bytes)

    def clear(self) -> None:
        """Drop what is left."""
        self._rest = bytearray()
