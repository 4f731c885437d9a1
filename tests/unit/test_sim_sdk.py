"""The simulated robot speaking the SDK protocol: RobotCommand in, RobotState out, no events.

Commands are built with the maker's own classes (asimov_protocol.v1), so the
robot is shown to read what the maker's SDK sends; state frames are read back
with them too.
"""

from __future__ import annotations

import asyncio
import json
import re

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as maker_cmd
from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from google.protobuf.message import DecodeError

from asimov_cli import __version__
from asimov_cli.model.alerts import DAMP_LATCHED_FLAG
from asimov_cli.model.joints import ANKLE_PAIRS, JOINT_INDEX, firmware_space
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import ReceivedCommand, SimConfig, SimRobot, SimRunner
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.sim.record import LOSSY
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire.protocols import WireProtocol

CLOCK_US = 1_700_000_000_000_000


def mode_name(state: maker_state.RobotState) -> str:
    return maker_common.ControlMode.Name(state.current_mode)


def sdk_robot(**knobs: object) -> SimRobot:
    config = SimConfig(protocol=WireProtocol.SDK, **knobs)  # type: ignore[arg-type]
    return SimRobot(config, clock_us=lambda: CLOCK_US)


def state_of(sim: SimRobot) -> maker_state.RobotState:
    payload = sim.telemetry_frame()
    assert payload is not None
    return maker_state.RobotState.FromString(payload)


class Client:
    """Sends RobotCommands built with the maker's classes, numbered from 1."""

    def __init__(self, sim: SimRobot) -> None:
        self.sim = sim
        self.sequence = 0

    def command(self, **fields: object) -> maker_cmd.RobotCommand:
        self.sequence += 1
        defaults: dict[str, object] = {
            "timestamp_us": CLOCK_US,
            "sequence": self.sequence,
            "protocol_version": 1,
            "firmware_epoch_id": self.sim.firmware_epoch_id,
        }
        return maker_cmd.RobotCommand(**(defaults | fields))

    def send(
        self, payload: bytes | maker_cmd.RobotCommand, *, lossy: bool = False
    ) -> ReceivedCommand:
        raw = payload if isinstance(payload, bytes) else payload.SerializeToString()
        record = self.sim.handle_command(raw, CLOCK_US, lossy=lossy)
        assert record is not None
        return record

    def mode(self, name: str) -> ReceivedCommand:
        return self.send(self.command(mode=maker_common.ControlMode.Value(f"CONTROL_MODE_{name}")))

    def velocity(self, vx: float = 0.0, vyaw: float = 0.0, **kw: bool) -> ReceivedCommand:
        cmd = self.command(mode=2, command_control=0)
        cmd.policy.vx, cmd.policy.vyaw = vx, vyaw
        return self.send(cmd, **kw)

    def velocity_with_epoch(self, epoch: int, vx: float) -> ReceivedCommand:
        cmd = self.command(mode=2, command_control=0, firmware_epoch_id=epoch)
        cmd.policy.vx = vx
        return self.send(cmd)

    def target(self, positions: list[float], kp: list[float] | None = None) -> ReceivedCommand:
        cmd = self.command(mode=2, command_control=1)
        cmd.all_trajectory.positions.extend(positions)
        cmd.all_trajectory.kp.extend(kp or [])
        return self.send(cmd)

    def stream(self, positions: list[float], seconds: float, **kw: list[float]) -> None:
        """One target at 50 Hz for `seconds`, as the SDK streams setpoints."""
        for _ in range(round(seconds * 50)):
            assert self.target(positions, **kw).applied
            self.sim.step(0.02)


