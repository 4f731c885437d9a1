"""WAV files: what play-sound accepts (and refuses, in one line), and what listen writes."""

from __future__ import annotations

import struct
import wave
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asimov_cli.media.wav import (
    HEADER_BYTES,
    WavError,
    WavWriter,
    pcm16_blocks,
    read_wav_info,
    to_pcm16,
)

_EXTENSIBLE_TAIL = b"\x00\x00\x00\x00\x10\x00\x80\x00\x00\xaa\x00\x38\x9b\x71"


def fmt_chunk(tag: int = 1, channels: int = 1, rate: int = 16000, bits: int = 16) -> bytes:
    align = channels * bits // 8
    body = struct.pack("<HHIIHH", tag, channels, rate, rate * align, align, bits)
    return b"fmt " + struct.pack("<I", len(body)) + body


def extensible_fmt(sub_tag: int, bits: int = 16, channels: int = 2, rate: int = 48000) -> bytes:
    align = channels * bits // 8
    body = struct.pack("<HHIIHH", 0xFFFE, channels, rate, rate * align, align, bits)
    body += struct.pack("<HHI", 22, bits, 3) + struct.pack("<H", sub_tag) + _EXTENSIBLE_TAIL
    return b"fmt " + struct.pack("<I", len(body)) + body


def riff(*chunks: bytes, kind: bytes = b"RIFF") -> bytes:
    body = b"WAVE" + b"".join(chunks)
    return kind + struct.pack("<I", len(body)) + body


def data_chunk(samples: bytes, claimed: int | None = None) -> bytes:
    size = len(samples) if claimed is None else claimed
    return b"data" + struct.pack("<I", size) + samples


def write(tmp_path: Path, content: bytes) -> Path:
    path = tmp_path / "sound.wav"
    path.write_bytes(content)
    return path


def stdlib_wav(path: Path, samples: np.ndarray, rate: int, channels: int) -> None:
    with wave.open(str(path), "wb") as out:
        out.setnchannels(channels)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(samples.astype("<i2").tobytes())


def test_a_wav_the_standard_library_wrote_reads_back_sample_for_sample(tmp_path: Path) -> None:
    samples = (np.arange(-5000, 5000, 7)[:1428] * 3).astype("<i2")
    path = tmp_path / "std.wav"
    stdlib_wav(path, samples, 22050, 2)
    info = read_wav_info(path)
    assert (info.sample_rate, info.channels, info.bits, info.frames) == (22050, 2, 16, 714)
    assert info.duration_s == pytest.approx(714 / 22050)
    assert b"".join(pcm16_blocks(path, info, 100)) == samples.tobytes()


def test_chunks_before_the_data_are_skipped_with_their_padding(tmp_path: Path) -> None:
    samples = struct.pack("<4h", 1, -1, 300, -300)
    odd = b"LIST" + struct.pack("<I", 3) + b"abc" + b"\x00"  # odd length: one pad byte
    path = write(tmp_path, riff(fmt_chunk(), odd, data_chunk(samples), b"junk"))
    info = read_wav_info(path)
    assert info.frames == 4
    assert b"".join(pcm16_blocks(path, info, 3)) == samples


def test_the_extensible_header_with_the_pcm_sub_format_plays(tmp_path: Path) -> None:
    samples = struct.pack("<4h", 1, 2, 3, 4)
    path = write(tmp_path, riff(extensible_fmt(1), data_chunk(samples)))
    info = read_wav_info(path)
    assert (info.sample_rate, info.channels, info.frames) == (48000, 2, 2)


