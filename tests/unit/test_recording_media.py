"""The camera and microphone in a recording: which frames, their JPEGs, the audio, the metadata.

The robot side is the in-process link's (`link.robot.media`), pushed by the
test; the recorder subscribes through `link.client.media` as it does under
`--record`. Files are read back with the MCAP project's reader and the
mcap-protobuf decoder (the Foxglove schemas from the file), and with Pillow.
"""

from __future__ import annotations

import asyncio
import io
import logging
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from PIL import Image

from asimov_cli.media.frames import VideoFrame
from asimov_cli.recording import media as media_module
from asimov_cli.recording.media import FramePicker, MediaRecorder
from asimov_cli.recording.media_codec import decode_frame, encode_frame
from asimov_cli.recording.writer import Recorder
from asimov_cli.session.errors import RecordingFailed
from asimov_cli.transports.inprocess import InProcessLink

W, H = 320, 240
RATE = 16_000
CHUNK_SAMPLES = 160  # 10 ms at 16 kHz


def picture(n: int) -> bytes:
    """A test picture that differs with `n`: gradients and a bright band that moves."""
    y, x = np.mgrid[0:H, 0:W]
    rgb = np.stack([x * 255 // W, y * 255 // H, np.full_like(x, (n * 37) % 256)], axis=-1)
    rgb[(n * 10) % H : (n * 10) % H + 20, :, :] = 250
    return rgb.astype(np.uint8).tobytes()


def tone(n: int, channels: int = 1) -> bytes:
    """10 ms of a ramp that differs with `n`, as int16 PCM."""
    samples = (np.arange(CHUNK_SAMPLES * channels) + n * 1000) % 20_000 - 10_000
    return samples.astype("<i2").tobytes()


def read(path: Path) -> dict[str, list[tuple[Any, Any]]]:
    """Topic -> [(MCAP message, decoded protobuf)] by the mcap + mcap_protobuf reader."""
    found: dict[str, list[tuple[Any, Any]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages():
            found.setdefault(channel.topic, []).append((message, decoded))
    return found


def summary(path: Path) -> Any:
    with path.open("rb") as stream:
        return make_reader(stream).get_summary()


def metadata(path: Path) -> dict[str, dict[str, str]]:
    with path.open("rb") as stream:
        return {m.name: dict(m.metadata) for m in make_reader(stream).iter_metadata()}


def mean_error(jpeg: bytes, rgb: bytes) -> float:
    with Image.open(io.BytesIO(jpeg)) as image:
        assert image.format == "JPEG" and image.size == (W, H)
        got = np.asarray(image.convert("RGB"), dtype=np.int16)
    want = np.frombuffer(rgb, dtype=np.uint8).reshape(H, W, 3).astype(np.int16)
    return float(np.abs(got - want).mean())


# ------------------------------------------------------------------ FramePicker
def test_the_picker_takes_frames_evenly_at_most_the_rate() -> None:
    def taken(fps: float, times_ms: list[float]) -> list[float]:
        picker = FramePicker(fps)
        return [t for t in times_ms if picker.take(round(t * 1000))]

    ten_fps = [i * 100.0 for i in range(20)]
    assert taken(5, ten_fps) == ten_fps[::2]
    assert taken(10, ten_fps) == ten_fps
    assert taken(2, ten_fps) == ten_fps[::5]
    four = taken(4, ten_fps)  # 2 of every 5 frames: 4 a second on the grid
    assert four == [0, 300, 500, 800, 1000, 1300, 1500, 1800]
    assert taken(20, ten_fps) == ten_fps  # never more than there are
    # A camera's jitter does not halve the rate...
    jittered = [t + (-3 if i % 2 else 3) for i, t in enumerate(ten_fps)]
    assert len(taken(5, jittered)) == 10
    # ...and after a stall the grid starts again at the next frame.
    assert taken(5, [0, 200, 1500, 1600, 1700, 1800]) == [0, 200, 1500, 1700]
    with pytest.raises(ValueError):
        FramePicker(0)


# --------------------------------------------------------------- the recording
async def record(
    path: Path,
    *,
    frames: int = 0,
    chunks: int = 0,
    camera_fps: float = 5.0,
    audio: bool = True,
    period_s: float = 0.05,
    channels: int = 1,
    camera_name: str = "camera",
) -> tuple[Recorder, MediaRecorder, list[bytes], list[bytes]]:
    """Push `frames` pictures (every `period_s`) and `chunks` 10 ms audio chunks while recording."""
    link = InProcessLink()
    camera = await link.robot.media.open_camera(camera_name, W, H) if frames else None
    mic = await link.robot.media.open_microphone("microphone", RATE, channels) if chunks else None
    recorder = Recorder.create(path)
    pictures = [picture(n) for n in range(frames)]
    sounds = [tone(n, channels) for n in range(chunks)]
    async with recorder:
        media = MediaRecorder(
            recorder, link.client.media, camera_fps=camera_fps, audio=audio, track_wait_s=0.2
        )
        async with media:
            # The recorder subscribes in the background: wait until it has.
            for _ in range(200):
                if (camera is None or camera.watched or not camera_fps) and (
                    mic is None or mic.heard or not audio
                ):
                    break
                await asyncio.sleep(0.005)
            for n in range(max(frames, chunks)):
                if camera is not None and n < frames:
                    camera.push(pictures[n], W, H)
                if mic is not None and n < chunks:
                    await mic.push(sounds[n])
                await asyncio.sleep(period_s if n < frames else 0)
            await asyncio.sleep(0.01)  # the last deliveries
    return recorder, media, pictures, sounds


async def test_camera_frames_go_in_as_jpeg_compressed_images_at_most_the_rate(
    tmp_path: Path,
) -> None:
    path = tmp_path / "cam.mcap"
    loop = asyncio.get_running_loop()
    started = loop.time()
    recorder, media, pictures, _ = await record(path, frames=20, camera_fps=5, period_s=0.05)
    elapsed = loop.time() - started

    images = read(path)["/camera"]
    # 20 frames 50 ms apart offered at 5 fps: about every fourth, never more than 5 a second.
    assert 2 <= len(images) <= 5 * elapsed + 1
    assert media.frames == len(images) == recorder.counts["/camera"]
    times = [message.log_time for message, _ in images]
    assert times == sorted(times)
    for message, image in images:
        assert type(image).DESCRIPTOR.full_name == "foxglove.CompressedImage"
        assert image.format == "jpeg" and image.frame_id == "camera"
        stamp_ns = image.timestamp.seconds * 10**9 + image.timestamp.nanos
        assert stamp_ns == message.log_time == message.publish_time  # when it was received
        # The picture pushed, within JPEG's loss, and no other one.
        errors = [mean_error(image.data, p) for p in pictures]
        assert min(errors) < 4.0
        assert sorted(errors)[1] > 3 * min(errors)
    # Frames taken evenly: the ones recorded are pushed ones, in order, spread over the run.
    order = [
        min(range(20), key=lambda i: mean_error(image.data, pictures[i])) for _, image in images
    ]
    assert order == sorted(order) and len(set(order)) == len(order)
    assert order[0] == 0  # the first frame is taken

    found = summary(path)
    channel = next(c for c in found.channels.values() if c.topic == "/camera")
    assert found.schemas[channel.schema_id].name == "foxglove.CompressedImage"
    assert channel.metadata == {"track": "camera"}
    assert metadata(path)["media"] == {
        "camera": "camera",
        "camera_fps_limit": "5",
        "camera_frames": str(len(images)),
        "microphone": "none",
        "audio_s": "0.000",
    }


async def test_the_microphone_goes_in_as_raw_audio_every_sample_in_about_100_ms_messages(
    tmp_path: Path,
) -> None:
    path = tmp_path / "mic.mcap"
    recorder, media, _, sounds = await record(path, chunks=35, channels=2)
    blocks = read(path)["/microphone"]
    assert [len(audio.data) for _, audio in blocks] == [1600 * 2 * 2] * 3 + [800 * 2 * 2]
    for message, audio in blocks:
        assert type(audio).DESCRIPTOR.full_name == "foxglove.RawAudio"
        assert (audio.format, audio.sample_rate, audio.number_of_channels) == ("pcm-s16", RATE, 2)
        stamp_ns = audio.timestamp.seconds * 10**9 + audio.timestamp.nanos
        assert stamp_ns == message.publish_time <= message.log_time  # its start; when it was whole
    assert b"".join(audio.data for _, audio in blocks) == b"".join(sounds)  # nothing lost
    assert media.audio_s == pytest.approx(0.35)
    assert recorder.seconds["/microphone"] == pytest.approx(0.35)
    found = summary(path)
    channel = next(c for c in found.channels.values() if c.topic == "/microphone")
    assert channel.metadata == {"track": "microphone", "sample_rate": "16000", "channels": "2"}
    assert metadata(path)["media"]["microphone"] == "microphone"
    assert metadata(path)["media"]["audio_s"] == "0.350"


async def test_fps_0_and_no_audio_leave_the_camera_and_microphone_out(tmp_path: Path) -> None:
    path = tmp_path / "none.mcap"
    await record(path, frames=5, chunks=5, camera_fps=0, audio=False, period_s=0.01)
    assert {c.topic for c in summary(path).channels.values()} == {"telemetry", "events", "commands"}
    assert metadata(path)["media"] == {
        "camera": "off",
        "camera_fps_limit": "0",
        "camera_frames": "0",
        "microphone": "off",
        "audio_s": "0.000",
    }


async def test_a_robot_without_camera_or_microphone_is_recorded_without_them(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "bare.mcap"
    link = InProcessLink()
    recorder = Recorder.create(path)
    with caplog.at_level(logging.WARNING):
        async with recorder:
            async with MediaRecorder(recorder, link.client.media, track_wait_s=0.05):
                await asyncio.sleep(0.2)
            async with MediaRecorder(recorder, None):  # a link without media (UDP)
                pass
    assert recorder.failure is None
    notes = [r.getMessage() for r in caplog.records]
    assert notes == [
        "recording without the camera: the simulated robot published no camera within 0.05 s",
        "recording without the microphone: the simulated robot published no microphone "
        "within 0.05 s",
        "recording without the camera or microphone: this link carries none",
    ]
    assert {c.topic for c in summary(path).channels.values()} == {"telemetry", "events", "commands"}


async def test_a_camera_not_of_that_name_is_a_note_naming_the_cameras(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    link = InProcessLink()
    await link.robot.media.open_camera("front", W, H)
    recorder = Recorder.create(tmp_path / "named.mcap")
    with caplog.at_level(logging.WARNING):
        async with (
            recorder,
            MediaRecorder(
                recorder, link.client.media, camera="back", audio=False, track_wait_s=0.05
            ),
        ):
            await asyncio.sleep(0.1)
    assert [r.getMessage() for r in caplog.records] == [
        "recording without the camera: the robot has no camera named 'back'; its cameras: front"
    ]


async def test_encoding_runs_off_the_loop_and_a_newer_frame_replaces_one_waiting(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """While a JPEG encodes, the loop runs on; of the frames taken meanwhile the newest is kept."""
    release = threading.Event()
    threads: set[str] = set()

    def slow_encode(frame: VideoFrame, **kwargs: Any) -> bytes:
        threads.add(threading.current_thread().name)
        release.wait(10)
        return encode_frame(frame, **kwargs)

    monkeypatch.setattr(media_module, "encode_frame", slow_encode)
    link = InProcessLink()
    camera = await link.robot.media.open_camera("camera", W, H)
    recorder = Recorder.create(tmp_path / "slow.mcap")
    pictures = [picture(n) for n in range(4)]
    async with recorder:
        media = MediaRecorder(recorder, link.client.media, camera_fps=100, audio=False)
        async with media:
            while not camera.watched:
                await asyncio.sleep(0.005)
            for rgb in pictures:  # the first starts encoding; the next three are taken meanwhile
                camera.push(rgb, W, H)
                await asyncio.sleep(0.02)  # the loop turns: it is not held by the encoder
            release.set()
    assert threading.main_thread().name not in threads
    assert media.frames == 2 and media.frames_replaced == 2
    images = read(tmp_path / "slow.mcap")["/camera"]
    assert [mean_error(image.data, pictures[0]) < 4 for _, image in images] == [True, False]
    assert mean_error(images[1][1].data, pictures[3]) < 4  # the newest of those waiting


async def test_a_full_disk_stops_the_media_and_is_the_sessions_fault(tmp_path: Path) -> None:
    faults: list[Exception] = []
    link = InProcessLink()
    camera = await link.robot.media.open_camera("camera", W, H)
    recorder = Recorder.create(tmp_path / "full.mcap")
    recorder.on_failure = faults.append
    recorder.failure = RecordingFailed("recording to full.mcap failed: No space left on device")
    media = MediaRecorder(recorder, link.client.media, audio=False)
    async with media:
        while not camera.watched:
            await asyncio.sleep(0.005)
        camera.push(picture(0), W, H)
        await asyncio.sleep(0.2)
    assert faults == [recorder.failure] and media.frames == 0
    with pytest.raises(RecordingFailed):
        recorder.finish()


def test_a_recorded_jpeg_decodes_to_the_frame_it_was() -> None:
    frame = VideoFrame(W, H, picture(3), 1_700_000_000_123_456, "front", 9)
    back = decode_frame(encode_frame(frame), received_us=frame.received_us, sequence=1)
    assert (back.width, back.height, back.track) == (W, H, "front")
    assert (back.received_us, back.sequence) == (frame.received_us, 1)
    error = np.abs(back.array().astype(np.int16) - frame.array().astype(np.int16)).mean()
    assert error < 4.0