# ----------------------------------------------------------------- RobotState
def test_state_frames_parse_with_the_makers_robot_state() -> None:
    sim = sdk_robot()
    sim.step(0.2)
    first, second = state_of(sim), state_of(sim)
    assert (first.sequence, second.sequence) == (1, 2)
    assert mode_name(first) == "CONTROL_MODE_STAND"
    for field in ("joint_pos", "joint_vel", "joint_current", "joint_temp"):
        assert len(getattr(first, field)) == 25, field
    assert (len(first.base_quat), len(first.base_ang_vel), len(first.projected_gravity)) == (
        4,
        3,
        3,
    )
    assert abs(first.base_quat[0]) > 0.99  # w first: upright, facing ahead
    assert first.projected_gravity[2] < -0.99
    assert 0 < first.timestamp_us < CLOCK_US // 1000  # the firmware's clock, not the epoch
    assert first.protocol_version == 1 and first.firmware_epoch_id != 0
    assert first.last_cmd_sequence == 0
    assert 40 < first.battery.voltage_v < 60 and 0 < first.battery.soc_percent <= 100
    assert first.battery.current_a > 0 and first.battery.max_cell_temp_c > 20
    assert len(first.can_health) == 4 and first.can_health[0].frames_sent > 0
    assert first.onnx_metrics.inference_count >= 20
    assert first.policy_timing.max_cycle_us >= first.policy_timing.avg_cycle_us >= 20_000
    assert not first.eol_mode and not first.HasField("eol_status")


def test_state_carries_what_telemetry_would_at_the_same_instant() -> None:
    cloud = SimRobot(SimConfig(seed=3), clock_us=lambda: CLOCK_US)
    sdk = sdk_robot(seed=3)
    for sim in (cloud, sdk):
        sim.step(0.7)
    telemetry, state = cloud.make_telemetry(), sdk.make_state()
    assert list(state.joint_pos) == list(telemetry.joint_pos)
    assert list(state.joint_current) == list(telemetry.joint_current)
    assert list(state.base_quat) == list(telemetry.imu_quat)
    assert list(state.base_ang_vel) == list(telemetry.imu_gyro)
    assert list(state.projected_gravity) == list(telemetry.imu_gravity)
    assert state.error_flags == telemetry.error_flags


def test_protocol_version_and_epoch_come_from_the_knobs() -> None:
    state = state_of(sdk_robot(protocol_version=2, firmware_epoch=77))
    assert (state.protocol_version, state.firmware_epoch_id) == (2, 77)
    assert (
        state_of(sdk_robot(seed=1)).firmware_epoch_id
        != state_of(sdk_robot(seed=2)).firmware_epoch_id
    )


def test_firmware_epoch_0_is_refused() -> None:
    with pytest.raises(ValueError, match="firmware_epoch"):
        SimConfig(protocol=WireProtocol.SDK, firmware_epoch=0)


def test_last_cmd_sequence_is_the_last_applied_command() -> None:
    sim = sdk_robot()
    client = Client(sim)
    assert client.velocity(vx=0.2).applied
    assert not client.send(client.command(mode=2, command_control=0, protocol_version=2)).applied
    assert state_of(sim).last_cmd_sequence == 1


def test_drop_and_corrupt_apply_to_state_frames() -> None:
    assert sdk_robot(drop_fraction=1.0).telemetry_frame() is None
    payload = sdk_robot(corrupt_fraction=1.0).telemetry_frame()
    assert payload is not None
    with pytest.raises(DecodeError):
        maker_state.RobotState.FromString(payload)


def test_battery_draws_more_walking_and_runs_down() -> None:
    sim = sdk_robot()
    client = Client(sim)
    sim.step(1.0)
    standing = state_of(sim).battery
    for _ in range(20):
        client.velocity(vx=0.4)
        sim.step(0.1)
    walking = state_of(sim).battery
    assert walking.current_a > standing.current_a * 1.3
    assert walking.soc_percent < standing.soc_percent
    assert walking.voltage_v < standing.voltage_v


def test_over_temperature_damp_is_reported_as_fault_damp() -> None:
    sim = sdk_robot(hot_joint=3)
    client = Client(sim)
    state = state_of(sim)
    assert mode_name(state) == "CONTROL_MODE_FAULT_DAMP"
    assert state.error_flags & DAMP_LATCHED_FLAG
    assert client.mode("DAMP").applied
    assert mode_name(state_of(sim)) == "CONTROL_MODE_FAULT_DAMP"
    # A commanded DAMP of a healthy robot is plain DAMP.
    healthy = sdk_robot()
    Client(healthy).mode("DAMP")
    assert mode_name(state_of(healthy)) == "CONTROL_MODE_DAMP"


