"""`RecordingReader`: the messages of an asimov MCAP recording, in file order, up to any damage.

The file is read as a stream of records, not through its summary, so a
recording cut short (a killed process, a full disk) still plays up to its
last complete chunk. What stops the reading early is kept in `damage`, a
sentence for the user; `complete` says whether the file ended with its
footer. A file that is not MCAP at all is refused at once (BadRecording).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from mcap.records import Channel, Footer, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from asimov_cli.recording.format import MESSAGE_ENCODING, SCHEMA_NAMES, RecordedMessage
from asimov_cli.session.errors import BadRecording

MAGIC = b"\x89MCAP0\r\n"
# No record of an asimov recording comes near this; a corrupt length must not allocate GiBs.
RECORD_SIZE_LIMIT = 256 * 1024 * 1024


class RecordingReader:
    """One pass over a recording's asimov messages; see the module docstring."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.damage: str | None = None
        self.complete = False
        self.metadata: dict[str, dict[str, str]] = {}
        self.messages_read = 0
        self._stream = _open(path)

    def close(self) -> None:
        """Close the file."""
        self._stream.close()

    def _size(self) -> int:
        return os.fstat(self._stream.fileno()).st_size

    def __enter__(self) -> RecordingReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def messages(self) -> Iterator[RecordedMessage]:
        """The messages on asimov's topics, in the order they were written."""
        schemas: dict[int, str] = {}
        topics: dict[int, str] = {}
        reader = _StrictStreamReader(
            self._stream, validate_crcs=True, record_size_limit=RECORD_SIZE_LIMIT
        )
        records = iter(reader.records)
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except Exception as error:  # corrupt input can fail anywhere in the library or zstd
                clean = _is_truncation(error) and reader.record_end == self._size()
                self.damage = _describe(error, self.messages_read, clean)
                return
            if isinstance(record, Message):
                topic = topics.get(record.channel_id)
                if topic is not None:
                    self.messages_read += 1
                    yield RecordedMessage(topic, record.log_time, record.publish_time, record.data)
            elif isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                # Only asimov's channels, with the schema they must have: foreign data is skipped.
                wanted = SCHEMA_NAMES.get(record.topic)
                if (
                    wanted is not None
                    and record.message_encoding == MESSAGE_ENCODING
                    and schemas.get(record.schema_id) == wanted
                ):
                    topics[record.id] = record.topic
            elif isinstance(record, Metadata):
                self.metadata[record.name] = dict(record.metadata)
            elif isinstance(record, Footer):
                self.complete = True


class _StrictStreamReader(StreamReader):
    """Stops at a record it does not know instead of skipping it.

    MCAP readers skip unknown opcodes (room for future record types), but
    asimov writes none: in its files an unknown opcode is a damaged byte, and
    skipping would silently drop a whole chunk of frames and play on.
    """

    # Where the last whole record ended: a file that stops exactly there was cut short cleanly.
    record_end = 0

    def _read_record(self, opcode: int, length: int) -> McapRecord | None:
        record = super()._read_record(opcode, length)
        if record is None:
            raise ValueError(f"unknown record type 0x{opcode:02x} ({length} bytes)")
        self.record_end = self._stream.count
        return record


def _open(path: Path) -> IO[bytes]:
    try:
        stream = open(path, "rb")  # noqa: SIM115 - closed by RecordingReader.close
    except OSError as error:
        raise BadRecording(f"cannot read {path}: {error.strerror or error}") from None
    try:
        head = stream.read(len(MAGIC))
    except OSError as error:
        stream.close()
        raise BadRecording(f"cannot read {path}: {error.strerror or error}") from None
    if head != MAGIC:
        stream.close()
        raise BadRecording(f"{path} is not an MCAP recording")
    stream.seek(0)
    return stream


def _describe(error: BaseException, messages: int, clean: bool) -> str:
    """The damage as one sentence: where the readable part ends, and what to try."""
    if clean:
        return (
            f"the recording ends after {messages} message(s) without its summary: it was cut "
            "short (killed, or a full disk); `mcap recover` rebuilds a complete file"
        )
    what = "it ends in the middle of a record" if _is_truncation(error) else f"{error}"
    return (
        f"the recording is damaged after {messages} message(s): {what} "
        "(a recording cut short can be mended with `mcap recover`)"
    )


def _is_truncation(error: BaseException) -> bool:
    from mcap.exceptions import EndOfFile

    return isinstance(error, EndOfFile | EOFError | struct.error)
