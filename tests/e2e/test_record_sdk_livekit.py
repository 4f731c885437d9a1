"""Recording an SDK-protocol robot over a real livekit-server, and replaying the file.

The robot is `asimov sim --protocol sdk` (RobotState on its `state` track) with
its own `--record` of the commands it received; the client records with
`--record FILE.mcap`. Over LiveKit, state frames can arrive while the client is
still opening the room, before the recorder knows the protocol: they must be in
the file too. The file is read with the MCAP project's reader and the maker's
classes, then replayed to `tail --json`.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import test_cli_livekit
from asimov_protocol.v1 import asimov_command_pb2 as maker_command
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from mcap.reader import make_reader
from test_cli_livekit import robot, run

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room


def test_a_recorded_sdk_walk_holds_the_robots_state_and_what_it_received(
    env: dict[str, str], tmp_path: Path
) -> None:
    received_file = tmp_path / "received.ndjson"
    path = tmp_path / "walk.mcap"
    # Without the lossy commands track every command is a reliable packet: all must arrive.
    sim = ("--identity", "robot-rec-sdk", "--protocol", "sdk", "--set", "commands_track=false")
    with robot(env, *sim, "--record", str(received_file)):
        # The robot's state and commands alone: its camera and microphone are left out.
        media_off = ("--record-camera-fps", "0", "--no-record-audio")
        walk = run(
            env,
            "--record",
            str(path),
            *media_off,
            "walk",
            "--vx",
            "0.2",
            "--duration",
            "1",
            "--json",
        )
    assert walk.returncode == 0, walk.stderr
    received = [
        bytes.fromhex(json.loads(line)["payload_hex"])
        for line in received_file.read_text().splitlines()
    ]

    topics: dict[str, list[tuple[int, int, bytes]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        about = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            topics.setdefault(channel.topic, []).append(
                (message.log_time, message.publish_time, message.data)
            )
    assert schemas == {"state": "asimov.io.RobotState", "commands": "asimov.io.RobotCommand"}
    assert set(topics) == {"state", "commands"}
    # Every command the robot received, byte for byte and in order, ending in a zero.
    assert [data for *_, data in topics["commands"]] == received
    last = maker_command.RobotCommand.FromString(received[-1])
    assert last.WhichOneof("command_data") == "policy" and last.policy.vx == 0.0
    states = [maker_state.RobotState.FromString(data) for *_, data in topics["state"]]
    assert len(states) >= 8 and all(len(state.joint_pos) == 25 for state in states)
    sequences = [state.sequence for state in states]
    assert sequences == sorted(sequences)
    assert about["asimov"]["protocol"] == "sdk" and about["asimov"]["source"] == "livekit"
    assert about["asimov"]["robot_identity"] == "robot-rec-sdk"

    replay = run(env, "--replay", str(path), "--replay-speed", "max", "tail", "telemetry", "--json")
    assert replay.returncode == 0, replay.stderr
    lines = [json.loads(line) for line in replay.stdout.splitlines()]
    assert [line["sequence"] for line in lines] == sequences
    assert [line["received_us"] for line in lines] == [log // 1000 for log, *_ in topics["state"]]
