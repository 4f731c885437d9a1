"""Recording over a real livekit-server, and replaying the file: what the robot got is in it.

The robot is `asimov sim` with its own `--record` of the commands it decoded;
the client records with `--record FILE.mcap`. The file is read with the MCAP
project's reader and the maker's classes, then replayed to `tail --json`.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import test_cli_livekit
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from mcap.reader import make_reader
from test_cli_livekit import robot, run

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
