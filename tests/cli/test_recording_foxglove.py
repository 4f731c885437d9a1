"""asimov's recordings open with Foxglove's MCAP reader (@mcap/core) and decode with protobufjs.

`tests/foxglove/read_recording.mjs` opens a recording with McapIndexedReader (how
Foxglove opens a local file: footer, summary and indexes), reads it again with
McapStreamReader, and decodes every message with protobufjs from the schema's
FileDescriptorSet. These tests record with the real CLI (an SDK-protocol file: with
the Recorder) and hold what Node found against the Python `mcap` reader and the
maker's own classes (`asimov_protocol.v1.edge_cloud_pb2`, `asimov_state_pb2`,
`asimov_command_pb2`).

Needs `node` and `npm ci --prefix tests/foxglove` (scripts/test does both). Without
them the tests skip, except under CI=true, where they fail.
"""

from __future__ import annotations

import asyncio
import base64
import io
import struct
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from cli_helpers import FAST, Run, spawn
from foxglove_reader import Found, foxglove_node, read_with_foxglove
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.RawAudio_pb2 import RawAudio
from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message
from mcap.reader import make_reader
from PIL import Image

from asimov_cli.recording.format import (
    CAMERA_TOPIC,
    COMMANDS_TOPIC,
    EVENTS_TOPIC,
    MEDIA_SCHEMA_NAMES,
    MICROPHONE_TOPIC,
    SCHEMA_NAMES,
    TELEMETRY_TOPIC,
)
from asimov_cli.recording.reader import RecordingReader

MAKER_TYPES: dict[str, type[Message]] = {
    TELEMETRY_TOPIC: maker.EdgeTelemetry,
    EVENTS_TOPIC: maker.EdgeEvent,
    COMMANDS_TOPIC: maker.CloudCommand,
    CAMERA_TOPIC: CompressedImage,  # Foxglove's own classes for the camera and microphone
    MICROPHONE_TOPIC: RawAudio,
}
JOINTS = 25
MAGIC = b"\x89MCAP0\r\n"
CHUNK_OPCODE = 0x06
INDEXED_REFUSED = 3  # read_recording.mjs's exit status when McapIndexedReader refuses the file


@pytest.fixture
def node() -> str:
    """The `node` binary, with the packages installed; skip (fail under CI=true) without them."""
    return foxglove_node()


def _float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def _as_protobufjs(message: Message) -> dict[str, Any]:
    """`message` as protobufjs's toObject({defaults, longs: String, enums: String}) makes it.

    Field names as in the .proto; 64-bit integers as decimal strings; enums by
    name; bytes as base64; an unset sub-message null; of a oneof only the member
    that is set.
    """
    out: dict[str, Any] = {}
    for field in message.DESCRIPTOR.fields:
        oneof = field.containing_oneof
        if oneof is not None and message.WhichOneof(oneof.name) != field.name:
            continue
        value = getattr(message, field.name)
        if field.is_repeated:
            out[field.name] = [_scalar(field, item) for item in value]
        elif field.type == FieldDescriptor.TYPE_MESSAGE:
            out[field.name] = _as_protobufjs(value) if message.HasField(field.name) else None
        else:
            out[field.name] = _scalar(field, value)
    return out


def _scalar(field: FieldDescriptor, value: Any) -> Any:
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        return _as_protobufjs(value)
    if field.type == FieldDescriptor.TYPE_ENUM:
        return field.enum_type.values_by_number[value].name
    if field.type in (
        FieldDescriptor.TYPE_UINT64,
        FieldDescriptor.TYPE_INT64,
        FieldDescriptor.TYPE_SINT64,
        FieldDescriptor.TYPE_FIXED64,
        FieldDescriptor.TYPE_SFIXED64,
    ):
        return str(value)
    if field.type == FieldDescriptor.TYPE_FLOAT:
        return _float32(value)
    if field.type == FieldDescriptor.TYPE_BYTES:
        return base64.b64encode(value).decode()
    return value


def _python_messages(path: Path) -> dict[tuple[str, int], tuple[int, int, bytes]]:
    """(topic, MCAP sequence) -> (log time, publish time, payload), by the Python `mcap` reader."""
    with path.open("rb") as stream:
        return {
            (channel.topic, message.sequence): (
                message.log_time,
                message.publish_time,
                message.data,
            )
            for _, channel, message in make_reader(stream).iter_messages()
        }


