"""`--record` with the simulator's camera and microphone, its two options, and their replay.

The simulator publishes a 320x240 test picture at 10 fps, with its send time
stamped in as a block code, and a 440 Hz tone (asimov_cli/sim/). A recording
is read back with the MCAP project's reader and the mcap-protobuf decoder;
its JPEGs are decoded with Pillow and the stamp read from the pixels.
"""

from __future__ import annotations

import asyncio
import io
import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import FAST, Run, ndjson
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from PIL import Image

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.media.stamp import read_stamp, unwrap_stamp
from asimov_cli.media.tone import dominant_frequency


def decoded(path: Path) -> dict[str, list[tuple[Any, Any]]]:
    """Topic -> [(MCAP message, decoded protobuf)], in log-time order."""
    found: dict[str, list[tuple[Any, Any]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, proto in reader.iter_decoded_messages(log_time_order=True):
            found.setdefault(channel.topic, []).append((message, proto))
    return found


def media_metadata(path: Path) -> dict[str, str]:
    with path.open("rb") as stream:
        return next(
            dict(m.metadata) for m in make_reader(stream).iter_metadata() if m.name == "media"
        )


def test_a_sim_recording_holds_its_camera_as_jpegs_and_its_microphone_as_raw_audio(
    run: Run, tmp_path: Path
) -> None:
    path = tmp_path / "sim.mcap"
    result = run("--sim", "--record", str(path), "tail", "telemetry", "--count", "30", "--json")
    assert result.exit_code == 0, result.stderr
    assert len(ndjson(result.stdout)) == 30
    found = decoded(path)
    telemetry = [message.log_time for message, _ in found["telemetry"]]
    span_s = (telemetry[-1] - telemetry[0]) / 1e9

    images = found["/camera"]
    assert 2 <= len(images) <= 5 * span_s + 2  # at most 5 a second, the default
    for message, image in images:
        assert image.format == "jpeg" and image.frame_id == "camera"
        with Image.open(io.BytesIO(image.data)) as jpeg:
            assert (jpeg.format, jpeg.size) == ("JPEG", (320, 240))
            pixels = np.asarray(jpeg.convert("RGB"))
        # The picture the simulator drew: its send-time stamp reads back, before it was received.
        stamp = read_stamp(pixels)
        assert stamp is not None
        received_us = message.log_time // 1000
        assert unwrap_stamp(stamp, received_us) <= received_us

    blocks = found["/microphone"]
    assert {(a.format, a.sample_rate, a.number_of_channels) for _, a in blocks} == {
        ("pcm-s16", 16000, 1)
    }
    samples = np.frombuffer(b"".join(a.data for _, a in blocks), dtype="<i2")
    assert len(samples) >= 16000 * 0.5
    assert dominant_frequency(samples, 16000) == pytest.approx(440, abs=5)
    about = media_metadata(path)
    assert about["camera"] == "camera" and about["microphone"] == "microphone"
    assert about["camera_frames"] == str(len(images))


def test_record_camera_fps_thins_the_camera_and_0_and_no_audio_leave_both_out(
    run: Run, tmp_path: Path
) -> None:
    two = tmp_path / "two.mcap"
    result = run(
        *FAST, "--record", str(two), "--record-camera-fps", "2", "tail", "telemetry",
        "--count", "100", "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    found = decoded(two)
    telemetry = [message.log_time for message, _ in found["telemetry"]]
    images = [message.log_time for message, _ in found["/camera"]]
    assert 1 <= len(images) <= 2 * (telemetry[-1] - telemetry[0]) / 1e9 + 2
    assert all(b - a >= 0.4e9 for a, b in itertools.pairwise(images))
    assert media_metadata(two)["camera_fps_limit"] == "2"

    none = tmp_path / "none.mcap"
    result = run(
        *FAST, "--record", str(none), "--record-camera-fps", "0", "--no-record-audio",
        "tail", "telemetry", "--count", "20",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert not {"/camera", "/microphone"} & set(decoded(none))
    with none.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    assert {c.topic for c in summary.channels.values()} == {"telemetry", "events", "commands"}
    assert media_metadata(none) | {"camera_frames": "0"} == {
        "camera": "off",
        "camera_fps_limit": "0",
        "camera_frames": "0",
        "microphone": "off",
        "audio_s": "0.000",
    }


def test_asimov_record_takes_the_media_options_and_counts_what_it_recorded(
    run: Run, tmp_path: Path
) -> None:
    path = tmp_path / "rec.mcap"
    result = run(
        *FAST, "record", str(path), "--duration", "1.5", "--record-camera-fps", "0", "--json"
    )
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["camera_frames"] == 0 and summary["audio_s"] > 0.5
    assert "/camera" not in decoded(path)

    quiet = tmp_path / "quiet.mcap"
    result = run(*FAST, "--record-camera-fps", "3", "record", str(quiet), "--duration", "1.5",
                 "--no-record-audio", "--json")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["camera_frames"] >= 1 and summary["audio_s"] == 0
    assert media_metadata(quiet)["camera_fps_limit"] == "3"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--record-camera-fps", "2", "tail", "telemetry"), "--record-camera-fps only applies"),
        (("--no-record-audio", "tail", "telemetry"), "--no-record-audio only applies with"),
        (("--record", "{}", "--record-camera-fps", "-1", "tail", "telemetry"), "must be 0 to 120"),
        (("--record", "{}", "--record-camera-fps", "nan", "tail", "telemetry"), "must be 0 to"),
        (("record", "{}", "--record-camera-fps", "-2"), "--record-camera-fps must be 0 to 120"),
    ],
)
def test_media_options_without_a_recording_or_out_of_range_are_usage_errors(
    run: Run, tmp_path: Path, args: tuple[str, ...], message: str
) -> None:
    path = tmp_path / "x.mcap"
    result = run("--sim", *(a.format(path) for a in args))
    assert result.exit_code == 2, result.stderr
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not path.exists()


def test_a_replay_of_a_sim_recording_plays_its_telemetry_as_before(
    run: Run, tmp_path: Path
) -> None:
    path = tmp_path / "sim.mcap"
    result = run(*FAST, "--record", str(path), "tail", "telemetry", "--count", "40", "--json")
    assert result.exit_code == 0, result.stderr
    again = run("--replay", str(path), "--replay-speed", "max", "tail", "telemetry", "--json")
    assert again.exit_code == 0, again.stderr
    assert ndjson(again.stdout) == ndjson(result.stdout)


async def _replay_media(path: Path) -> tuple[list[VideoFrame], list[AudioChunk]]:
    """A replay of `path` through open_session, its camera and microphone read to the end."""
    from asimov_cli.commands.connection import open_session
    from asimov_cli.config import ConnectionOptions

    frames: list[VideoFrame] = []
    chunks: list[AudioChunk] = []
    async with open_session(ConnectionOptions(replay=str(path), replay_speed=4.0)) as session:
        media = session.transport.media
        assert media is not None and media.cameras() == ["camera"]
        await media.watch_camera(frames.append)
        await media.listen(chunks.append)
        async for _frame in session.telemetry():
            pass  # to the end of the recording
        await asyncio.sleep(0.05)  # the last deliveries
    return frames, chunks


def test_a_replay_plays_the_recorded_frames_and_audio_to_its_media_readers(
    run: Run, tmp_path: Path
) -> None:
    """Through `--replay`'s session, as `photo` and the dashboard's panel read it."""
    path = tmp_path / "sim.mcap"
    result = run("--sim", "--record", str(path), "tail", "telemetry", "--count", "20")
    assert result.exit_code == 0, result.stderr
    recorded = decoded(path)
    frames, chunks = asyncio.run(_replay_media(path))
    # Every frame and block, in order, with the times they were received at when recorded.
    assert [f.received_us for f in frames] == [m.log_time // 1000 for m, _ in recorded["/camera"]]
    assert [f.sequence for f in frames] == list(range(1, len(frames) + 1))
    for frame in frames:
        assert (frame.width, frame.height, frame.track) == (320, 240, "camera")
        stamp = read_stamp(frame.array())
        assert stamp is not None and unwrap_stamp(stamp, frame.received_us) <= frame.received_us
    assert b"".join(c.pcm for c in chunks) == b"".join(a.data for _, a in recorded["/microphone"])
    assert {(c.sample_rate, c.channels, c.track) for c in chunks} == {(16000, 1, "microphone")}