@pytest.mark.parametrize(
    ("bits", "stored", "expected"),
    [
        (8, bytes([0, 128, 255]), [-32768, 0, 32512]),
        (24, b"\x12\x00\x80" + b"\xff\xff\x7f" + b"\x00\x01\x00", [-32768, 32767, 1]),
        (32, struct.pack("<3i", -(2**31), 2**31 - 1, 65536 * 5 + 123), [-32768, 32767, 5]),
    ],
)
def test_other_integer_widths_are_converted_to_their_top_16_bits(
    tmp_path: Path, bits: int, stored: bytes, expected: list[int]
) -> None:
    assert list(np.frombuffer(to_pcm16(stored, bits), "<i2")) == expected
    path = write(tmp_path, riff(fmt_chunk(bits=bits), data_chunk(stored)))
    info = read_wav_info(path)
    assert (info.bits, info.frames) == (bits, 3)
    assert list(np.frombuffer(b"".join(pcm16_blocks(path, info, 2)), "<i2")) == expected


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "is not a WAV file (shorter than a RIFF header)"),
        (b"ID3\x03" + bytes(40), "is not a WAV file (no RIFF/WAVE header)"),
        (riff(fmt_chunk(), data_chunk(b"\0\0"), kind=b"RIFX"), "big-endian WAV (RIFX)"),
        (riff(fmt_chunk(), data_chunk(b"\0\0"), kind=b"RF64"), "RF64"),
        (b"RIFF\x10\x00\x00\x00AVI LIST" + bytes(8), "no RIFF/WAVE header"),
        (riff(fmt_chunk(tag=3, bits=32), data_chunk(bytes(8))), "floating point audio, not PCM"),
        (riff(fmt_chunk(tag=6, bits=8), data_chunk(bytes(8))), "holds A-law audio, not PCM"),
        (riff(fmt_chunk(tag=7, bits=8), data_chunk(bytes(8))), "holds µ-law audio, not PCM"),
        (riff(fmt_chunk(tag=0x11, bits=4), data_chunk(bytes(8))), "IMA ADPCM audio, not PCM"),
        (riff(fmt_chunk(tag=0x55), data_chunk(bytes(8))), "MP3 audio, not PCM"),
        (riff(fmt_chunk(tag=0x1234), data_chunk(bytes(8))), "holds format 0x1234 audio, not PCM"),
        (riff(extensible_fmt(3, bits=32), data_chunk(bytes(16))), "floating point audio, not PCM"),
        (riff(fmt_chunk(bits=12), data_chunk(bytes(8))), "12-bit samples"),
        (riff(fmt_chunk(channels=0), data_chunk(bytes(8))), "0 channels"),
        (riff(fmt_chunk(rate=4000), data_chunk(bytes(8))), "4000 Hz"),
        (riff(fmt_chunk(), data_chunk(b"")), "is empty (its data chunk holds no audio)"),
        (riff(fmt_chunk(), data_chunk(bytes(10), claimed=100)), "is truncated (its data chunk"),
        (riff(fmt_chunk(channels=2), data_chunk(bytes(6))), "end inside a frame of 4 bytes"),
        (riff(fmt_chunk()), "has no data chunk"),
        (riff(data_chunk(bytes(4)), fmt_chunk()), "its data comes before its fmt chunk"),
        (riff(), "no fmt chunk"),
        (riff(fmt_chunk())[:-4], "truncated (its 'fmt ' chunk ends past the file)"),
    ],
)
def test_anything_but_a_complete_pcm_wav_is_refused_with_one_line(
    tmp_path: Path, content: bytes, message: str
) -> None:
    with pytest.raises(WavError) as refused:
        read_wav_info(write(tmp_path, content))
    assert message in str(refused.value)
    assert "\n" not in str(refused.value)


def test_the_writer_leaves_a_valid_wav_after_every_append(tmp_path: Path) -> None:
    path = tmp_path / "out.wav"
    writer = WavWriter.create(path, 16000, 2, overwrite=False)
    written = b""
    with wave.open(str(path)) as empty:
        assert (empty.getnframes(), empty.getnchannels(), empty.getframerate()) == (0, 2, 16000)
    for n in range(1, 6):
        pcm = np.full(n * 2 * 10, n, "<i2").tobytes()  # 10n frames of 2 channels
        writer.append(pcm)
        written += pcm
        with wave.open(str(path)) as reading:  # while the writer still has it open
            assert reading.getsampwidth() == 2
            assert reading.readframes(10**6) == written
    assert writer.frames == 150 and writer.duration_s == pytest.approx(150 / 16000)
    writer.close()
    writer.close()
    assert path.stat().st_size == HEADER_BYTES + len(written)
    assert read_wav_info(path).frames == 150


def test_the_writer_refuses_an_existing_file_unless_told(tmp_path: Path) -> None:
    path = tmp_path / "out.wav"
    path.write_bytes(b"precious")
    with pytest.raises(FileExistsError):
        WavWriter.create(path, 16000, 1, overwrite=False)
    assert path.read_bytes() == b"precious"
    WavWriter.create(path, 16000, 1, overwrite=True).close()
    assert path.stat().st_size == HEADER_BYTES


def test_the_writer_takes_whole_frames_only(tmp_path: Path) -> None:
    writer = WavWriter.create(tmp_path / "out.wav", 8000, 2, overwrite=False)
    with pytest.raises(ValueError, match="not whole 2-channel frames"):
        writer.append(b"\0\0")
    writer.close()


@settings(max_examples=40, deadline=None)
@given(
    rate=st.integers(8000, 192000),
    channels=st.integers(1, 8),
    blocks=st.lists(st.binary(max_size=64), max_size=6),
    read_block=st.integers(1, 50),
)
def test_what_the_writer_wrote_reads_back(
    tmp_path_factory: pytest.TempPathFactory,
    rate: int,
    channels: int,
    blocks: list[bytes],
    read_block: int,
) -> None:
    path = tmp_path_factory.mktemp("wav") / "round.wav"
    frame = 2 * channels
    whole = [b[: len(b) - len(b) % frame] for b in blocks]
    writer = WavWriter.create(path, rate, channels, overwrite=False)
    for pcm in whole:
        writer.append(pcm)
    writer.close()
    data = b"".join(whole)
    if not data:
        with pytest.raises(WavError, match="is empty"):
            read_wav_info(path)
        return
    info = read_wav_info(path)
    assert (info.sample_rate, info.channels, info.bits) == (rate, channels, 16)
    assert b"".join(pcm16_blocks(path, info, read_block)) == data