def _by_key(messages: list[Found]) -> dict[tuple[str, int], Found]:
    keyed = {(m["topic"], m["sequence"]): m for m in messages}
    assert len(keyed) == len(messages), "two messages with one topic and sequence"
    return keyed


def _assert_decoded_like_maker(found: Found, payload: bytes) -> None:
    """protobufjs's decoding of one message equals the maker's Python classes', field by field."""
    topic, decoded = found["topic"], found["message"]
    expected: Any = MAKER_TYPES[topic].FromString(payload)
    assert "error" not in found, found["error"]
    if topic in MEDIA_SCHEMA_NAMES:
        assert decoded == _as_protobufjs(expected)
        return
    assert decoded["sequence"] == expected.sequence
    assert decoded["timestamp_us"] == str(expected.timestamp_us)
    if topic == TELEMETRY_TOPIC:
        assert isinstance(expected, maker.EdgeTelemetry)
        assert decoded["fw_mode"] == maker.FirmwareMode.Name(expected.fw_mode)
        assert len(decoded["joint_pos"]) == JOINTS == len(expected.joint_pos)
        assert decoded["joint_pos"] == [_float32(x) for x in expected.joint_pos]
    elif topic == COMMANDS_TOPIC:
        assert isinstance(expected, maker.CloudCommand)
        assert expected.WhichOneof("command") == "velocity"
        assert decoded["velocity"]["vx"] == _float32(expected.velocity.vx)
    # And every other field the same way.
    assert decoded == _as_protobufjs(expected)


def test_a_walk_recording_opens_in_foxglove_and_decodes_as_the_makers_classes(
    run: Run, node: str, tmp_path: Path
) -> None:
    path = tmp_path / "walk.mcap"
    media_off = ("--record-camera-fps", "0", "--no-record-audio")  # telemetry alone here
    result = run(*FAST, "--record", str(path), *media_off, "walk", "--vx", "0.2", "--duration", "1")
    assert result.exit_code == 0, result.stderr

    status, found, stderr = read_with_foxglove(node, path)
    assert status == 0, stderr
    indexed, stream = found["indexed"], found["stream"]

    # McapIndexedReader opened it (footer, summary, chunk indexes) as Foxglove opens a local file.
    assert indexed["ok"], indexed.get("error")
    assert indexed["header"]["library"].startswith("asimov-cli ")
    assert indexed["header"]["profile"] == ""
    assert indexed["chunkIndexes"], "no chunk index: Foxglove could not seek"
    assert {c["compression"] for c in indexed["chunkIndexes"]} == {"zstd"}
    for reader in (indexed, stream):
        channels = {c["topic"]: c for c in reader["channels"]}
        assert set(channels) == set(SCHEMA_NAMES)
        for topic, channel in channels.items():
            assert channel["messageEncoding"] == "protobuf"
            assert channel["schemaEncoding"] == "protobuf"
            assert channel["schemaName"] == SCHEMA_NAMES[topic]
        assert {m["name"] for m in reader["metadata"]} == {"asimov", "sim", "media"}
        asimov = next(m["metadata"] for m in reader["metadata"] if m["name"] == "asimov")
        assert asimov["source"] == "sim" and asimov["protocol"] == "cloud"
    assert stream["complete"] and stream["error"] is None and stream["bytesRemaining"] == 0
    assert found["decodeErrors"] == []

    # The same messages as the Python `mcap` reader finds, with the same times.
    python = _python_messages(path)
    counts = Counter(topic for topic, _ in python)
    assert counts[TELEMETRY_TOPIC] >= 10 and counts[COMMANDS_TOPIC] >= 2
    assert indexed["counts"] == stream["counts"] == dict(counts)
    assert indexed["statistics"]["channelMessageCounts"] == {t: str(n) for t, n in counts.items()}
    for reader in (indexed, stream):
        keyed = _by_key(reader["messages"])
        assert set(keyed) == set(python)
        for key, (log_time, publish_time, payload) in python.items():
            assert keyed[key]["logTime"] == str(log_time)
            assert keyed[key]["publishTime"] == str(publish_time)
            _assert_decoded_like_maker(keyed[key], payload)
            # Publish time is the message's own timestamp_us.
            assert keyed[key]["publishTime"] == keyed[key]["message"]["timestamp_us"] + "000"

    # The indexed reader gives log-time order, as Foxglove plays it.
    log_times = [int(m["logTime"]) for m in indexed["messages"]]
    assert log_times == sorted(log_times)

    # The walk ended with a zero velocity, the last command recorded.
    commands = sorted(
        (m for m in indexed["messages"] if m["topic"] == COMMANDS_TOPIC),
        key=lambda m: m["sequence"],
    )
    assert commands[0]["message"]["velocity"]["vx"] == _float32(0.2)
    assert commands[-1]["message"]["velocity"] == {"vx": 0, "vy": 0, "vyaw": 0}


