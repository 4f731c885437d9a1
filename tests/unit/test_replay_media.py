"""A replay's camera and microphone: the recorded frames and audio, in order, at the recorded pace.

Recordings are written with the real Recorder and the real encoders; the
replay runs on an injected clock, so the pace is checked exactly, not timed.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import numpy as np
import pytest
from test_replay import Sink

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.recording.format import CAMERA_TOPIC, MICROPHONE_TOPIC
from asimov_cli.recording.media_codec import encode_audio, encode_frame
from asimov_cli.recording.writer import Recorder
from asimov_cli.session.errors import NoCamera, NoMicrophone, ReadOnlySource, UsageError
from asimov_cli.transports.replay import ReplayTransport
from asimov_cli.wire import edge_cloud_pb2 as pb

T0_US = 1_700_000_000_000_000
W, H = 64, 48


def colour(n: int) -> bytes:
    """A flat picture whose colour says which frame it is."""
    return bytes([(n * 40) % 256, 255 - (n * 40) % 256, 128]) * (W * H)


def pcm(n: int, samples: int = 1600) -> bytes:
    return (np.full(samples, n * 100, dtype="<i2")).tobytes()


def write(
    path: Path, *, camera: bool = True, audio: bool = True, finish: bool = True
) -> list[tuple[str, int]]:
    """10 telemetry frames 100 ms apart, a frame 50 ms after every other, 100 ms audio blocks.

    The media channels come after the first telemetry frame, as the recorder
    writes them. Without `finish` the file is cut short (no summary). Returns
    (kind, received_us) of every message in the order written.
    """
    recorder = Recorder.create(path)
    written = []
    for i in range(10):
        at = T0_US + i * 100_000
        message = pb.EdgeTelemetry(timestamp_us=at, sequence=i)
        recorder.on_telemetry(message.SerializeToString(), at, message)
        written.append(("telemetry", at))
        if audio:
            recorder.open_media_channel(MICROPHONE_TOPIC, {"track": "mic"})
            block = encode_audio(pcm(i), 16000, 1, at - 100_000)
            recorder.add_media(MICROPHONE_TOPIC, block, at, at - 100_000)
            written.append(("audio", at))
        if camera and i % 2 == 0:
            recorder.open_media_channel(CAMERA_TOPIC, {"track": "front"})
            frame = VideoFrame(W, H, colour(i // 2), at + 50_000, "front")
            recorder.add_media(CAMERA_TOPIC, encode_frame(frame), at + 50_000, at + 50_000)
            written.append(("frame", at + 50_000))
    if not finish:
        recorder.flush()  # on disk, but no summary yet: a copy now is a recording cut short
        path.with_suffix(".cut").write_bytes(path.read_bytes())
    recorder.finish()
    if not finish:
        path.with_suffix(".cut").replace(path)
    return written


class Clock:
    """Monotonic time that moves only when the replay sleeps (after the loop has turned)."""

    def __init__(self) -> None:
        self.now = 50.0

    def __call__(self) -> float:
        return self.now

    async def sleep(self, seconds: float) -> None:
        await asyncio.sleep(0)  # what was delivered before the sleep arrives before it ends
        self.now += seconds


def flat(frame: VideoFrame) -> tuple[int, int, int]:
    r, g, b = (round(float(x)) for x in frame.array().reshape(-1, 3).mean(axis=0))
    return r, g, b


@pytest.mark.parametrize("speed", [1.0, 2.0])
async def test_frames_and_audio_come_back_in_order_at_the_recorded_pace(
    tmp_path: Path, speed: float
) -> None:
    path = tmp_path / "media.mcap"
    written = write(path)
    clock, sink = Clock(), Sink()
    sink.streams = 0  # nobody reads the telemetry: the media readers start the replay
    transport = ReplayTransport(path, speed=speed, monotonic=clock, sleep=clock.sleep)
    await transport.open(sink)
    media = transport.media
    assert media is not None and media.cameras() == ["front"]
    seen: list[tuple[str, int, float]] = []
    frames: list[VideoFrame] = []
    chunks: list[AudioChunk] = []

    def on_frame(frame: VideoFrame) -> None:
        frames.append(frame)
        seen.append(("frame", frame.received_us, clock.now))

    def on_chunk(chunk: AudioChunk) -> None:
        chunks.append(chunk)
        seen.append(("audio", chunk.received_us, clock.now))

    await media.watch_camera(on_frame)
    await media.listen(on_chunk)
    await asyncio.wait_for(sink.done.wait(), 10)
    await asyncio.sleep(0.01)
    await transport.close()

    # Everything recorded, in the recorded order, each when it was due on the replay's clock.
    assert [(kind, at) for kind, at, _ in seen] == [w for w in written if w[0] != "telemetry"]
    start = seen[0][2] - (seen[0][1] - T0_US) / 1e6 / speed
    for _kind, at, when in seen:
        assert when == pytest.approx(start + (at - T0_US) / 1e6 / speed, abs=1e-6)
    # The pictures and the samples are those recorded.
    assert [f.sequence for f in frames] == [1, 2, 3, 4, 5]
    assert {f.track for f in frames} == {"front"}
    for n, frame in enumerate(frames):
        expected = colour(n)[:3]
        assert all(abs(a - b) <= 3 for a, b in zip(flat(frame), expected, strict=True))
    assert [c.pcm for c in chunks] == [pcm(i) for i in range(10)]
    assert {(c.sample_rate, c.channels, c.track) for c in chunks} == {(16000, 1, "mic")}
    telemetry = [value[1] for kind, value in sink.calls if kind == "telemetry"]  # type: ignore[index]
    assert telemetry == [at for kind, at in written if kind == "telemetry"]


async def test_a_recording_without_media_says_so_at_once(tmp_path: Path) -> None:
    path = tmp_path / "plain.mcap"
    write(path, camera=False, audio=False)
    transport = ReplayTransport(path)
    await transport.open(Sink())
    media = transport.media
    assert media is not None and media.cameras() == []
    with pytest.raises(NoCamera) as camera:  # not after its timeout: the summary says it all
        await asyncio.wait_for(media.watch_camera(lambda f: None, timeout=60), 5)
    with pytest.raises(NoMicrophone) as microphone:
        await asyncio.wait_for(media.listen(lambda c: None, timeout=60), 5)
    assert camera.value.exit_code == microphone.value.exit_code == 3
    assert "holds no camera frames" in str(camera.value)
    await transport.close()


async def test_a_camera_not_in_the_recording_is_refused_naming_the_one_there(
    tmp_path: Path,
) -> None:
    path = tmp_path / "front.mcap"
    write(path, audio=False)
    transport = ReplayTransport(path)
    await transport.open(Sink())
    assert transport.media is not None
    with pytest.raises(UsageError, match="no camera named 'back'; its camera: front"):
        await transport.media.watch_camera(lambda f: None, camera="back")
    await transport.media.watch_camera(lambda f: None, camera="front")
    with pytest.raises(ReadOnlySource) as speaker:
        await transport.media.open_speaker(16000, 1)
    assert speaker.value.exit_code == 2
    await transport.close()


async def test_a_recording_cut_short_finds_its_camera_as_it_plays(tmp_path: Path) -> None:
    path = tmp_path / "cut.mcap"
    write(path, audio=False, finish=False)
    sink = Sink()
    transport = ReplayTransport(path, speed=100.0)
    await transport.open(sink)
    media = transport.media
    assert media is not None and media.cameras() == []  # no summary: not known yet
    frames: list[VideoFrame] = []
    await asyncio.wait_for(media.watch_camera(frames.append, timeout=30), 10)
    assert media.cameras() == ["front"]
    await asyncio.wait_for(sink.done.wait(), 10)
    await asyncio.sleep(0.01)
    assert frames  # those after the reader subscribed
    # Once the whole file was played, no camera will come: at once.
    with pytest.raises(NoMicrophone):
        await asyncio.wait_for(media.listen(lambda c: None, timeout=60), 5)
    await transport.close()
