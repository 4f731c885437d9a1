"""`Recorder`: writes a session's telemetry, events and commands to an MCAP file as they pass.

    recorder = Recorder.create(path)          # RecordingFailed / UsageError before connecting
    async with recorder:                      # flushes a chunk every `flush_interval` seconds
        async with RobotSession(transport, taps=[recorder]) as session:
            recorder.add_metadata(ASIMOV_METADATA, {...})
            ...
    # leaving the block writes the summary: a complete, indexed file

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
from collections import Counter
from collections.abc import Callable, Mapping
from pathlib import Path
from types import TracebackType
from typing import IO

from mcap.writer import CompressionType, Writer

from asimov_cli import __version__
from asimov_cli.recording.format import (
    COMMANDS_TOPIC,
    EVENTS_TOPIC,
    MESSAGE_ENCODING,
    SCHEMA_NAMES,
    TELEMETRY_TOPIC,
    TOPICS,
    file_descriptor_set,
)
from asimov_cli.session.errors import AsimovError, RecordingFailed, UsageError
from asimov_cli.wire import edge_cloud_pb2 as pb

FLUSH_INTERVAL_S = 2.0
# Large enough that only the timer closes a chunk at telemetry rates.
CHUNK_SIZE = 4 * 1024 * 1024


class Recorder:
    """A SessionTap that appends what it sees to one MCAP file; see the module docstring."""

    def __init__(
        self,
        path: Path,
        stream: IO[bytes],
        *,
        flush_interval: float = FLUSH_INTERVAL_S,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = path
        self.flush_interval = flush_interval
        self.counts: Counter[str] = Counter()
        self.failure: RecordingFailed | None = None
        # Told of a failure found outside a tap call (the flush timer): the session's fault.
        self.on_failure: Callable[[AsimovError], None] | None = None
        self._stream = stream
        self._monotonic = monotonic
        self._writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
        self._channels: dict[str, int] = {}
        self._sequences: Counter[str] = Counter()
        self._flushed_at = monotonic()
        self._ticker: asyncio.Task[None] | None = None
        self._syncing: asyncio.Future[None] | None = None
        self._reported = False
        self._finished = False
        self._size = 0
        self._guarded(self._start)

    @classmethod
    def create(
        cls,
        path: Path,
        *,
        flush_interval: float = FLUSH_INTERVAL_S,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> Recorder:
        """A recorder writing a new file at `path`; it refuses to replace an existing one.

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
            return cls(path, stream, flush_interval=flush_interval, monotonic=monotonic)
        except BaseException:
            stream.close()
            raise

    # ------------------------------------------------------------- writing
    def _start(self) -> None:
        self._writer.start(profile="", library=f"asimov-cli {__version__}")
        descriptors = file_descriptor_set()
        for topic in TOPICS:
            schema = self._writer.register_schema(SCHEMA_NAMES[topic], "protobuf", descriptors)
            self._channels[topic] = self._writer.register_channel(
                topic, MESSAGE_ENCODING, schema_id=schema
            )
        self._flush()

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """One metadata record (text keys and values), e.g. who was recorded."""
        self._guarded(lambda: self._writer.add_metadata(name, dict(data)))

    def on_telemetry(self, payload: bytes, received_us: int, message: pb.EdgeTelemetry) -> None:
        """Tap: one telemetry frame as received."""
        self._add(TELEMETRY_TOPIC, payload, received_us, message.timestamp_us)

    def on_event(self, payload: bytes, received_us: int, message: pb.EdgeEvent) -> None:
        """Tap: one system event as received."""
        self._add(EVENTS_TOPIC, payload, received_us, message.timestamp_us)

    def on_command(self, payload: bytes, sent_us: int, message: pb.CloudCommand) -> None:
        """Tap: one command as sent."""
        self._add(COMMANDS_TOPIC, payload, sent_us, message.timestamp_us)

    def _add(self, topic: str, payload: bytes, log_us: int, stamp_us: int) -> None:
        def add() -> None:
            self._sequences[topic] += 1
            self._writer.add_message(
                self._channels[topic],
                log_time=log_us * 1000,
                data=payload,
                publish_time=_publish_time_ns(stamp_us, log_us),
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


def _publish_time_ns(stamp_us: int, log_us: int) -> int:
    """The message's own time in ns; its log time when it has none or MCAP cannot hold it."""
    stamp_ns = stamp_us * 1000
    return stamp_ns if 0 < stamp_ns <= _MAX_TIME_NS else log_us * 1000
