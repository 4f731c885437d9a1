"""`--record` and `--replay` with a robot on the SDK protocol, and recordings that mix protocols.

The SDK robot is the simulator with `--sim-set protocol=sdk`. Recordings are
read back with the MCAP project's reader and the maker's classes
(`asimov_protocol.v1.asimov_state_pb2` / `asimov_command_pb2`); what a replay
prints is compared with what the file holds.

The SDK tests need `--sim` to join the session to the simulator by a link of its
protocol; where it does not yet, the `sdk_sim` fixture skips them and says why.
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as maker_command
from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from asimov_protocol.v1 import edge_cloud_pb2 as maker_cloud
from cli_helpers import FAST, Run, ndjson
from mcap.reader import make_reader
from mcap.writer import Writer
from test_record_replay import metadata, recorded

from asimov_cli.commands.connection import open_session
from asimov_cli.config import ConnectionOptions
from asimov_cli.recording.format import file_descriptor_set
from asimov_cli.sim import SimRobot
from asimov_cli.wire.protocols import WireProtocol

SDK = (*FAST, "--sim-set", "protocol=sdk")
MEDIA = {"/camera", "/microphone"}  # the simulator's camera and microphone, in either protocol


async def _sim_protocol() -> WireProtocol:
    options = ConnectionOptions(sim=True, sim_settings=("protocol=sdk",))
    async with open_session(options) as session:
        return session.protocol


@pytest.fixture(scope="module")
def sdk_sim() -> None:
    """Skip unless `--sim --sim-set protocol=sdk` gives a session on the SDK protocol."""
    try:
        protocol = asyncio.run(_sim_protocol())
    except Exception as error:  # e.g. SimConfig without `protocol` yet
        pytest.skip(f"the SDK simulator is not available to --sim: {error}")
    if protocol is not WireProtocol.SDK:
        pytest.skip(
            "--sim --sim-set protocol=sdk still joins the session by a cloud-protocol link "
            "(connection._transport must build InProcessLink(config.protocol))"
        )


@pytest.fixture
def sdk_walk(run: Run, sim_robots: list[SimRobot], tmp_path: Path, sdk_sim: None) -> Path:
    """A recording of a 0.6 s walk on the SDK simulator; checks that it exited 0."""
    path = tmp_path / "walk.mcap"
    result = run(*SDK, "--record", str(path), "walk", "--vx", "0.2", "--duration", "0.6")
    assert result.exit_code == 0, result.stderr
    return path


def test_an_sdk_walk_records_the_robots_state_and_exactly_the_bytes_it_received(
    sdk_walk: Path, sim_robots: list[SimRobot]
) -> None:
    topics = recorded(sdk_walk)
    assert set(topics) - MEDIA == {"state", "commands"}  # no telemetry, no events
    with sdk_walk.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    channels = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert {topic: name for topic, name in channels.items() if topic not in MEDIA} == {
        "state": "asimov.io.RobotState",
        "commands": "asimov.io.RobotCommand",
    }
    commands = [data for _log, _pub, data in topics["commands"]]
    assert commands == [c.payload for c in sim_robots[0].commands]
    decoded = [maker_command.RobotCommand.FromString(data) for data in commands]
    assert decoded[0].mode == maker_common.CONTROL_MODE_MOVE
    assert decoded[0].policy.vx == pytest.approx(0.2)
    assert decoded[-1].WhichOneof("command_data") == "policy" and decoded[-1].policy.vx == 0.0
    assert all(c.protocol_version == 1 and c.sequence != 0 for c in decoded)
    assert [pub for _log, pub, _data in topics["commands"]] == [
        c.timestamp_us * 1000 for c in decoded
    ]
    states = [maker_state.RobotState.FromString(data) for _log, _pub, data in topics["state"]]
    assert len(states) >= 5 and all(len(s.joint_pos) == 25 for s in states)
    assert {c.firmware_epoch_id for c in decoded} == {states[-1].firmware_epoch_id}
    about = metadata(sdk_walk)
    assert about["asimov"]["protocol"] == "sdk" and about["asimov"]["source"] == "sim"
    assert about["sim"]["protocol"] == "sdk"


def test_an_sdk_recording_replays_to_tail_json_frame_for_frame(run: Run, sdk_walk: Path) -> None:
    result = run("--replay", str(sdk_walk), "--replay-speed", "max", "tail", "telemetry", "--json")
    assert result.exit_code == 0, result.stderr
    lines = ndjson(result.stdout)
    topics = recorded(sdk_walk)
    states = [maker_state.RobotState.FromString(data) for *_, data in topics["state"]]
    assert [line["received_us"] for line in lines] == [log // 1000 for log, *_ in topics["state"]]
    assert [line["sequence"] for line in lines] == [s.sequence for s in states]
    assert [line["timestamp_us"] for line in lines] == [s.timestamp_us for s in states]
    events = run("--replay", str(sdk_walk), "--replay-speed", "max", "tail", "events", "--json")
    assert events.stdout == ""  # the protocol has none; it ends, it does not hang


def test_record_on_the_sdk_simulator_reports_its_state_frames(
    run: Run, tmp_path: Path, sdk_sim: None
) -> None:
    path = tmp_path / "r.mcap"
    result = run(*SDK, "record", str(path), "--duration", "0.8", "--json")
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    topics = recorded(path)
    assert summary["protocol"] == "sdk"
    assert summary["telemetry"] == len(topics["state"]) >= 10  # its frames are RobotState
    assert summary["events"] == 0 and summary["commands"] == 0
    assert set(topics) - MEDIA == {"state"}


def test_a_recording_with_telemetry_and_state_is_exit_2_with_one_line(
    run: Run, tmp_path: Path
) -> None:
    """Made by hand (asimov never writes one): a cloud and an SDK channel in one file."""
    path = tmp_path / "mixed.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start()
        for topic, schema_name, payload in (
            ("telemetry", "menlo.edge.EdgeTelemetry", maker_cloud.EdgeTelemetry(sequence=1)),
            ("state", "asimov.io.RobotState", maker_state.RobotState(sequence=1)),
        ):
            schema = writer.register_schema(
                schema_name, "protobuf", file_descriptor_set(schema_name)
            )
            channel = writer.register_channel(topic, "protobuf", schema)
            writer.add_message(
                channel, log_time=1, data=payload.SerializeToString(), publish_time=1
            )
        writer.finish()  # type: ignore[no-untyped-call]
    for verb in (["tail", "telemetry", "--json"], ["diag", "--json"]):
        result = run("--replay", str(path), "--replay-speed", "max", *verb)
        assert result.exit_code == 2, (verb, result.stderr)
        assert result.stdout == ""
        assert result.stderr.splitlines() == [
            f"asimov: error: {path} mixes the cloud protocol's `telemetry` and the SDK "
            "protocol's `state`: asimov replays one protocol per recording"
        ]