# ------------------------------------------------------------------ rejection
def _with_unknown_policy_field(client: Client) -> bytes:
    cmd = client.command(mode=2, command_control=0)
    cmd.policy.vx = 0.1
    policy = cmd.policy.SerializeToString() + bytes([(7 << 3) | 0, 1])
    cmd.ClearField("policy")
    return cmd.SerializeToString() + bytes([(3 << 3) | 2, len(policy)]) + policy


def _eol(client: Client) -> maker_cmd.RobotCommand:
    cmd = client.command(mode=1)
    cmd.eol.SetInParent()
    return cmd


REJECTED = {
    "not a RobotCommand": lambda c: b"\x0a\xff\xff",
    "eol arm": _eol,
    "unknown field 15": lambda c: c.command(mode=1).SerializeToString() + bytes([15 << 3, 1]),
    "unknown field policy.7": _with_unknown_policy_field,
    "protocol_version 2": lambda c: c.command(mode=1, protocol_version=2),
    "protocol_version 0": lambda c: c.command(mode=1, protocol_version=0),
    "sequence 0": lambda c: c.command(mode=1, sequence=0),
    "MOVE command with control 0 cannot carry nothing": lambda c: c.command(mode=2),
    "STAND or DAMP command carries the mode alone": lambda c: c.command(
        mode=1, policy=maker_cmd.VelocityCommand(vx=0.1)
    ),
    "control 1 cannot carry policy": lambda c: c.command(
        mode=2, command_control=1, policy=maker_cmd.VelocityCommand(vx=0.1)
    ),
    "mode 5 is not one a client may send": lambda c: c.command(mode=5),
}


@pytest.mark.parametrize("reason", list(REJECTED))
def test_a_command_breaking_a_rule_is_rejected_and_recorded(reason: str) -> None:
    sim = sdk_robot(start_mode="DAMP", armed=False)
    client = Client(sim)
    record = client.send(REJECTED[reason](client))
    assert not record.applied
    assert reason in record.rejection, record.rejection
    assert record.note == f"rejected: {record.rejection}"
    assert record.eol is (reason == "eol arm")
    assert sim.commands == [record]
    sim.step(0.5)
    assert sim.mode is RobotMode.DAMP and state_of(sim).last_cmd_sequence == 0


def test_the_same_commands_built_correctly_are_applied() -> None:
    sim = sdk_robot(start_mode="DAMP", armed=False)
    client = Client(sim)
    record = client.mode("STAND")
    assert record.applied and not record.rejection and record.mode_after is RobotMode.STAND
    assert client.mode("DAMP").mode_after is RobotMode.DAMP


def test_an_omitted_mode_is_damp() -> None:
    sim = sdk_robot()
    client = Client(sim)
    assert client.send(client.command()).applied
    assert sim.mode is RobotMode.DAMP


# ------------------------------------------------------------------- motion
def test_velocity_in_damp_is_dropped() -> None:
    sim = sdk_robot(start_mode="DAMP", armed=False)
    record = Client(sim).velocity(vx=0.2)
    assert (record.applied, record.note, sim.mode) == (
        False,
        "ignored: velocity in DAMP",
        RobotMode.DAMP,
    )


def test_velocity_before_the_robot_is_armed_is_ignored_then_walks() -> None:
    sim = sdk_robot(start_mode="DAMP", armed=False)
    client = Client(sim)
    client.mode("STAND")
    sim.step(0.5)
    assert client.velocity(vx=0.2).note == "ignored: velocity before the robot is armed"
    sim.step(2.0)
    assert sim.armed and client.velocity(vx=0.2).mode_after is RobotMode.MOVE


