"""Every verb against a robot on the vendor SDK's protocol, over a real livekit-server.

The robot is `asimov sim --protocol sdk` with a `--record` of every command
it got; each verb is a process of its own, found the robot by its `state`
track alone (no --protocol). What the robot received is decoded from the
record's bytes with the maker's classes: every command carries its mode and
control, protocol_version 1, the robot's firmware epoch and a sequence that
is never 0, and none carries the eol arm (field 9). The cloud-protocol runs
of the same verbs are the other e2e files.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import harness
import pytest
import test_cli_livekit
from asimov_protocol.v1 import asimov_command_pb2 as maker
from asimov_protocol.v1 import asimov_common_pb2 as common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from asimov_protocol.v1 import edge_cloud_pb2 as maker_cloud
from livekit import rtc
from test_cli_livekit import robot
from test_dashboard_livekit import Dashboard
from test_motion_livekit import run_cli, summary_of

from asimov_cli.transports.livekit_token import mint_token

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MOVE, STAND, DAMP = common.CONTROL_MODE_MOVE, common.CONTROL_MODE_STAND, common.CONTROL_MODE_DAMP
POLICY, TRAJECTORY = common.COMMAND_CONTROL_POLICY, common.COMMAND_CONTROL_TRAJECTORY


@dataclass(frozen=True)
class Got:
    """One command as the SDK robot recorded it, decoded with the maker's class."""

    line: dict[str, Any]
    command: maker.RobotCommand

    @property
    def arm(self) -> str | None:
        return self.command.WhichOneof("command_data")

    @property
    def is_zero(self) -> bool:
        v = self.command.policy
        return self.arm == "policy" and v.vx == v.vy == v.vyaw == 0.0


def got(record: Path) -> list[Got]:
    if not record.exists():
        return []
    lines = [json.loads(line) for line in record.read_text().splitlines()]
    return [
        Got(line, maker.RobotCommand.FromString(bytes.fromhex(line["payload_hex"])))
        for line in lines
    ]


def got_when(record: Path, count: int, timeout: float = 10.0) -> list[Got]:
    deadline = time.monotonic() + timeout
    while len(commands := got(record)) < count and time.monotonic() < deadline:
        time.sleep(0.05)
    return commands


def well_formed(commands: list[Got]) -> int:
    """Check what every SDK command must carry; the one firmware epoch they all name."""
    epochs = set()
    for each in commands:
        command = each.command
        assert each.line["eol"] is False and "rejection" not in each.line, each.line
        assert 9 not in {f.number for f, _ in command.ListFields()}  # never the eol arm
        assert command.protocol_version == 1 and command.sequence != 0, command
        assert command.firmware_epoch_id != 0
        epochs.add(command.firmware_epoch_id)
        if command.mode == MOVE:
            wanted = {POLICY: "policy", TRAJECTORY: "all_trajectory"}[command.command_control]
            assert each.arm == wanted, command
        else:
            assert command.mode in (STAND, DAMP) and each.arm is None, command
            assert command.command_control == POLICY
    (epoch,) = epochs
    sequences = [each.command.sequence for each in commands]
    assert sequences == sorted(set(sequences))
    return epoch


