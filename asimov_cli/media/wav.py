"""WAV files: read one with every check a speaker needs, write one whose header is always valid.

Reading (`read_wav_info`, then `pcm16_blocks`) accepts integer PCM only, as
RIFF/WAVE with a `fmt ` chunk of format 1 (PCM) or WAVE_FORMAT_EXTENSIBLE
with the PCM sub-format, at 8, 16, 24 or 32 bits a sample. What is not 16-bit
is converted to 16-bit as it is read (8-bit is unsigned; 24 and 32 bits keep
their top 16 bits), since the robot's speaker takes 16-bit PCM. Refused, with
a `WavError` that says why in one line: anything not RIFF/WAVE (RIFX, RF64,
another format), floating point, A-law, µ-law, ADPCM, MPEG and every other
compressed format, a file with no audio, and one that ends before its data
chunk says it does (truncated).

Writing (`WavWriter`) is 16-bit PCM, incremental: each `append` writes the
samples, then patches the two RIFF sizes and flushes, so the file on disk is
a complete WAV of everything appended so far at every moment (a process
killed half-way leaves a file that plays).
"""

from __future__ import annotations

import dataclasses
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import numpy as np

PCM_FORMAT = 0x0001
EXTENSIBLE_FORMAT = 0xFFFE
# The tail every WAVE_FORMAT_EXTENSIBLE sub-format GUID shares (its first two bytes are the tag).
_GUID_TAIL = b"\x00\x00\x00\x00\x10\x00\x80\x00\x00\xaa\x00\x38\x9b\x71"
_FORMAT_NAMES = {
    0x0002: "Microsoft ADPCM",
    0x0003: "IEEE floating point",
    0x0006: "A-law",
    0x0007: "µ-law",
    0x0011: "IMA ADPCM",
    0x0031: "GSM 6.10",
    0x0050: "MPEG",
    0x0055: "MP3",
}
SAMPLE_BITS = (8, 16, 24, 32)
MIN_SAMPLE_RATE = 8_000
MAX_SAMPLE_RATE = 192_000
MAX_CHANNELS = 8
HEADER_BYTES = 44  # what WavWriter writes before the samples
_MAX_DATA_BYTES = 0xFFFF_FFFF - (HEADER_BYTES - 8)  # the RIFF size is 32 bits


class WavError(ValueError):
    """A file that is not a WAV this program can play, or a WAV that cannot grow; one line."""


@dataclasses.dataclass(frozen=True, slots=True)
class WavInfo:
    """What a WAV file's header says, once checked against the file's length."""

    sample_rate: int
    channels: int
    bits: int  # a sample as stored: 8, 16, 24 or 32
    frames: int  # samples per channel
    data_offset: int  # where the samples start in the file

    @property
    def block_align(self) -> int:
        """Bytes per frame (one sample of every channel) as stored."""
        return self.channels * self.bits // 8

    @property
    def duration_s(self) -> float:
        return self.frames / self.sample_rate


def read_wav_info(path: Path) -> WavInfo:
    """The checked header of the WAV at `path`; WavError if it is not one we play.

    OSError when it cannot be read at all (missing, a directory, no permission).
    """
    with path.open("rb") as file:
        file_size = file.seek(0, 2)
        file.seek(0)
        return _parse(file, file_size)


def _parse(file: BinaryIO, file_size: int) -> WavInfo:
    head = file.read(12)
    if len(head) < 12:
        raise WavError("is not a WAV file (shorter than a RIFF header)")
    riff, _size, wave = struct.unpack("<4sI4s", head)
    if riff == b"RIFX":
        raise WavError("is a big-endian WAV (RIFX), which is not supported")
    if riff == b"RF64":
        raise WavError("is an RF64 WAV (over 4 GiB), which is not supported")
    if riff != b"RIFF" or wave != b"WAVE":
        raise WavError("is not a WAV file (no RIFF/WAVE header)")
    fmt: tuple[int, int, int] | None = None
    offset = 12
    while True:
        header = file.read(8)
        if len(header) < 8:
            if fmt is None:
                raise WavError("is not a complete WAV file (no fmt chunk)")
            raise WavError("has no data chunk (no audio)")
        chunk_id, size = struct.unpack("<4sI", header)
        body = offset + 8
        if chunk_id == b"data":
            if fmt is None:
                raise WavError("is not a valid WAV file (its data comes before its fmt chunk)")
            return _with_data(fmt, body, size, file_size)
        if body + size > file_size:
            raise WavError(f"is truncated (its {_chunk_name(chunk_id)} chunk ends past the file)")
        if chunk_id == b"fmt ":
            fmt = _parse_fmt(file.read(size))
        offset = body + size + (size & 1)  # chunks are padded to an even length
        file.seek(offset)


def _chunk_name(chunk_id: bytes) -> str:
    text = chunk_id.decode("latin-1")
    return repr(text) if text.isprintable() else "a"


