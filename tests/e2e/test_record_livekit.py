"""Recording over a real livekit-server, and replaying the file: what the robot got is in it.

The robot is `asimov sim` with its own `--record` of the commands it decoded;
the client records with `--record FILE.mcap`. The file is read with the MCAP
project's reader and the maker's classes, then replayed to `tail --json`. The
robot's camera and microphone in a recording are read with the MCAP reader,
Foxglove's classes and Foxglove's own reader (tests/foxglove).
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
import test_cli_livekit
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from foxglove_reader import foxglove_node, read_with_foxglove
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.RawAudio_pb2 import RawAudio
from mcap.reader import make_reader
from PIL import Image
from test_cli_livekit import robot, run

from asimov_cli.media.stamp import read_stamp, unwrap_stamp
from asimov_cli.media.tone import dominant_frequency
from asimov_cli.recording.format import CAMERA_TOPIC, MICROPHONE_TOPIC
from asimov_cli.wire.codec import now_us

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room


def test_a_recorded_walk_holds_what_the_robot_received_and_replays(
    env: dict[str, str], tmp_path: Path
) -> None:
    received_file = tmp_path / "received.ndjson"
    path = tmp_path / "walk.mcap"
    with robot(env, "--identity", "robot-rec", "--record", str(received_file)):
        walk = run(env, "--record", str(path), "walk", "--vx", "0.2", "--duration", "1", "--json")
    assert walk.returncode == 0, walk.stderr
    received = [
        bytes.fromhex(json.loads(line)["payload_hex"])
        for line in received_file.read_text().splitlines()
    ]

    topics: dict[str, list[tuple[int, int, bytes]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()  # a complete file, with its index
        assert summary is not None and summary.statistics is not None
        about = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            topics.setdefault(channel.topic, []).append(
                (message.log_time, message.publish_time, message.data)
            )
    # Every command the robot decoded, byte for byte and in order, ending in a zero.
    assert [data for *_, data in topics["commands"]] == received
    assert maker.CloudCommand.FromString(received[-1]).velocity.vx == 0.0
    frames = [maker.EdgeTelemetry.FromString(data) for *_, data in topics["telemetry"]]
    assert len(frames) >= 8 and all(len(frame.joint_pos) == 25 for frame in frames)
    assert about["asimov"]["source"] == "livekit"
    assert about["asimov"]["robot_identity"] == "robot-rec"
    assert about["asimov"]["room"] == env["ASIMOV_ROOM"]
    assert "sim" not in about  # the client cannot know a remote robot's settings
    # No credential reaches the file.
    assert env["LIVEKIT_API_SECRET"].encode() not in path.read_bytes()

    replay = run(env, "--replay", str(path), "--replay-speed", "max", "tail", "telemetry", "--json")
    assert replay.returncode == 0, replay.stderr
    lines = [json.loads(line) for line in replay.stdout.splitlines()]
    assert [line["sequence"] for line in lines] == [frame.sequence for frame in frames]
    assert [line["received_us"] for line in lines] == [
        log // 1000 for log, *_ in topics["telemetry"]
    ]


def test_a_recording_over_livekit_holds_the_robots_camera_and_microphone(
    env: dict[str, str], tmp_path: Path
) -> None:
    """The camera as JPEG CompressedImage, the microphone as RawAudio, as Foxglove reads them."""
    path = tmp_path / "media.mcap"
    with robot(env, "--identity", "robot-cam"):
        started_us = now_us()
        done = run(env, "record", str(path), "--duration", "2.5", "--json")
        ended_us = now_us()
    assert done.returncode == 0, done.stderr

    images: list[CompressedImage] = []
    audio: list[RawAudio] = []
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages():
            if channel.topic == CAMERA_TOPIC:
                assert schema is not None and schema.name == "foxglove.CompressedImage"
                images.append(CompressedImage.FromString(message.data))
            elif channel.topic == MICROPHONE_TOPIC:
                assert schema is not None and schema.name == "foxglove.RawAudio"
                audio.append(RawAudio.FromString(message.data))
    # At most 5 frames a second (the default), from the first frame on: a second or more of them.
    assert 4 <= len(images) <= 13, len(images)
    stamps = []
    for image in images:
        assert image.format == "jpeg"
        picture = np.asarray(Image.open(io.BytesIO(image.data)).convert("RGB"))
        assert picture.shape == (240, 320, 3)
        stamp = read_stamp(picture)  # the simulator's send time survived VP8 and the JPEG
        assert stamp is not None
        stamps.append(unwrap_stamp(stamp, ended_us))
    assert stamps == sorted(stamps) and started_us <= stamps[0] and stamps[-1] <= ended_us
    gaps = np.diff(stamps) / 1e6
    assert gaps.min() >= 0.19  # thinned to 5 a second from the camera's 10
    # The microphone as LiveKit delivered it: 48 kHz mono, the simulator's 440 Hz tone.
    assert {(a.format, a.sample_rate, a.number_of_channels) for a in audio} == {
        ("pcm-s16", 48000, 1)
    }
    pcm = np.frombuffer(b"".join(a.data for a in audio), dtype="<i2")
    assert len(pcm) >= 48000
    assert dominant_frequency(pcm.reshape(-1, 1), 48000) == pytest.approx(440.0, abs=3.0)

    status, found, stderr = read_with_foxglove(foxglove_node(), path)
    assert status == 0, stderr
    assert found["decodeErrors"] == []
    for way in ("indexed", "stream"):
        schemas = {c["topic"]: c["schemaName"] for c in found[way]["channels"]}
        assert schemas[CAMERA_TOPIC] == "foxglove.CompressedImage"
        assert schemas[MICROPHONE_TOPIC] == "foxglove.RawAudio"
        assert found[way]["counts"][CAMERA_TOPIC] == len(images)
        shown = [m["media"] for m in found[way]["messages"] if m["topic"] == CAMERA_TOPIC]
        assert {(m["format"], m["width"], m["height"]) for m in shown} == {("jpeg", 320, 240)}