def test_the_readers_find_an_sdk_robot_and_say_so(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--protocol", "sdk", "--record", str(record)):
        tail = run_cli(env, "tail", "telemetry", "--json", "--count", "3")
        human = run_cli(env, "tail", "telemetry", "--count", "2")
        events = run_cli(env, "tail", "events", "--timeout", "30")
        alerts = run_cli(env, "alerts", "--json")
        diag = run_cli(env, "diag", "--window", "0.5", "--json")
        stats = run_cli(env, "stats", "--duration", "1", "--json")
        wrong = run_cli(env, "--protocol", "cloud", "stop")
        time.sleep(0.3)
        sent = got(record)
    assert tail.returncode == 0, tail.stderr
    frames = [json.loads(line) for line in tail.stdout.splitlines()]
    assert [f["protocol"] for f in frames] == ["sdk"] * 3
    assert all(f["protocol_version"] == 1 and len(f["base_quat"]) == 4 for f in frames)
    assert frames[0]["firmware_epoch_id"] != 0 and frames[0]["battery"]["voltage_v"] > 0
    assert human.returncode == 0 and ": sdk protocol" in human.stderr.splitlines()[0]
    # No system events in this protocol: said at once, not after --timeout.
    assert events.returncode == 3
    (line,) = events.stderr.splitlines()
    assert "speaks the sdk protocol, which has no system events" in line
    assert alerts.returncode == 0, alerts.stderr
    assert json.loads(alerts.stdout)["protocol"] == "sdk"
    assert diag.returncode == 0, diag.stderr
    report = json.loads(diag.stdout)
    assert report["protocol"] == "sdk" and report["system_info_error"] is None
    assert report["system_info"]["robot_model"] == "asimov_1"  # from edge.getSystemInfo
    assert report["system_info"]["simulated"] == "true"
    assert report["state"]["battery"]["soc_percent"] > 0 and report["state"]["can_health"]
    assert stats.returncode == 0, stats.stderr
    assert json.loads(stats.stdout)["protocol"] == "sdk"
    # The wrong protocol forced: refused before anything could be sent.
    assert wrong.returncode == 2
    assert "speaks the sdk protocol" in wrong.stderr and "nothing was sent" in wrong.stderr
    assert sent == []


def test_stand_walk_stop_damp_carry_mode_version_epoch_and_sequence(
    env: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--protocol", "sdk", "--start-mode", "DAMP", "--record", str(record)):
        stand = run_cli(env, "stand", "--json")
        after_stand = got_when(record, 1)
        walk = run_cli(env, "walk", "--vx", "0.2", "--duration", "1", "--json")
        stop = run_cli(env, "stop", "--json")
        damp = run_cli(env, "damp", "--yes", "--json")
        time.sleep(0.3)
        commands = got(record)
    assert stand.returncode == 0, stand.stderr
    assert json.loads(stand.stdout)["protocol"] == "sdk"
    (first,) = after_stand
    assert first.command.mode == STAND and first.arm is None  # the mode alone, once

    assert walk.returncode == 0, walk.stderr
    records = [json.loads(line) for line in walk.stdout.splitlines()]
    assert summary_of(records)["protocol"] == "sdk"
    assert walk.stderr.splitlines()[-1].endswith("; sdk protocol")
    walked = [c for c in commands[1:] if c.arm == "policy"]
    moving = [c for c in walked if not c.is_zero]
    assert len(moving) >= 5
    assert all(c.command.mode == MOVE and c.command.policy.vx == pytest.approx(0.2) for c in moving)
    # Streamed setpoints took the lossy track the robot offers; the zeros went reliably.
    assert {c.line["path"] for c in moving} == {"lossy"}
    zeros = [c for c in walked if c.is_zero]
    assert zeros and {c.line["path"] for c in zeros} == {"reliable"}
    assert stop.returncode == 0 and json.loads(stop.stdout)["protocol"] == "sdk"
    assert damp.returncode == 0, damp.stderr
    assert json.loads(damp.stdout)["mode"] == "DAMP"
    assert commands[-1].command.mode == DAMP and commands[-1].arm is None
    well_formed(commands)


def test_a_trajectory_is_pitch_and_roll_on_the_wire_and_ends_in_stand(
    env: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--protocol", "sdk", "--record", str(record)):
        result = run_cli(env, "play-trajectory", str(EXAMPLES / "pose_change.csv"), "--json")
        time.sleep(0.3)
        commands = got(record)
    assert result.returncode == 0, result.stderr
    assert summary_of([json.loads(x) for x in result.stdout.splitlines()])["protocol"] == "sdk"
    *targets, last = commands
    assert last.command.mode == STAND and last.arm is None
    assert targets and all(t.command.mode == MOVE and t.arm == "all_trajectory" for t in targets)
    well_formed(commands)
    # The file's ankles are motors A/B: at its deepest, left A=-0.404, B=+0.404 (pitch -0.2).
    # On the wire the firmware reads pitch (A - B) / 4.04 and roll -(A + B) / 1.6.
    left_pitch = [t.command.all_trajectory.positions[4] for t in targets]
    left_roll = [t.command.all_trajectory.positions[5] for t in targets]
    assert min(left_pitch) == pytest.approx(-0.2, abs=1e-3)
    assert max(abs(r) for r in left_roll) < 1e-3
    assert all(-0.35 <= p <= 0.35 for p in left_pitch)


def test_version_skew_refuses_commands_and_a_restart_releases_a_walk(
    env: dict[str, str], tmp_path: Path
) -> None:
    skewed, restarting = tmp_path / "skewed.ndjson", tmp_path / "restarting.ndjson"
    with robot(env, "--protocol", "sdk", "--set", "protocol_version=2", "--record", str(skewed)):
        refused = run_cli(env, "walk", "--vx", "0.2", "--duration", "1")
        watched = run_cli(env, "tail", "telemetry", "--once", "--json")
        allowed = run_cli(env, "--allow-version-skew", "stand", "--no-wait")
        after_skew = got_when(skewed, 1)
    assert refused.returncode == 3
    assert "protocol_version 2" in refused.stderr and "nothing was sent" in refused.stderr
    assert watched.returncode == 0 and json.loads(watched.stdout)["protocol_version"] == 2
    assert allowed.returncode == 0, allowed.stderr
    (stood,) = after_skew  # only the one allowed
    assert stood.command.mode == STAND

    with robot(env, "--protocol", "sdk", "--set", "restart_after_s=3", "--record", str(restarting)):
        walk = run_cli(env, "walk", "--vx", "0.2", "--hold", "--json")
        commands = got(restarting)
    assert walk.returncode == 1, walk.stderr
    assert "robot restarted (firmware_epoch_id" in walk.stderr
    moving = [c for c in commands if c.arm == "policy" and not c.is_zero]
    assert moving and commands[-1].is_zero  # the walk ended with its zero velocity


def test_the_dashboard_drives_an_sdk_robot(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--protocol", "sdk", "--record", str(record)), Dashboard(env) as dashboard:
        dashboard.wait_for(" FRESH ")
        dashboard.wait_for("sdk protocol")  # the title
        dashboard.wait_for("sdk v1")  # the diagnostics panel, from RobotState
        dashboard.hold(b"w", 1.2)
        driven = got_when(record, 3)
        deadline = time.monotonic() + 5
        while not (driven and driven[-1].is_zero) and time.monotonic() < deadline:
            time.sleep(0.05)
            driven = got(record)
        dashboard.press(b"\x03")
        code = dashboard.finish()
        time.sleep(0.3)
        commands = got(record)
    assert code == 0, dashboard.tail()
    moving = [c for c in commands if c.arm == "policy" and not c.is_zero]
    assert moving and all(c.command.mode == MOVE for c in moving), dashboard.tail()
    assert commands[-1].is_zero
    well_formed(commands)


async def test_a_participant_with_both_tracks_is_taken_only_by_name(
    env: dict[str, str], livekit: harness.LiveKitServer, room_name: str
) -> None:
    """Both tracks: auto refuses to guess (the link ends), --protocol takes the named one."""
    room = rtc.Room()
    token = mint_token(livekit.api_key, livekit.api_secret, room_name, "two-faced")
    await room.connect(livekit.url, token, rtc.RoomOptions(auto_subscribe=False))
    try:
        telemetry = await room.local_participant.publish_data_track(name="telemetry")
        state = await room.local_participant.publish_data_track(name="state")

        async def push() -> None:
            sequence = 1
            while True:
                now = time.time_ns() // 1000
                cloud = maker_cloud.EdgeTelemetry(sequence=sequence, timestamp_us=now)
                sdk = maker_state.RobotState(  # 25 joints: fewer is dropped as undecodable
                    sequence=sequence, timestamp_us=now, protocol_version=1, joint_pos=[0.0] * 25
                )
                for track, message in ((telemetry, cloud), (state, sdk)):
                    with contextlib.suppress(rtc.PushFrameError):
                        track.try_push(rtc.DataTrackFrame(payload=message.SerializeToString()))
                sequence += 1
                await asyncio.sleep(0.05)

        pushing = asyncio.create_task(push())
        try:
            sdk_run, cloud_run, auto_run = await asyncio.gather(
                asyncio.to_thread(
                    run_cli, env, "--protocol", "sdk", "tail", "telemetry", "-n", "3", "--json"
                ),
                asyncio.to_thread(
                    run_cli, env, "--protocol", "cloud", "tail", "telemetry", "-n", "3", "--json"
                ),
                asyncio.to_thread(run_cli, env, "tail", "telemetry", "-n", "200", "--json"),
            )
        finally:
            pushing.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await pushing
    finally:
        await room.disconnect()
    assert sdk_run.returncode == 0, sdk_run.stderr
    assert {json.loads(x)["protocol"] for x in sdk_run.stdout.splitlines()} == {"sdk"}
    assert cloud_run.returncode == 0, cloud_run.stderr
    assert {json.loads(x)["protocol"] for x in cloud_run.stdout.splitlines()} == {"cloud"}
    assert auto_run.returncode == 1
    assert "now also publishes" in auto_run.stderr and "pass --protocol" in auto_run.stderr