def _parse_fmt(body: bytes) -> tuple[int, int, int]:
    """(sample_rate, channels, bits) of a `fmt ` chunk, or WavError."""
    if len(body) < 16:
        raise WavError("is not a valid WAV file (its fmt chunk is too short)")
    tag, channels, rate, _byte_rate, block_align, bits = struct.unpack("<HHIIHH", body[:16])
    if tag == EXTENSIBLE_FORMAT:
        if len(body) < 40 or body[26:40] != _GUID_TAIL:
            raise WavError("holds audio of an unknown extensible format, not PCM")
        (tag,) = struct.unpack("<H", body[24:26])
    if tag != PCM_FORMAT:
        name = _FORMAT_NAMES.get(tag, f"format {tag:#06x}")
        raise WavError(f"holds {name} audio, not PCM: convert it to 16-bit PCM first")
    if bits not in SAMPLE_BITS:
        raise WavError(f"has {bits}-bit samples; PCM of 8, 16, 24 or 32 bits plays")
    if not 1 <= channels <= MAX_CHANNELS:
        raise WavError(f"has {channels} channels; 1 to {MAX_CHANNELS} play")
    if not MIN_SAMPLE_RATE <= rate <= MAX_SAMPLE_RATE:
        raise WavError(
            f"is at {rate} Hz; {MIN_SAMPLE_RATE} to {MAX_SAMPLE_RATE} Hz play (resample it first)"
        )
    if block_align != channels * bits // 8:
        raise WavError(
            f"is not a valid WAV file (a frame of {channels} x {bits} bits is not "
            f"{block_align} bytes)"
        )
    return rate, channels, bits


def _with_data(fmt: tuple[int, int, int], offset: int, size: int, file_size: int) -> WavInfo:
    rate, channels, bits = fmt
    held = file_size - offset
    if size > held:
        raise WavError(f"is truncated (its data chunk says {size} bytes, the file holds {held})")
    block_align = channels * bits // 8
    if size % block_align:
        raise WavError(
            f"is truncated (its {size} bytes of data end inside a frame of {block_align} bytes)"
        )
    if size == 0:
        raise WavError("is empty (its data chunk holds no audio)")
    return WavInfo(rate, channels, bits, size // block_align, offset)


def to_pcm16(raw: bytes, bits: int) -> bytes:
    """Little-endian PCM of `bits` bits a sample as 16-bit (the top 16 bits, no dither)."""
    if bits == 16:
        return raw
    data = np.frombuffer(raw, dtype=np.uint8)
    if bits == 8:  # unsigned, centred on 128
        return ((data.astype(np.int16) - 128) << 8).astype("<i2").tobytes()
    width = bits // 8
    return data.reshape(-1, width)[:, width - 2 :].tobytes()  # the two most significant bytes


def pcm16_blocks(path: Path, info: WavInfo, frames_per_block: int) -> Iterator[bytes]:
    """The file's samples as 16-bit interleaved PCM, `frames_per_block` frames at a time.

    WavError if the file shrank since `info` was read.
    """
    left = info.frames * info.block_align
    with path.open("rb") as file:
        file.seek(info.data_offset)
        while left > 0:
            raw = file.read(min(left, frames_per_block * info.block_align))
            if not raw or len(raw) % info.block_align:
                raise WavError("was cut short while it was being read")
            left -= len(raw)
            yield to_pcm16(raw, info.bits)


def wav_header(sample_rate: int, channels: int, data_bytes: int) -> bytes:
    """The 44-byte header of a 16-bit PCM WAV holding `data_bytes` bytes of samples."""
    block_align = channels * 2
    return struct.pack(
        "<4sI4s4sIHHIIHH4sI",
        b"RIFF",
        HEADER_BYTES - 8 + data_bytes,
        b"WAVE",
        b"fmt ",
        16,
        PCM_FORMAT,
        channels,
        sample_rate,
        sample_rate * block_align,
        block_align,
        16,
        b"data",
        data_bytes,
    )


class WavWriter:
    """A 16-bit PCM WAV written as samples arrive, a complete file after every `append`."""

    def __init__(self, file: BinaryIO, sample_rate: int, channels: int) -> None:
        """Write the header of an empty WAV to `file` (opened for binary writing, at 0)."""
        if sample_rate <= 0 or channels <= 0:
            raise ValueError(f"a WAV at {sample_rate} Hz with {channels} channels")
        self.sample_rate = sample_rate
        self.channels = channels
        self.data_bytes = 0
        self._file = file
        file.write(wav_header(sample_rate, channels, 0))
        file.flush()

    @classmethod
    def create(cls, path: Path, sample_rate: int, channels: int, *, overwrite: bool) -> WavWriter:
        """A new file at `path`; FileExistsError if there is one and not `overwrite`."""
        file = path.open("wb" if overwrite else "xb")
        try:
            return cls(file, sample_rate, channels)
        except BaseException:
            file.close()
            raise

    @property
    def frames(self) -> int:
        """Samples per channel written so far."""
        return self.data_bytes // (2 * self.channels)

    @property
    def duration_s(self) -> float:
        return self.frames / self.sample_rate

    def append(self, pcm: bytes) -> None:
        """Add interleaved int16 LE samples; the sizes are patched and the file flushed.

        WavError, with nothing written, when the file would pass the 4 GiB a WAV can hold.
        """
        if len(pcm) % (2 * self.channels):
            raise ValueError(f"{len(pcm)} bytes is not whole {self.channels}-channel frames")
        if self.data_bytes + len(pcm) > _MAX_DATA_BYTES:
            raise WavError("is full: a WAV file holds at most 4 GiB")
        file = self._file
        file.seek(HEADER_BYTES + self.data_bytes)
        file.write(pcm)
        self.data_bytes += len(pcm)
        # The samples first, then the sizes that cover them: valid at every step.
        file.seek(4)
        file.write(struct.pack("<I", HEADER_BYTES - 8 + self.data_bytes))
        file.seek(HEADER_BYTES - 4)
        file.write(struct.pack("<I", self.data_bytes))
        file.flush()

    def close(self) -> None:
        """Close the file (it is already complete); safe to call twice."""
        self._file.close()
