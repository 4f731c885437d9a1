"""Camera frames and microphone audio as a recording's Foxglove messages, and back.

A frame goes in as a `foxglove.CompressedImage` holding a JPEG (Pillow), its
`frame_id` the video track's name; audio as a `foxglove.RawAudio` holding the
track's int16 PCM exactly as it came (`pcm-s16`). Reading them back gives the
`VideoFrame` and `AudioChunk` every link delivers (asimov_cli/media/frames.py):
a JPEG decodes to RGB24 with Pillow, the one image codec asimov has (video is
decoded by the LiveKit SDK alone).
"""

from __future__ import annotations

import io

from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.RawAudio_pb2 import RawAudio
from google.protobuf.timestamp_pb2 import Timestamp
from PIL import Image

from asimov_cli.media.frames import AudioChunk, VideoFrame

JPEG_QUALITY = 78
"""Enough for a teleop view: the sim's 320x240 picture is 6 KB (bench/record_overhead.py)."""
JPEG_FORMAT = "jpeg"
PCM_FORMAT = "pcm-s16"
# A recording's JPEG larger than this is not one asimov wrote; it is not decoded.
MAX_PIXELS = 8192 * 8192


def _stamp(time_us: int) -> Timestamp:
    seconds, micros = divmod(max(time_us, 0), 1_000_000)
    return Timestamp(seconds=seconds, nanos=micros * 1000)


def _stamp_us(stamp: Timestamp) -> int:
    return int(stamp.seconds) * 1_000_000 + int(stamp.nanos) // 1000


def encode_frame(frame: VideoFrame, *, quality: int = JPEG_QUALITY) -> bytes:
    """`frame` as a serialized CompressedImage: a JPEG, stamped with when it came.

    Pillow's standard Huffman tables, not ones optimized per picture: those
    make each JPEG a quarter smaller, but the file larger, as the chunk's zstd
    then finds less that repeats from frame to frame. About 0.5 ms at 320x240,
    10 ms or more at 1920x1080: the recorder runs it in a worker thread (Pillow
    lets go of the interpreter while it encodes).
    """
    picture = Image.frombuffer("RGB", (frame.width, frame.height), frame.rgb, "raw", "RGB", 0, 1)
    out = io.BytesIO()
    picture.save(out, format="JPEG", quality=quality)
    message = CompressedImage(
        timestamp=_stamp(frame.received_us),
        frame_id=frame.track,
        data=out.getvalue(),
        format=JPEG_FORMAT,
    )
    return message.SerializeToString()


def decode_frame(payload: bytes, *, received_us: int, sequence: int) -> VideoFrame:
    """A recorded CompressedImage as an RGB24 frame; ValueError for one that is not a JPEG.

    The frame carries the time it was received at when recorded (`received_us`),
    as a replay's telemetry does.
    """
    message = CompressedImage.FromString(payload)
    if message.format.lower() not in (JPEG_FORMAT, "jpg"):
        raise ValueError(f"a {message.format!r} image, not a JPEG")
    try:
        with Image.open(io.BytesIO(message.data), formats=["JPEG"]) as picture:
            if picture.width * picture.height > MAX_PIXELS:
                raise ValueError(f"a {picture.width}x{picture.height} JPEG is too large")
            rgb = picture.convert("RGB")
            return VideoFrame(
                rgb.width, rgb.height, rgb.tobytes(), received_us, message.frame_id, sequence
            )
    except (OSError, Image.DecompressionBombError) as error:
        raise ValueError(f"the JPEG does not decode: {error}") from None


def encode_audio(pcm: bytes, sample_rate: int, channels: int, start_us: int) -> bytes:
    """Interleaved int16 PCM as a serialized RawAudio whose first sample came at `start_us`."""
    message = RawAudio(
        timestamp=_stamp(start_us),
        data=pcm,
        format=PCM_FORMAT,
        sample_rate=sample_rate,
        number_of_channels=channels,
    )
    return message.SerializeToString()


def decode_audio(payload: bytes, *, received_us: int, track: str) -> AudioChunk:
    """A recorded RawAudio as an AudioChunk; ValueError for one that is not int16 PCM."""
    message = RawAudio.FromString(payload)
    if message.format != PCM_FORMAT:
        raise ValueError(f"{message.format!r} audio, not {PCM_FORMAT}")
    return AudioChunk(
        message.sample_rate, message.number_of_channels, message.data, received_us, track
    )


def audio_start_us(payload: bytes) -> int:
    """When a recorded RawAudio's first sample came (its timestamp)."""
    return _stamp_us(RawAudio.FromString(payload).timestamp)
