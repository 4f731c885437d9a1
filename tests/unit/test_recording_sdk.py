"""Recording a robot on the SDK protocol: RobotState on `state`, RobotCommand on `commands`.

Files are read back with the MCAP project's reader and `mcap_protobuf`'s
decoder (as Foxglove's readers do, from the schema in the file) and with the
maker's classes (`asimov_protocol.v1.asimov_state_pb2` / `asimov_command_pb2`).
"""

from __future__ import annotations

import asyncio
import os
from pathlib import Path
from typing import Any

import pytest
import strategies
from asimov_protocol.v1 import asimov_command_pb2 as maker_command
from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from asimov_protocol.v1 import edge_cloud_pb2 as maker_cloud
from hypothesis import HealthCheck, given, settings
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from recordings import CLOUD_CHANNELS, EPOCH, T0_US, robot_state, write_mcap

from asimov_cli.commands.connection import _describe_recording
from asimov_cli.recording.format import SDK_SCHEMA_NAMES
from asimov_cli.recording.reader import RecordingReader, read_protocol
from asimov_cli.recording.writer import Recorder
from asimov_cli.session.errors import BadRecording
from asimov_cli.session.session import RobotSession
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec
from asimov_cli.wire.protocols import WireProtocol

MessageRow = tuple[str, str, int, int, bytes, Any]


def mcap_messages(path: Path) -> list[MessageRow]:
    """(topic, schema name, log time, publish time, data, decoded), by the MCAP project."""
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        return [
            (channel.topic, schema.name, m.log_time, m.publish_time, m.data, decoded)
            for schema, channel, m, decoded in reader.iter_decoded_messages(log_time_order=False)
        ]


def file_summary(path: Path) -> tuple[dict[str, str], dict[str, dict[str, str]]]:
    """The file's channels (topic -> schema name) and metadata, from its summary."""
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        channels = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        return channels, {m.name: dict(m.metadata) for m in reader.iter_metadata()}


async def until(condition: Any) -> None:
    async with asyncio.timeout(5):
        while not condition():
            await asyncio.sleep(0)


async def test_an_sdk_session_records_its_state_frames_and_commands_byte_for_byte(
    tmp_path: Path,
) -> None:
    """As `--record` does it: the protocol is told once the session opened, frames before it
    are kept, and the file holds the robot's bytes and ours, with the maker's schemas."""
    path = tmp_path / "sdk.mcap"
    link = InProcessLink(WireProtocol.SDK)
    received: list[bytes] = []

    def robot_got(payload: bytes, received_us: int, *, lossy: bool = False) -> None:
        received.append(payload)

    await link.robot.open(robot_got)
    frames = [robot_state(i, T0_US + i * 100_000).SerializeToString() for i in range(1, 6)]
    recorder = Recorder.create(path, protocol=None)
    async with recorder, RobotSession(link.client, taps=[recorder]) as session:
        for payload in frames[:2]:  # before the recorder knows the protocol
            link.robot.push_telemetry(payload)
        await until(lambda: session.latest is not None and session.latest.sequence == 2)
        assert recorder.counts.total() == 0 and recorder.protocol is None
        _describe_recording(recorder, link.client, None)
        assert recorder.counts["state"] == 2
        for payload in frames[2:]:
            link.robot.push_telemetry(payload)
        await until(lambda: session.latest is not None and session.latest.sequence == 5)
        await session.send(codec.velocity(vx=0.2))
        await session.send(codec.mode("STAND"))
        await until(lambda: len(received) == 2)
    assert recorder.frames == 5

    channels, metadata = file_summary(path)
    assert channels == SDK_SCHEMA_NAMES  # no `telemetry`, no `events`
    assert metadata["asimov"]["protocol"] == "sdk" and metadata["asimov"]["source"] == "sim"

    rows = mcap_messages(path)
    states = [row for row in rows if row[0] == "state"]
    commands = [row for row in rows if row[0] == "commands"]
    assert [data for *_, data, _decoded in states] == frames  # in order, the first two too
    assert [data for *_, data, _decoded in commands] == received  # what crossed the link
    for _topic, schema, _log, publish, data, decoded in states:
        expected = maker_state.RobotState.FromString(data)
        assert schema == "asimov.io.RobotState"
        assert publish == expected.timestamp_us * 1000
        # The schema in the file alone decodes it, to what the maker's class reads.
        assert strategies.values_of(decoded) == strategies.values_of(expected)
        assert decoded.battery.soc_percent == pytest.approx(87.0)
        assert decoded.firmware_epoch_id == EPOCH
    velocity, stand = (maker_command.RobotCommand.FromString(data) for *_, data, _ in commands)
    assert velocity.mode == maker_common.CONTROL_MODE_MOVE
    assert velocity.command_control == maker_common.COMMAND_CONTROL_POLICY
    assert velocity.policy.vx == pytest.approx(0.2)
    assert (
        stand.mode == maker_common.CONTROL_MODE_STAND and stand.WhichOneof("command_data") is None
    )
    for command in (velocity, stand):
        assert command.protocol_version == 1 and command.firmware_epoch_id == EPOCH
    for _topic, schema, _log, publish, data, decoded in commands:
        assert schema == "asimov.io.RobotCommand"
        assert publish == maker_command.RobotCommand.FromString(data).timestamp_us * 1000
        assert strategies.values_of(decoded) == strategies.values_of(
            maker_command.RobotCommand.FromString(data)
        )

    assert read_protocol(path) is WireProtocol.SDK
    with RecordingReader(path) as reader:
        assert [m.topic for m in reader.messages()] == ["state"] * 5 + ["commands"] * 2
        assert reader.protocol is WireProtocol.SDK and reader.complete


