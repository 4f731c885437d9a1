"""`asimov sim --protocol sdk` as a room participant, seen by a bare LiveKit client.

The client is this test, with the LiveKit SDK and the maker's classes only, as
the vendor's SDK would see the robot: the `state` data track (and no
`telemetry`), the attribute asimov.commands_track="1", the RPC
edge.getSystemInfo, no `system` packets, and a command taken from the lossy
`commands` data track. What the robot did with it is read from its `--record`.
"""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path

import harness
import pytest
import test_cli_livekit
from asimov_protocol.v1 import asimov_command_pb2 as maker_cmd
from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from livekit import rtc
from test_cli_livekit import BOUND_S, robot

from asimov_cli.transports.livekit_token import mint_token

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room

IDENTITY = "robot-sdk"


def lossy_lines(record: Path) -> list[dict[str, object]]:
    if not record.exists():
        return []
    lines = [json.loads(line) for line in record.read_text().splitlines()]
    return [line for line in lines if line["path"] == "lossy"]


async def test_an_sdk_robot_in_the_room(
    env: dict[str, str], livekit: harness.LiveKitServer, room_name: str, tmp_path: Path
) -> None:
    record = tmp_path / "received.ndjson"
    with robot(env, "--protocol", "sdk", "--identity", IDENTITY, "--record", str(record)) as sim:
        joined = next(line for line in sim.stderr if line.startswith("asimov sim: robot "))
        room = rtc.Room()
        tracks: dict[str, rtc.RemoteDataTrack] = {}
        system_packets: list[bytes] = []
        room.on("data_track_published", lambda t: tracks.setdefault(t.info.name, t))
        room.on(
            "data_received",
            lambda p: system_packets.append(p.data) if p.topic == "system" else None,
        )
        token = mint_token(livekit.api_key, livekit.api_secret, room_name, "sdk-client")
        await room.connect(livekit.url, token, rtc.RoomOptions(auto_subscribe=False))
        try:
            async with asyncio.timeout(BOUND_S):
                while "state" not in tracks:
                    await asyncio.sleep(0.05)
                participant = room.remote_participants[IDENTITY]
                assert participant.attributes.get("asimov.commands_track") == "1"
                stream = tracks["state"].subscribe()
                state = maker_state.RobotState.FromString((await anext(aiter(stream))).payload)
                stream.close()
                info = await room.local_participant.perform_rpc(
                    destination_identity=IDENTITY, method="edge.getSystemInfo", payload="{}"
                )

                # A velocity on the SDK's own lossy track, re-sent until the robot took one.
                commands = await room.local_participant.publish_data_track(name="commands")
                sequence = 0
                while not lossy_lines(record):
                    sequence += 1
                    cmd = maker_cmd.RobotCommand(
                        mode=maker_common.CONTROL_MODE_MOVE,
                        command_control=maker_common.COMMAND_CONTROL_POLICY,
                        policy=maker_cmd.VelocityCommand(vx=0.1),
                        timestamp_us=time.time_ns() // 1000,
                        sequence=sequence,
                        protocol_version=1,
                        firmware_epoch_id=state.firmware_epoch_id,
                    )
                    commands.try_push(rtc.DataTrackFrame(payload=cmd.SerializeToString()))
                    await asyncio.sleep(0.1)
        finally:
            await room.disconnect()

    assert f"robot {IDENTITY} in room {room_name}" in joined
    assert "speaking the sdk protocol (RobotCommand in on `commands` and the lossy" in joined
    assert "telemetry" not in tracks and tracks["state"].publisher_identity == IDENTITY
    assert len(state.joint_pos) == 25 and state.protocol_version == 1 and state.sequence >= 1
    assert json.loads(info) == {
        "robot_model": "asimov_1",
        "robot_os_version": "0.2.3",
        "simulated": True,
        "simulator": json.loads(info)["simulator"],
    }
    assert json.loads(info)["simulator"].startswith("asimov-cli ")
    assert system_packets == []
    line = lossy_lines(record)[0]
    assert {k: line[k] for k in ("applied", "kind", "mode", "arm", "eol", "mode_after")} == {
        "applied": True,
        "kind": "velocity",
        "mode": "CONTROL_MODE_MOVE",
        "arm": "policy",
        "eol": False,
        "mode_after": "MOVE",
    }
    assert line["firmware_epoch_id"] == state.firmware_epoch_id
    sent = maker_cmd.RobotCommand.FromString(bytes.fromhex(str(line["payload_hex"])))
    assert sent.sequence == line["sequence"] and sent.policy.vx == pytest.approx(0.1)