def test_the_vendor_sdks_epoch_0_drives_the_robot() -> None:
    """SDK 0.1.0 sends firmware_epoch_id 0 in every command: balance() must reach MOVE."""
    sim = sdk_robot(start_mode="DAMP", armed=False)
    client = Client(sim)
    assert client.send(client.command(mode=1, firmware_epoch_id=0)).applied  # STAND
    sim.step(2.5)  # the stand ramp, then upright for the arming hold
    assert sim.armed
    balance = client.command(mode=2, command_control=0, firmware_epoch_id=0)
    balance.policy.SetInParent()  # MOVE + POLICY with a zero velocity
    record = client.send(balance)
    assert record.applied and not record.rejection and record.mode_after is RobotMode.MOVE
    sim.step(0.2)
    assert mode_name(state_of(sim)) == "CONTROL_MODE_MOVE"
    walk = client.command(mode=2, command_control=0, firmware_epoch_id=0)
    walk.policy.vx = 0.3
    assert client.send(walk).applied and sim.walking_velocity.vx == pytest.approx(0.3)
    assert [r.as_record()["firmware_epoch_id"] for r in sim.commands] == [0, 0, 0]


@pytest.mark.parametrize("offset", [1, 12345])
def test_any_other_epoch_is_accepted_too(offset: int) -> None:
    sim = sdk_robot()
    client = Client(sim)
    record = client.velocity_with_epoch(sim.firmware_epoch_id + offset, vx=0.2)
    assert record.applied and record.mode_after is RobotMode.MOVE


def test_velocity_is_capped_at_the_firmware_caps() -> None:
    sim = sdk_robot()
    record = Client(sim).velocity(vx=1.5, vyaw=-1.5)
    assert record.applied and record.note == "clamped to the firmware's velocity caps"
    assert (sim.walking_velocity.vx, sim.walking_velocity.vyaw) == pytest.approx((0.4, -0.8))


def test_trajectory_in_damp_is_dropped() -> None:
    sim = sdk_robot(start_mode="DAMP", armed=False)
    record = Client(sim).target(firmware_space(STAND_POSE))
    assert (record.applied, record.note) == (False, "ignored: trajectory in DAMP")
    sim.step(0.1)
    assert sim.mode is RobotMode.DAMP and not sim.in_trajectory_session


def test_trajectory_from_stand_waits_for_the_robot_to_be_armed() -> None:
    sim = sdk_robot(armed=False)  # standing, the arming hold not over yet
    record = Client(sim).target(firmware_space(STAND_POSE))
    assert (record.applied, record.note) == (False, "ignored: trajectory before the robot is armed")
    assert sim.mode is RobotMode.STAND and not sim.in_trajectory_session
    sim.step(0.6)  # upright for the 0.5 s hold
    assert sim.armed
    assert Client(sim).target(firmware_space(STAND_POSE)).applied
    assert sim.mode is RobotMode.MOVE and sim.in_trajectory_session


def test_trajectory_from_stand_is_a_session_that_times_out_after_200_ms() -> None:
    sim = sdk_robot()
    client = Client(sim)
    client.stream(firmware_space(STAND_POSE), 0.2)
    assert sim.mode is RobotMode.MOVE and sim.in_trajectory_session
    assert mode_name(state_of(sim)) == "CONTROL_MODE_MOVE"
    sim.step(0.25)
    assert sim.mode is RobotMode.DAMP
    assert sim.auto_damps[-1].reason == "trajectory session timeout"


def test_ankle_entries_are_pitch_and_roll_and_state_reports_the_motors() -> None:
    sim = sdk_robot()
    target = firmware_space(STAND_POSE)
    (la, lb), (ra, rb) = ANKLE_PAIRS
    target[la], target[lb] = 0.2, 0.05  # left pitch, roll
    target[ra], target[rb] = -0.1, -0.08  # right pitch, roll
    Client(sim).stream(target, 0.5)
    joints = state_of(sim).joint_pos
    assert joints[la] == pytest.approx(2.02 * 0.2 - 0.8 * 0.05, abs=0.005)
    assert joints[lb] == pytest.approx(-2.02 * 0.2 - 0.8 * 0.05, abs=0.005)
    assert joints[ra] == pytest.approx(2.02 * -0.1 - 0.8 * -0.08, abs=0.005)
    assert joints[rb] == pytest.approx(-2.02 * -0.1 - 0.8 * -0.08, abs=0.005)