@settings(
    max_examples=40,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(state=strategies.messages(maker_state.RobotState))
def test_any_robot_state_is_kept_byte_for_byte_with_its_own_time(
    tmp_path: Path, state: maker_state.RobotState
) -> None:
    path = tmp_path / f"h{os.getpid()}-{id(state)}.mcap"
    recorder = Recorder.create(path, protocol=WireProtocol.SDK)
    payload = state.SerializeToString()
    # The message given is not what is recorded: the payload is, read by the protocol.
    recorder.on_telemetry(payload, T0_US, object())
    recorder.finish()
    [(topic, _schema, log, publish, data, decoded)] = mcap_messages(path)
    assert topic == "state" and data == payload
    stamp_ns = state.timestamp_us * 1000
    assert publish == (stamp_ns if 0 < stamp_ns < 2**64 else log)
    assert strategies.values_of(decoded) == strategies.values_of(state)
    path.unlink()


def test_an_sdk_recording_has_no_events_and_keeps_one_protocol(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    recorder = Recorder.create(path, protocol=WireProtocol.SDK)
    event = maker_cloud.EdgeEvent(sequence=1)
    recorder.on_event(event.SerializeToString(), T0_US, event)  # the protocol has none
    recorder.set_protocol(WireProtocol.SDK)  # told again, the same: nothing changes
    with pytest.raises(ValueError, match="this recording is sdk, not cloud"):
        recorder.set_protocol(WireProtocol.CLOUD)
    recorder.on_telemetry(robot_state(1).SerializeToString(), T0_US, None)
    recorder.finish()
    assert [row[0] for row in mcap_messages(path)] == ["state"]
    assert recorder.counts == {"state": 1}


def test_a_recorder_never_told_its_protocol_leaves_no_file_when_discarded(
    tmp_path: Path,
) -> None:
    """A session that never opened: what the recorder held is not a recording."""
    path = tmp_path / "never.mcap"
    recorder = Recorder.create(path, protocol=None)
    recorder.on_telemetry(robot_state(1).SerializeToString(), T0_US, None)
    assert recorder.frames == 0
    recorder.discard()
    assert not path.exists()


def test_a_cloud_recording_is_unchanged_and_says_so_in_its_metadata(tmp_path: Path) -> None:
    path = tmp_path / "cloud.mcap"
    recorder = Recorder.create(path, protocol=None)
    _describe_recording(recorder, InProcessLink().client, None)
    frame = maker_cloud.EdgeTelemetry(timestamp_us=T0_US, sequence=3)
    recorder.on_telemetry(frame.SerializeToString(), T0_US + 5, frame)
    recorder.finish()
    channels, metadata = file_summary(path)
    assert channels == dict(CLOUD_CHANNELS)
    assert metadata["asimov"]["protocol"] == "cloud"
    assert read_protocol(path) is WireProtocol.CLOUD


def test_a_file_from_before_the_sdk_protocol_reads_as_cloud(tmp_path: Path) -> None:
    path = tmp_path / "old.mcap"
    frame = maker_cloud.EdgeTelemetry(timestamp_us=T0_US, sequence=3).SerializeToString()
    write_mcap(
        path,
        [[("telemetry", "menlo.edge.EdgeTelemetry", frame)]],
        metadata={"source": "sim", "robot_identity": "sim"},  # no `protocol` key
    )
    assert read_protocol(path) is WireProtocol.CLOUD
    with RecordingReader(path) as reader:
        assert [m.data for m in reader.messages()] == [frame]
        assert reader.protocol is WireProtocol.CLOUD


STATE = ("state", "asimov.io.RobotState", robot_state(1).SerializeToString())
TELEMETRY = (
    "telemetry",
    "menlo.edge.EdgeTelemetry",
    maker_cloud.EdgeTelemetry().SerializeToString(),
)
CLOUD_COMMAND = (
    "commands",
    "menlo.edge.CloudCommand",
    maker_cloud.CloudCommand().SerializeToString(),
)
SDK_COMMAND = (
    "commands",
    "asimov.io.RobotCommand",
    maker_command.RobotCommand(sequence=1, protocol_version=1).SerializeToString(),
)


@pytest.mark.parametrize(
    ("messages", "metadata", "refusal"),
    [
        pytest.param(
            [TELEMETRY, STATE],
            None,
            r"mixes the cloud protocol's `telemetry` and the SDK protocol's `state`: "
            r"asimov replays one protocol per recording",
            id="telemetry-and-state",
        ),
        pytest.param(
            [CLOUD_COMMAND, SDK_COMMAND],
            None,
            r"mixes the cloud protocol's `commands` and the SDK protocol's `commands`",
            id="both-kinds-of-commands",
        ),
        pytest.param(
            [TELEMETRY],
            {"protocol": "sdk"},
            r"says it holds the sdk protocol but has the cloud protocol's `telemetry`",
            id="metadata-against-channels",
        ),
        pytest.param(
            [STATE],
            {"protocol": "sdk2"},
            r"names protocol 'sdk2', which asimov does not know",
            id="unknown-protocol",
        ),
    ],
)
def test_a_file_that_mixes_the_protocols_is_refused_with_a_clear_line(
    tmp_path: Path,
    messages: list[tuple[str, str, bytes]],
    metadata: dict[str, str] | None,
    refusal: str,
) -> None:
    path = tmp_path / "mixed.mcap"
    write_mcap(path, [messages], metadata=metadata)
    with pytest.raises(BadRecording, match=refusal) as refused:
        read_protocol(path)
    assert str(refused.value).startswith(str(path)) and refused.value.exit_code == 2
    with RecordingReader(path) as reader, pytest.raises(BadRecording, match=refusal):
        list(reader.messages())