def test_an_sdk_recording_opens_in_foxglove_and_decodes_as_the_makers_classes(
    node: str, tmp_path: Path
) -> None:
    """RobotState and RobotCommand, whose schemas import nanopb.proto and descriptor.proto."""
    from asimov_protocol.v1 import asimov_command_pb2, asimov_state_pb2

    from asimov_cli.recording.format import SDK_SCHEMA_NAMES, STATE_TOPIC
    from asimov_cli.recording.writer import Recorder
    from asimov_cli.wire import codec, robot_io
    from asimov_cli.wire.protocols import WireProtocol

    t0 = 1_700_000_000_000_000
    path = tmp_path / "sdk.mcap"
    recorder = Recorder.create(path, protocol=WireProtocol.SDK)
    for i in range(1, 6):
        state = asimov_state_pb2.RobotState(
            timestamp_us=t0 + i * 100_000,
            sequence=i,
            current_mode=1,
            joint_pos=[0.1 * i] * JOINTS,
            base_quat=[1.0, 0.0, 0.0, 0.0],
            protocol_version=1,
            firmware_epoch_id=7,
        )
        state.battery.soc_percent = 80.5
        state.can_health.add(frames_sent=10 * i, errors=1)
        state.active_alerts.add(id=27, severity=1)
        recorder.on_telemetry(state.SerializeToString(), t0 + i * 100_000 + 5, state)
    encoder = robot_io.RobotCommandEncoder(lambda: t0 + 333)
    for body in (codec.velocity(vx=0.2), codec.mode("STAND")):
        command = encoder.command(body, 7)
        recorder.on_command(command.SerializeToString(), t0 + 400, command)
    recorder.add_metadata("asimov", {"source": "sim", "protocol": "sdk"})
    recorder.finish()

    status, found, stderr = read_with_foxglove(node, path)
    assert status == 0, stderr
    assert found["decodeErrors"] == []
    for reader in (found["indexed"], found["stream"]):
        assert {c["topic"]: c["schemaName"] for c in reader["channels"]} == SDK_SCHEMA_NAMES
        assert reader["metadata"] == [
            {"name": "asimov", "metadata": {"source": "sim", "protocol": "sdk"}}
        ]
    makers: dict[str, type[Message]] = {
        STATE_TOPIC: asimov_state_pb2.RobotState,
        COMMANDS_TOPIC: asimov_command_pb2.RobotCommand,
    }
    python = _python_messages(path)
    assert Counter(topic for topic, _ in python) == {STATE_TOPIC: 5, COMMANDS_TOPIC: 2}
    for reader in (found["indexed"], found["stream"]):
        keyed = _by_key(reader["messages"])
        assert set(keyed) == set(python)
        for key, (_log, publish_time, payload) in python.items():
            decoded = keyed[key]["message"]
            assert decoded == _as_protobufjs(makers[key[0]].FromString(payload))
            assert keyed[key]["publishTime"] == str(publish_time) == decoded["timestamp_us"] + "000"
    first = _by_key(found["indexed"]["messages"])[(STATE_TOPIC, 1)]["message"]
    assert first["current_mode"] == "CONTROL_MODE_STAND" and first["battery"]["soc_percent"] == 80.5


W, H, RATE = 320, 240, 16_000


