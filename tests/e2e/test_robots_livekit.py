"""`asimov robots live` against a real livekit-server: two simulated robots, one of each protocol.

`asimov sim` (cloud, publishing `telemetry`) and `asimov sim --protocol sdk`
(publishing `state`, with the commands-track attribute) join rooms of their
own; `asimov robots live` finds both through the server API with the dev key, and
only the rooms' names and credentials, never a robot's identity.
"""

from __future__ import annotations

import json
import socket
import time

import harness
import pytest
import test_cli_livekit
from test_cli_livekit import robot, run

from asimov_cli.transports.livekit_token import mint_token

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment (ASIMOV_ROOM is not used here)


def test_robots_lists_a_cloud_and_an_sdk_robot(env: dict[str, str], room_name: str) -> None:
    cloud_room, sdk_room = f"{room_name}-cloud", f"{room_name}-sdk"
    before_ms = time.time_ns() // 1_000_000
    with (
        robot(env, "--room", cloud_room, "--identity", "cloud-bot"),
        robot(env, "--protocol", "sdk", "--room", sdk_room, "--identity", "sdk-bot"),
    ):
        after_ms = time.time_ns() // 1_000_000
        listed = run(env, "robots", "live", "--json")
        human = run(env, "robots", "live")
        one_room = run(env, "robots", "live", "--room", sdk_room, "--json")
        # `--identity` alone: the room is looked up through the same server API.
        roomless = {k: v for k, v in env.items() if k != "ASIMOV_ROOM"}
        found = run(roomless, "--identity", "sdk-bot", "tail", "telemetry", "--once", "--json")
        missing = run(roomless, "--identity", "nobody", "tail", "telemetry", "--once")
    assert found.returncode == 0, found.stderr
    (frame,) = [json.loads(line) for line in found.stdout.splitlines()]
    assert frame["protocol"] == "sdk" and "base_quat" in frame
    assert missing.returncode == 3
    assert missing.stderr.startswith("asimov: error: robot nobody is in none of the ")
    assert listed.returncode == 0, listed.stderr
    lines = [json.loads(line) for line in listed.stdout.splitlines()]
    # Other tests' rooms may still be open on the shared server: look at this test's two.
    ours = {line["room"]: line for line in lines if line["room"] in (cloud_room, sdk_room)}
    assert {room: (line["identity"], line["protocol"]) for room, line in ours.items()} == {
        cloud_room: ("cloud-bot", "cloud"),
        sdk_room: ("sdk-bot", "sdk"),
    }
    assert ours[cloud_room]["commands_track"] is False
    assert ours[sdk_room]["commands_track"] is True  # the SDK sim announces the lossy track
    for line in ours.values():
        assert set(line) == {
            "room",
            "identity",
            "protocol",
            "joined_at_ms",
            "joined_utc",
            "commands_track",
        }
        assert before_ms - 1000 <= line["joined_at_ms"] <= after_ms + 1000  # the server's clock
    assert listed.stderr == ""

    assert human.returncode == 0, human.stderr
    rows = {tuple(line.split()[:3]) for line in human.stdout.splitlines()}
    assert {(cloud_room, "cloud-bot", "cloud"), (sdk_room, "sdk-bot", "sdk")} <= rows

    assert one_room.returncode == 0, one_room.stderr
    assert [json.loads(line)["identity"] for line in one_room.stdout.splitlines()] == ["sdk-bot"]


def test_a_token_without_room_list_is_refused_naming_the_grant(
    env: dict[str, str], livekit: harness.LiveKitServer, room_name: str
) -> None:
    token = mint_token(livekit.api_key, livekit.api_secret, room_name, "operator")  # join only
    result = run(env, "--token", token, "robots", "live")
    assert result.returncode == 1
    assert result.stdout == ""
    assert result.stderr.startswith(
        f"asimov: error: the credentials for {livekit.url} lack the roomList grant"
    )
    assert len(result.stderr.splitlines()) == 1


def test_a_closed_port_is_one_line_and_exit_1(env: dict[str, str]) -> None:
    with socket.socket() as closed:  # bound, never listening: connections are refused
        closed.bind(("127.0.0.1", 0))
        url = f"ws://127.0.0.1:{closed.getsockname()[1]}"
        result = run(env, "--url", url, "robots", "live")
    assert result.returncode == 1
    assert result.stdout == ""
    assert result.stderr == (
        f"asimov: error: cannot reach the LiveKit server at {url}: Connection refused\n"
    )