def test_a_joint_with_damp_gains_is_not_driven() -> None:
    sim = sdk_robot()
    waist, neck = JOINT_INDEX["Waist_Yaw"], JOINT_INDEX["Neck_Yaw"]
    target = firmware_space(STAND_POSE)
    target[waist], target[neck] = 0.8, 0.5
    kp = [40.0] * 25
    kp[waist] = 0.0
    Client(sim).stream(target, 0.5, kp=kp)
    joints = state_of(sim).joint_pos
    assert joints[neck] == pytest.approx(0.5, abs=0.01)
    assert abs(joints[waist]) < 0.01  # stayed where it was


def test_the_path_a_command_came_by_is_recorded() -> None:
    sim = sdk_robot()
    client = Client(sim)
    assert client.velocity(vx=0.1).path == "reliable"
    assert client.velocity(vx=0.1, lossy=True).path == LOSSY


# ------------------------------------------------------------------ restart
def test_restart_knob_reboots_once_with_a_new_epoch_and_sequence() -> None:
    sim = sdk_robot(restart_after_s=1.0)
    client = Client(sim)
    client.velocity(vx=0.2)
    sim.step(0.5)
    for _ in range(4):
        before = state_of(sim)
    old_epoch = sim.firmware_epoch_id
    sim.step(0.6)
    after = state_of(sim)
    assert sim.restarts == 1 and sim.auto_damps[-1].reason == "firmware restart"
    assert after.firmware_epoch_id not in (0, before.firmware_epoch_id)
    assert (before.sequence, after.sequence) == (4, 1)
    assert after.timestamp_us < 3_000_000 < before.timestamp_us  # the firmware clock restarted
    assert mode_name(after) == "CONTROL_MODE_DAMP"
    assert after.last_cmd_sequence == 0
    # A client that has not seen the restart yet still drives: the epoch is not checked.
    stale = client.send(client.command(mode=1, firmware_epoch_id=old_epoch))
    assert stale.applied and not stale.rejection
    assert client.mode("STAND").applied
    sim.step(5.0)
    assert sim.restarts == 1


# ------------------------------------------------------------ no events, RPC
def test_no_events_at_all() -> None:
    sim = sdk_robot(error_every_s=0.5, diagnostics_every_s=0.5)
    client = Client(sim)
    client.velocity(vx=0.2)
    sim.step(3.0)
    sim.inject_error(0, "X", "y")
    assert sim.pop_events() == [] and not sim.events.pending


def test_system_info_answers_as_a_supported_robot_and_says_it_is_simulated() -> None:
    assert json.loads(sdk_robot().system_info()) == {
        "robot_model": "asimov_1",
        "robot_os_version": "0.2.3",
        "simulated": True,
        "simulator": f"asimov-cli {__version__}",
    }


# The vendor SDK's (0.1.0) rule for edge.getSystemInfo, from facts §3 and §7: a JSON object
# of at most 4096 bytes, no key twice, `robot_model` a non-empty string without surrounding
# space, `robot_os_version` MAJOR.MINOR.PATCH (an optional pre-release or dev suffix), and
# the target supported: asimov_1 on Robot OS 0.2, from 0.2.3 on.
_NUMBER = r"(?:0|[1-9][0-9]*)"
_OS_VERSION = re.compile(
    rf"(?P<major>{_NUMBER})\.(?P<minor>{_NUMBER})\.(?P<patch>{_NUMBER})"
    rf"(?:\.dev\.[0-9]{{12}}\.[0-9a-f]{{7,40}}(?:\.dirty\.[0-9]{{12}})?"
    rf"|[-.]?(?:rc|dev|a|b|alpha|beta)\.?{_NUMBER})?"
)


def sdk_accepts(document: bytes) -> bool:
    if len(document) > 4096:
        return False

    def unique(pairs: list[tuple[str, object]]) -> dict[str, object]:
        keys = [key for key, _ in pairs]
        assert len(keys) == len(set(keys)), keys
        return dict(pairs)

    facts = json.loads(document, object_pairs_hook=unique)
    if not isinstance(facts, dict):
        return False
    model, version = facts.get("robot_model"), facts.get("robot_os_version")
    if not isinstance(model, str) or not model or model.strip() != model:
        return False
    match = _OS_VERSION.fullmatch(version) if isinstance(version, str) else None
    if match is None:
        return False
    numbers = (int(match["major"]), int(match["minor"]), int(match["patch"]))
    return model == "asimov_1" and numbers[:2] == (0, 2) and numbers[2] >= 3