def _picture(n: int) -> bytes:
    """A 320x240 test picture that differs with `n`."""
    y, x = np.mgrid[0:H, 0:W]
    rgb = np.stack([x * 255 // W, y * 255 // H, np.full_like(x, (n * 50) % 256)], axis=-1)
    rgb[(n * 20) % H : (n * 20) % H + 30, :, :] = 240
    return rgb.astype(np.uint8).tobytes()


async def _record_media(path: Path, frames: int, chunks: int) -> tuple[list[bytes], bytes]:
    """A recording of pushed camera frames (every 50 ms) and 20 ms audio chunks, and no robot.

    The camera and microphone are the in-process link's, pushed here; the
    recorder subscribes to them as `--record` does (asimov_cli/recording/media.py).
    """
    from asimov_cli.recording.media import MediaRecorder
    from asimov_cli.recording.writer import Recorder
    from asimov_cli.transports.inprocess import InProcessLink

    link = InProcessLink()
    camera = await link.robot.media.open_camera("front", W, H)
    mic = await link.robot.media.open_microphone("microphone", RATE, 1)
    pictures = [_picture(n) for n in range(frames)]
    sound = (np.arange(320 * chunks) % 2000 - 1000).astype("<i2").tobytes()
    recorder = Recorder.create(path, protocol=None)  # no robot: media channels alone
    recorder.add_metadata("asimov", {"source": "test"})
    async with recorder, MediaRecorder(recorder, link.client.media, camera_fps=10):
        while not (camera.watched and mic.heard):
            await asyncio.sleep(0.005)
        for n in range(max(frames, chunks)):
            if n < frames:
                camera.push(pictures[n], W, H)
            if n < chunks:
                await mic.push(sound[n * 640 : (n + 1) * 640])
            await asyncio.sleep(0.05)
    return pictures, sound


def _matches(jpeg: bytes, pictures: list[bytes]) -> int:
    """Which of `pictures` the JPEG is (Pillow decodes it), within JPEG's loss."""
    with Image.open(io.BytesIO(jpeg)) as image:
        got = np.asarray(image.convert("RGB"), dtype=np.int16)
    errors = [
        float(np.abs(got - np.frombuffer(p, np.uint8).reshape(H, W, 3)).mean()) for p in pictures
    ]
    best = min(range(len(pictures)), key=errors.__getitem__)
    assert errors[best] < 4.0, errors
    return best


async def test_the_camera_and_microphone_open_in_foxglove_as_its_own_image_and_audio(
    node: str, tmp_path: Path
) -> None:
    path = tmp_path / "media.mcap"
    pictures, sound = await _record_media(path, frames=8, chunks=12)

    status, found, stderr = read_with_foxglove(node, path)
    assert status == 0, stderr
    assert found["decodeErrors"] == []
    python = _python_messages(path)
    counts = Counter(topic for topic, _ in python)
    assert counts[CAMERA_TOPIC] >= 2 and counts[MICROPHONE_TOPIC] >= 2
    for reader in (found["indexed"], found["stream"]):
        channels = {c["topic"]: c for c in reader["channels"]}
        assert {t: c["schemaName"] for t, c in channels.items()} == MEDIA_SCHEMA_NAMES
        assert channels[CAMERA_TOPIC]["metadata"] == {"track": "front"}
        assert channels[MICROPHONE_TOPIC]["metadata"] == {
            "track": "microphone",
            "sample_rate": "16000",
            "channels": "1",
        }
        assert reader["counts"] == dict(counts)
        keyed = _by_key(reader["messages"])
        assert set(keyed) == set(python)
        for key, (log_time, publish_time, payload) in python.items():
            message = keyed[key]
            assert (message["logTime"], message["publishTime"]) == (
                str(log_time),
                str(publish_time),
            )
            _assert_decoded_like_maker(message, payload)  # as Foxglove's own Python classes
        # The camera: JPEGs of the frames pushed, 320x240 by their own SOF marker, in order.
        images = sorted((k[1], m) for k, m in keyed.items() if k[0] == CAMERA_TOPIC)
        for _, image in images:
            assert image["media"] == {
                "format": "jpeg",
                "frameId": "front",
                "bytes": image["media"]["bytes"],
                "width": W,
                "height": H,
            }
            stamp = image["message"]["timestamp"]
            assert f"{int(stamp['seconds']) * 10**9 + stamp['nanos']}" == image["logTime"]
        shown = [_matches(base64.b64decode(m["message"]["data"]), pictures) for _, m in images]
        assert shown == sorted(shown) and len(set(shown)) == len(shown)
        # The microphone: every sample pushed, in order, at its rate and channel count.
        blocks = sorted((k[1], m) for k, m in keyed.items() if k[0] == MICROPHONE_TOPIC)
        for _, block in blocks:
            assert block["media"]["format"] == "pcm-s16"
            assert (block["media"]["sampleRate"], block["media"]["channels"]) == (RATE, 1)
        assert sum(b["media"]["samplesPerChannel"] for _, b in blocks) == len(sound) // 2
        assert b"".join(base64.b64decode(b["message"]["data"]) for _, b in blocks) == sound
    media_record = next(m for m in found["indexed"]["metadata"] if m["name"] == "media")
    assert media_record["metadata"]["camera"] == "front"
    assert media_record["metadata"]["camera_frames"] == str(counts[CAMERA_TOPIC])


def _chunk_records(data: bytes) -> list[tuple[int, int]]:
    """Offset and length (opcode and length prefix included) of each whole Chunk record."""
    offset, chunks = len(MAGIC), []
    while offset + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, offset)
        if offset + 9 + length > len(data):
            break
        if opcode == CHUNK_OPCODE:
            chunks.append((offset, 9 + length))
        offset += 9 + length
    return chunks


def _record_then_kill(path: Path, chunks: int) -> None:
    """`asimov --sim record PATH`, killed (SIGKILL) once `chunks` chunks are on disk."""
    with spawn([*FAST, "record", str(path), "--duration", "60"]) as child:
        try:
            deadline = time.monotonic() + 30
            while not (path.exists() and len(_chunk_records(path.read_bytes())) >= chunks):
                assert child.poll() is None, child.communicate()[1].decode()
                assert time.monotonic() < deadline, "the recording wrote no chunks in 30 s"
                time.sleep(0.1)
        finally:
            child.kill()
            child.communicate(timeout=30)
    assert child.returncode == -9


def test_a_killed_recording_is_refused_by_the_indexed_reader_and_streams_to_its_last_chunk(
    node: str, tmp_path: Path
) -> None:
    path = tmp_path / "killed.mcap"
    _record_then_kill(path, chunks=2)

    status, found, stderr = read_with_foxglove(node, path)
    indexed, stream = found["indexed"], found["stream"]
    # No footer, no summary: what Foxglove says when such a file is opened.
    assert status == INDEXED_REFUSED
    assert not indexed["ok"]
    assert "Expected MCAP magic" in indexed["error"]
    assert "McapIndexedReader refused" in stderr
    # The stream reader reads every chunk, without an error, and knows the file is not done.
    assert not stream["complete"]
    assert stream["error"] is None
    assert stream["bytesRemaining"] == 0  # the kill left whole chunks only
    assert stream["recordTypes"].get("Footer") is None
    assert found["decodeErrors"] == []
    with RecordingReader(path) as reader:
        python = list(reader.messages())
        assert not reader.complete
    assert len(python) > 0
    assert [(m["topic"], m["logTime"], m["publishTime"]) for m in stream["messages"]] == [
        (m.topic, str(m.log_time_ns), str(m.publish_time_ns)) for m in python
    ]
    for found_message, recorded in zip(stream["messages"], python, strict=True):
        _assert_decoded_like_maker(found_message, recorded.data)

    # Cut inside the last chunk too: the stream reader stops at the chunk before it.
    data = path.read_bytes()
    start, length = _chunk_records(data)[-1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: start + length // 2])
    status, cut_found, _ = read_with_foxglove(node, cut)
    assert status == INDEXED_REFUSED and not cut_found["indexed"]["ok"]
    cut_stream = cut_found["stream"]
    assert not cut_stream["complete"] and cut_stream["error"] is None
    assert cut_stream["bytesRemaining"] > 0
    kept = cut_stream["messages"]
    assert 0 < len(kept) < len(stream["messages"])
    assert kept == stream["messages"][: len(kept)]
