"""`Recorder`: writes a session's telemetry, events and commands to an MCAP file as they pass.

    recorder = Recorder.create(path, protocol=None)  # fails here, before connecting
    async with recorder:                      # flushes a chunk every `flush_interval` seconds
        async with RobotSession(transport, taps=[recorder]) as session:
            recorder.set_protocol(transport.protocol)  # known once the transport opened
            recorder.add_metadata(ASIMOV_METADATA, {...})
            ...
    # leaving the block writes the summary: a complete, indexed file

The channels are those of the robot's protocol (format.py): `telemetry`,
`events` and `commands` for the cloud protocol, `state` and `commands` for the
SDK's. A recorder made with `protocol=None` holds what it is given until
`set_protocol` names it (frames can arrive while the transport is still
opening), then writes it all, in order; one never told writes no messages.
Which protocol a payload belongs to comes from the recorder's protocol, never
from the type of the decoded message the tap is also given. The camera and
microphone channels (`/camera`, `/microphone`) are the same in both protocols:
`open_media_channel` registers one when its track is found, `add_media` writes
to it (asimov_cli/recording/media.py encodes what goes there).

Chunks are zstd-compressed and closed every `flush_interval` seconds, and
fsync'd in a worker thread (a slow disk never holds up the event loop, which
runs a motion's re-sends and its final zero), so a process killed or a
machine losing power leaves every chunk but the last few seconds' readable:
`mcap recover` (the MCAP CLI) rebuilds the index of such a file. Any write
error (a full disk) becomes one RecordingFailed, after which the recorder
writes nothing more.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import time
from collections import Counter, defaultdict, deque
from collections.abc import Callable, Mapping
from pathlib import Path
from types import TracebackType
from typing import IO

from google.protobuf.message import Message
from mcap.writer import CompressionType, Writer

from asimov_cli import __version__
from asimov_cli.recording.format import (
    COMMANDS_TOPIC,
    EVENTS_TOPIC,
    FRAMES_TOPIC,
    MEDIA_SCHEMA_NAMES,
    MESSAGE_ENCODING,
    PROTOCOL_SCHEMAS,
    file_descriptor_set,
)
from asimov_cli.session.errors import AsimovError, RecordingFailed, UsageError
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol

FLUSH_INTERVAL_S = 2.0
# Large enough that only the timer closes a chunk at telemetry rates.
CHUNK_SIZE = 4 * 1024 * 1024
# What a recorder not yet told its protocol holds at most (the oldest go first): the session
# tells it as soon as the transport opened, a moment after the first frames can arrive.
HELD_LIMIT = 4096
_FRAMES = "frames"  # a telemetry frame (EdgeTelemetry or RobotState), before its topic is known

# Each schema's message, read for its `timestamp_us` (the publish time).
_STAMPED: dict[str, type[Message]] = {
    "menlo.edge.EdgeTelemetry": pb.EdgeTelemetry,
    "menlo.edge.EdgeEvent": pb.EdgeEvent,
    "menlo.edge.CloudCommand": pb.CloudCommand,
    "asimov.io.RobotState": io.RobotState,
    "asimov.io.RobotCommand": io.RobotCommand,
}


class Recorder:
    """A SessionTap that appends what it sees to one MCAP file; see the module docstring."""

    def __init__(
        self,
        path: Path,
        stream: IO[bytes],
        *,
        protocol: WireProtocol | None = WireProtocol.CLOUD,
        flush_interval: float = FLUSH_INTERVAL_S,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = path
        self.protocol: WireProtocol | None = None  # set by set_protocol
        self.flush_interval = flush_interval
        self.counts: Counter[str] = Counter()
        self.seconds: defaultdict[str, float] = defaultdict(float)  # of audio, per topic
        self.failure: RecordingFailed | None = None
        # Told of a failure found outside a tap call (the flush timer): the session's fault.
        self.on_failure: Callable[[AsimovError], None] | None = None
        self._stream = stream
        self._monotonic = monotonic
        self._writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, str] = {}  # topic -> schema name, once the protocol is known
        self._held: deque[tuple[str, bytes, int]] = deque(maxlen=HELD_LIMIT)
        self._sequences: Counter[str] = Counter()
        self._flushed_at = monotonic()
        self._ticker: asyncio.Task[None] | None = None
        self._syncing: asyncio.Future[None] | None = None
        self._reported = False
        self._finished = False
        self._size = 0
        self._guarded(self._start)
        if protocol is not None:
            self.set_protocol(protocol)

    @classmethod
    def create(
        cls,
        path: Path,
        *,
        protocol: WireProtocol | None = WireProtocol.CLOUD,
        flush_interval: float = FLUSH_INTERVAL_S,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> Recorder:
        """A recorder writing a new file at `path`; it refuses to replace an existing one.

        `protocol` None: the robot's protocol is not known yet (see set_protocol).
        UsageError (exit 2) when the file exists, RecordingFailed (exit 1) when it
        cannot be created (no such directory, no permission, a full disk).
        """
        try:
            stream = open(path, "xb")  # noqa: SIM115 - the recorder owns and closes it
        except FileExistsError:
            raise UsageError(f"{path} already exists; choose another name or delete it") from None
        except OSError as error:
            raise RecordingFailed(f"cannot record to {path}: {error.strerror or error}") from None
        try:
            return cls(
                path, stream, protocol=protocol, flush_interval=flush_interval, monotonic=monotonic
            )
        except BaseException:
            stream.close()
            raise

    # ------------------------------------------------------------- writing
    def _start(self) -> None:
        self._writer.start(profile="", library=f"asimov-cli {__version__}")
        self._flush()

    def set_protocol(self, protocol: WireProtocol) -> None:
        """Name the robot's protocol: its channels are registered and what was held is written.

        Once only; ValueError for a second, different protocol (a file holds one).
        """
        if self.protocol is not None:
            if protocol != self.protocol:
                raise ValueError(f"this recording is {self.protocol}, not {protocol}")
            return
        self.protocol = protocol
        self._schemas = PROTOCOL_SCHEMAS[protocol]

        def register() -> None:
            for topic, name in self._schemas.items():
                schema = self._writer.register_schema(
                    name, MESSAGE_ENCODING, file_descriptor_set(name)
                )
                self._channels[topic] = self._writer.register_channel(
                    topic, MESSAGE_ENCODING, schema_id=schema
                )

        self._guarded(register)
        held, self._held = list(self._held), deque(maxlen=HELD_LIMIT)
        for kind, payload, log_us in held:
            self._add(kind, payload, log_us)

    @property
    def frames(self) -> int:
        """Telemetry frames written so far (EdgeTelemetry or RobotState, per the protocol)."""
        return self.counts[FRAMES_TOPIC[self.protocol]] if self.protocol is not None else 0

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """One metadata record (text keys and values), e.g. who was recorded."""
        self._guarded(lambda: self._writer.add_metadata(name, dict(data)))

    def open_media_channel(self, topic: str, metadata: Mapping[str, str]) -> None:
        """Register the camera's or microphone's channel (`topic`), once; its metadata."""
        if topic in self._channels:
            return
        name = MEDIA_SCHEMA_NAMES[topic]

        def register() -> None:
            schema = self._writer.register_schema(name, MESSAGE_ENCODING, file_descriptor_set(name))
            self._channels[topic] = self._writer.register_channel(
                topic, MESSAGE_ENCODING, schema_id=schema, metadata=dict(metadata)
            )

        self._guarded(register)

    def add_media(
        self, topic: str, payload: bytes, log_us: int, publish_us: int, *, seconds: float = 0.0
    ) -> None:
        """One message on a media channel `open_media_channel` registered (audio: `seconds`)."""

        def add() -> None:
            self._sequences[topic] += 1
            self._writer.add_message(
                self._channels[topic],
                log_time=log_us * 1000,
                data=payload,
                publish_time=_publish_time_ns(publish_us, log_us),
                sequence=self._sequences[topic] & 0xFFFFFFFF,
            )
            self.counts[topic] += 1
            self.seconds[topic] += seconds

        self._guarded(add)

    def on_telemetry(self, payload: bytes, received_us: int, message: object) -> None:
        """Tap: one telemetry frame (EdgeTelemetry or RobotState) as received."""
        self._add(_FRAMES, payload, received_us)

    def on_event(self, payload: bytes, received_us: int, message: object) -> None:
        """Tap: one system event as received (the SDK protocol has none: not recorded)."""
        self._add(EVENTS_TOPIC, payload, received_us)

    def on_command(self, payload: bytes, sent_us: int, message: object) -> None:
        """Tap: one command (CloudCommand or RobotCommand) as sent."""
        self._add(COMMANDS_TOPIC, payload, sent_us)

    def _add(self, kind: str, payload: bytes, log_us: int) -> None:
        if self.failure is not None:
            raise self.failure
        if self.protocol is None:
            self._held.append((kind, payload, log_us))
            return
        topic = FRAMES_TOPIC[self.protocol] if kind == _FRAMES else kind
        schema = self._schemas.get(topic)
        if schema is None:
            return  # an event in a protocol that has none

        def add() -> None:
            self._sequences[topic] += 1
            self._writer.add_message(
                self._channels[topic],
                log_time=log_us * 1000,
                data=payload,
                publish_time=_publish_time_ns(_timestamp_us(schema, payload), log_us),
                sequence=self._sequences[topic] & 0xFFFFFFFF,
            )
            self.counts[topic] += 1
            if self._monotonic() - self._flushed_at >= self.flush_interval:
                self._flush()

        self._guarded(add)

    def flush(self) -> None:
        """Close the chunk in progress and push it to the disk (fsync)."""
        self._guarded(self._flush)

    def _flush(self) -> None:
        self._flushed_at = self._monotonic()
        self._writer.flush()  # type: ignore[no-untyped-call]
        self._sync()

    def _sync(self) -> None:
        """fsync the file: in a worker thread when an event loop runs, so a slow disk
        never holds up the loop (a motion's re-sends and its final zero run on it).

        One at a time: a chunk closed while the last fsync runs is covered by the next.
        """
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            os.fsync(self._stream.fileno())
            return
        if self._syncing is not None and not self._syncing.done():
            return
        self._syncing = loop.run_in_executor(None, os.fsync, self._stream.fileno())
        self._syncing.add_done_callback(self._synced)

    def _synced(self, done: asyncio.Future[None]) -> None:
        if done.cancelled() or self._finished or self.failure is not None:
            return
        error = done.exception()
        if error is not None:
            self.failure = self._failed(error)
            self._report()

    def _report(self) -> None:
        """Tell `on_failure` (the session) of the failure, once."""
        if self.failure is not None and self.on_failure is not None and not self._reported:
            self._reported = True
            self.on_failure(self.failure)

    def _guarded(self, write: Callable[[], object]) -> None:
        """Run one write; its first failure becomes `failure`, raised by every later call."""
        if self.failure is not None:
            raise self.failure
        try:
            write()
        except Exception as error:  # whatever stops the file, the motion must stop too
            self.failure = self._failed(error)
            raise self.failure from None

    def _failed(self, error: BaseException) -> RecordingFailed:
        reason = error.strerror if isinstance(error, OSError) else None
        return RecordingFailed(f"recording to {self.path} failed: {reason or error}")

    @property
    def size(self) -> int:
        """Bytes written to the file so far (all of them once finished)."""
        with contextlib.suppress(OSError, ValueError):
            self._size = os.fstat(self._stream.fileno()).st_size
        return self._size

    # ----------------------------------------------------------- lifecycle
    async def __aenter__(self) -> Recorder:
        self._ticker = asyncio.create_task(self._tick())
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._ticker is not None:
            self._ticker.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._ticker
        if self._syncing is not None:
            with contextlib.suppress(OSError):
                await self._syncing  # its error, if any, is already the failure
        try:
            self.finish()
        except RecordingFailed:
            if exc is None or not isinstance(exc, AsimovError | asyncio.CancelledError):
                raise
            # The command is already ending with its own error; that one is shown.

    async def _tick(self) -> None:
        # Between messages too, so a link gone quiet still leaves its last frames on disk.
        try:
            while True:
                await asyncio.sleep(self.flush_interval)
                if self._monotonic() - self._flushed_at >= self.flush_interval:
                    self.flush()
        except RecordingFailed:
            self._report()

    def discard(self) -> None:
        """Close and delete the file if it holds no message yet (the session never opened)."""
        if self._finished or self.counts.total():
            return
        self._finished = True
        with contextlib.suppress(OSError):
            self._stream.close()
        with contextlib.suppress(OSError):
            self.path.unlink()

    def finish(self) -> None:
        """Write the summary and close the file; RecordingFailed if any write failed."""
        if self._finished:
            return
        self._finished = True
        try:
            if self.failure is None:
                self._guarded(self._finish)
        except RecordingFailed:
            pass
        finally:
            self._size = self.size
            with contextlib.suppress(OSError):
                self._stream.close()
        if self.failure is not None:
            raise self.failure

    def _finish(self) -> None:
        self._writer.finish()  # type: ignore[no-untyped-call]
        self._stream.flush()
        os.fsync(self._stream.fileno())


_MAX_TIME_NS = 2**64 - 1


def _timestamp_us(schema: str, payload: bytes) -> int:
    """The payload's own `timestamp_us`, read from its bytes; 0 when they cannot be read."""
    try:
        return int(getattr(_STAMPED[schema].FromString(payload), "timestamp_us", 0))
    except Exception:  # any parse failure: the log time stands in
        return 0


def _publish_time_ns(stamp_us: int, log_us: int) -> int:
    """The message's own time in ns; its log time when it has none or MCAP cannot hold it."""
    stamp_ns = stamp_us * 1000
    return stamp_ns if 0 < stamp_ns <= _MAX_TIME_NS else log_us * 1000