def test_system_info_passes_the_vendor_sdks_target_check() -> None:
    assert sdk_accepts(sdk_robot().system_info().encode())
    # The rule as written here refuses what the SDK refused before this answer changed.
    refused = {"robot_model": "Asimov 1 (asimov-cli simulator)", "robot_os_version": "asimov-cli 0"}
    assert not sdk_accepts(json.dumps(refused).encode())
    assert not sdk_accepts(b'{"robot_model": "asimov_1", "robot_os_version": "0.2.2"}')
    assert not sdk_accepts(b'{"robot_model": "asimov_1", "robot_os_version": "0.3.0"}')


class _Sink:
    def __init__(self) -> None:
        self.frames: list[bytes] = []
        self.events = 0

    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        self.frames.append(payload)

    def on_event(self, payload: bytes, received_us: int) -> None:
        self.events += 1


async def test_in_process_the_runner_sends_state_and_no_events() -> None:
    link = InProcessLink(WireProtocol.SDK, commands_track=True)
    sim = sdk_robot(telemetry_hz=100.0, diagnostics_every_s=0.05)
    sink = _Sink()
    await link.client.open(sink)  # type: ignore[arg-type]
    async with SimRunner(sim, link.robot) as runner:
        command = Client(sim).command(mode=2, command_control=0)
        command.policy.vx = 0.1
        await link.client.send_command(command.SerializeToString(), lossy=True)
        while len(sink.frames) < 10:
            await asyncio.sleep(0.01)
    states = [maker_state.RobotState.FromString(frame) for frame in sink.frames]
    assert [s.sequence for s in states[:3]] == [1, 2, 3]
    assert runner.events_sent == 0 and sink.events == 0
    assert sim.commands[-1].path == LOSSY and link.lossy_commands == 1


# ----------------------------------------------------------- --record lines
def test_record_line_of_an_applied_command() -> None:
    sim = sdk_robot()
    client = Client(sim)
    line = client.velocity(vx=0.2, lossy=True).as_record()
    assert {k: line[k] for k in (
        "protocol", "path", "kind", "applied", "mode", "command_control", "protocol_version",
        "firmware_epoch_id", "sequence", "arm", "eol", "mode_after",
    )} == {
        "protocol": "sdk", "path": "lossy", "kind": "velocity", "applied": True,
        "mode": "CONTROL_MODE_MOVE", "command_control": "COMMAND_CONTROL_POLICY",
        "protocol_version": 1, "firmware_epoch_id": sim.firmware_epoch_id, "sequence": 1,
        "arm": "policy", "eol": False, "mode_after": "MOVE",
    }  # fmt: skip
    assert "rejection" not in line
    assert maker_cmd.RobotCommand.FromString(bytes.fromhex(line["payload_hex"])).policy.vx == (
        pytest.approx(0.2)
    )
    json.dumps(line)  # one JSON line


def test_record_line_of_rejected_commands() -> None:
    sim = sdk_robot()
    client = Client(sim)
    eol = client.send(_eol(client)).as_record()
    assert (eol["applied"], eol["arm"], eol["eol"], eol["kind"]) == (False, "eol", True, "eol")
    assert "eol arm" in eol["rejection"]
    garbage = client.send(b"\x0a\xff").as_record()
    assert garbage["rejection"] == "the payload is not a RobotCommand"
    assert (garbage["mode"], garbage["sequence"], garbage["arm"], garbage["command"]) == (
        None, None, None, None,
    )  # fmt: skip
    assert garbage["payload_hex"] == "0aff"
    trajectory = client.target([0.0] * 25).as_record()
    assert (trajectory["arm"], trajectory["command_control"]) == (
        "all_trajectory", "COMMAND_CONTROL_TRAJECTORY",
    )  # fmt: skip
