"""`RecordingReader`: the messages of an asimov MCAP recording, in file order, up to any damage.

The file is read as a stream of records, not through its summary, so a
recording cut short (a killed process, a full disk) still plays up to its
last complete chunk. What stops the reading early is kept in `damage`, a
sentence for the user; `complete` says whether the file ended with its
footer. A file that is not MCAP at all is refused at once (BadRecording).

`protocol` is the robot's protocol as far as the file has been read: its
`asimov` metadata's `protocol`, else that of its channels, else cloud (a file
from before the SDK protocol). A file with both protocols' channels, or
whose metadata names another protocol than its channels, is refused
(BadRecording) when that is read. `read_protocol` reads a complete file's
summary (every channel), or a file cut short up to its first message (where
asimov's own files have all their protocol's channels).

The camera's and microphone's channels (`/camera`, `/microphone`, format.py)
are read in either protocol: `media_channels` holds those read so far, each
with its metadata (its track). `read_outline` gives them with the protocol:
all of them from a complete file's summary; from a file cut short, none
(they come after its first message; the replay finds them as it plays).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import IO, NamedTuple

from mcap.reader import SeekingReader
from mcap.records import Channel, Footer, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from asimov_cli.recording.format import (
    ASIMOV_METADATA,
    MESSAGE_ENCODING,
    PROTOCOL_KEY,
    RecordedMessage,
    is_media_channel,
    protocol_of_channel,
)
from asimov_cli.session.errors import BadRecording
from asimov_cli.wire.protocols import WireProtocol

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
        # The asimov channels read so far: (topic, the protocol whose schema it has).
        self.channels: list[tuple[str, WireProtocol]] = []
        # The camera's and microphone's channels read so far: topic -> the channel's metadata.
        self.media_channels: dict[str, dict[str, str]] = {}
        self._stream = _open(path)

    @property
    def protocol(self) -> WireProtocol:
        """The robot's protocol, from what was read so far (see the module docstring)."""
        named = self.metadata.get(ASIMOV_METADATA, {}).get(PROTOCOL_KEY)
        if named is not None:
            return WireProtocol(named)  # _check_protocols made sure it is one
        return self.channels[0][1] if self.channels else WireProtocol.CLOUD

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
                if self._take_channel(record, schemas.get(record.schema_id, "")):
                    topics[record.id] = record.topic
            elif isinstance(record, Metadata):
                self.metadata[record.name] = dict(record.metadata)
                self._check_protocols()
            elif isinstance(record, Footer):
                self.complete = True

    def read_summary(self) -> bool:
        """Take a complete file's channels and metadata from its summary; False without one.

        BadRecording, as `messages` would raise it later, for a file that mixes the protocols.
        """
        try:
            seeking = SeekingReader(self._stream, validate_crcs=True)
            summary = seeking.get_summary()
            metadata = [] if summary is None else list(seeking.iter_metadata())
        except Exception:  # cut short or damaged: the stream pass finds what it can
            return False
        finally:
            self._stream.seek(0)
        if summary is None:
            return False
        for record in metadata:
            self.metadata[record.name] = dict(record.metadata)
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            self._take_channel(channel, schema.name if schema is not None else "")
        self._check_protocols()
        return True

    def _take_channel(self, channel: Channel, schema_name: str) -> bool:
        """True for one of asimov's channels, with the schema it must have (noted and checked)."""
        if channel.message_encoding != MESSAGE_ENCODING:
            return False  # foreign data is skipped
        if is_media_channel(channel.topic, schema_name):
            self.media_channels.setdefault(channel.topic, dict(channel.metadata))
            return True
        protocol = protocol_of_channel(channel.topic, schema_name)
        if protocol is None:
            return False
        if (channel.topic, protocol) not in self.channels:
            self.channels.append((channel.topic, protocol))
        self._check_protocols()
        return True

    def _check_protocols(self) -> None:
        """BadRecording for a file that mixes the protocols (its channels, or them and its word)."""
        by_protocol: dict[WireProtocol, list[str]] = {}
        for topic, protocol in self.channels:
            by_protocol.setdefault(protocol, []).append(f"`{topic}`")
        named = self.metadata.get(ASIMOV_METADATA, {}).get(PROTOCOL_KEY)
        if len(by_protocol) > 1:
            cloud = ", ".join(by_protocol[WireProtocol.CLOUD])
            sdk = ", ".join(by_protocol[WireProtocol.SDK])
            raise BadRecording(
                f"{self.path} mixes the cloud protocol's {cloud} and the SDK protocol's {sdk}: "
                "asimov replays one protocol per recording"
            )
        if named is None:
            return
        if named not in {p.value for p in WireProtocol}:
            raise BadRecording(f"{self.path} names protocol {named!r}, which asimov does not know")
        for protocol, channels in by_protocol.items():
            if protocol != named:
                raise BadRecording(
                    f"{self.path} says it holds the {named} protocol but has the {protocol} "
                    f"protocol's {', '.join(channels)}"
                )


class Outline(NamedTuple):
    """What a recording holds, read at open: its protocol and media channels (topic -> metadata).

    `indexed`: read from the file's summary, so `media` is all of them.
    """

    protocol: WireProtocol
    media: dict[str, dict[str, str]]
    indexed: bool


def read_outline(path: Path) -> Outline:
    """The protocol and media of the recording at `path`: its summary, else up to its first message.

    BadRecording for a file that is not MCAP, or mixes the protocols in what was read.
    """
    with RecordingReader(path) as reader:
        indexed = reader.read_summary()
        if not indexed:
            for _message in reader.messages():
                break
        return Outline(reader.protocol, dict(reader.media_channels), indexed)


def read_protocol(path: Path) -> WireProtocol:
    """The protocol of the recording at `path` (read_outline's)."""
    return read_outline(path).protocol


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
