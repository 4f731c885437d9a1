"""One camera frame and one block of audio, as every link delivers them.

Whatever the link (LiveKit decodes the video and resamples the audio, the
in-process link hands the simulator's pixels over, a recording decodes its
JPEGs), a frame reaches its readers as tightly packed RGB24 and audio as
interleaved signed 16-bit little-endian PCM, so a view, a file writer or a
recorder is the same code for all of them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

PCM_SAMPLE_BYTES = 2  # signed 16-bit


@dataclasses.dataclass(frozen=True, slots=True)
class VideoFrame:
    """One camera frame: `width` x `height` RGB24 pixels, row after row, no padding."""

    width: int
    height: int
    rgb: bytes
    received_us: int  # wall clock (wire.codec.now_us) when it reached this process
    track: str = "camera"  # the video track's name on its link
    sequence: int = 0  # counts the frames of this track delivered to this process, from 1

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0 or len(self.rgb) != self.width * self.height * 3:
            raise ValueError(
                f"an RGB24 frame of {self.width}x{self.height} is {self.width * self.height * 3}"
                f" bytes, got {len(self.rgb)}"
            )

    def array(self) -> npt.NDArray[np.uint8]:
        """The pixels as a read-only (height, width, 3) array, without a copy."""
        return np.frombuffer(self.rgb, dtype=np.uint8).reshape(self.height, self.width, 3)


@dataclasses.dataclass(frozen=True, slots=True)
class AudioChunk:
    """One block of audio: interleaved int16 PCM at `sample_rate`, `channels` channels."""

    sample_rate: int
    channels: int
    pcm: bytes
    received_us: int
    track: str = "microphone"  # the audio track's name (the robot's side: who published it)

    def __post_init__(self) -> None:
        if self.sample_rate <= 0 or self.channels <= 0:
            raise ValueError(f"audio at {self.sample_rate} Hz, {self.channels} channels")
        if len(self.pcm) % (PCM_SAMPLE_BYTES * self.channels):
            raise ValueError(
                f"{len(self.pcm)} bytes is not a whole number of {self.channels}-channel samples"
            )

    @property
    def samples_per_channel(self) -> int:
        return len(self.pcm) // (PCM_SAMPLE_BYTES * self.channels)

    @property
    def duration_s(self) -> float:
        return self.samples_per_channel / self.sample_rate

    def array(self) -> npt.NDArray[np.int16]:
        """The samples as a read-only (samples, channels) int16 array, without a copy."""
        return np.frombuffer(self.pcm, dtype="<i2").reshape(-1, self.channels)
