"""RobotSession with a robot that speaks the SDK protocol, over the in-process link.

The robot's end is the test's: it records the command packets and pushes
RobotState frames built with the maker's own classes; every command is read
back with the maker's `asimov.io.RobotCommand`. So these tests check what
crossed the wire, as a real robot would read it.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import math
import struct
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as vendor_command
from asimov_protocol.v1 import asimov_common_pb2 as vendor_common
from asimov_protocol.v1 import asimov_state_pb2 as vendor_state
from asimov_protocol.v1 import edge_cloud_pb2 as vendor_cloud
from google.protobuf.message import DecodeError
from hypothesis import given, settings
from hypothesis import strategies as st

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    DEFAULT_LIMITS,
    JOINT_NAMES,
    JointLimitError,
    ankle_motors,
)
from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.ending import MotionResult, Sent
from asimov_cli.motion.guard import MotionGuard
from asimov_cli.motion.walk import walk
from asimov_cli.session import sdk
from asimov_cli.session.errors import NotReached, RobotWentLimp
from asimov_cli.session.sdk import RobotRestarted, VersionSkew
from asimov_cli.session.session import RobotSession
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.codec import CommandError
from asimov_cli.wire.protocols import WireProtocol

TIMEOUT = 10.0
EPOCH = 0x1234_5678_9ABC
FW_T0_US = 5_000_000_000  # the firmware's own clock, well away from zero
FIRST_STATE_SEQUENCE = 5000
STAND = vendor_common.CONTROL_MODE_STAND
MOVE = vendor_common.CONTROL_MODE_MOVE
POLICY = vendor_common.COMMAND_CONTROL_POLICY
TRAJECTORY = vendor_common.COMMAND_CONTROL_TRAJECTORY
ANKLE_INDICES = {i for pair in ANKLE_PAIRS for i in pair}


def f32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


class FakeSdkRobot:
    """The robot's end of the link: records command packets, pushes the maker's RobotStates.

    Each state it makes is one step after the last (sequence + 1, firmware
    clock + 100 ms) with the current `epoch`, unless the test says otherwise.
    """

    def __init__(self, link: InProcessLink) -> None:
        self.link = link
        self.payloads: list[bytes] = []
        self.lossy: list[bool] = []  # per packet: it came on the lossy commands track
        self.epoch = EPOCH
        self.sequence = FIRST_STATE_SEQUENCE - 1
        self.clock_us = FW_T0_US - 100_000

    def on_command(self, payload: bytes, received_us: int, *, lossy: bool = False) -> None:
        self.payloads.append(payload)
        self.lossy.append(lossy)

    def commands(self) -> list[vendor_command.RobotCommand]:
        return [vendor_command.RobotCommand.FromString(p) for p in self.payloads]

    def state(self, **fields: Any) -> vendor_state.RobotState:
        self.sequence = fields.pop("sequence", self.sequence + 1) & 0xFFFFFFFF
        self.clock_us = fields.pop("timestamp_us", self.clock_us + 100_000)
        defaults: dict[str, Any] = {
            "current_mode": STAND,
            "protocol_version": 1,
            "firmware_epoch_id": self.epoch,
            "joint_pos": [0.0] * 25,
            "base_quat": [1.0, 0.0, 0.0, 0.0],
            "projected_gravity": [0.0, 0.0, -1.0],
        }
        return vendor_state.RobotState(
            sequence=self.sequence, timestamp_us=self.clock_us, **(defaults | fields)
        )

    def push(self, **fields: Any) -> vendor_state.RobotState:
        state = self.state(**fields)
        assert self.link.robot.push_telemetry(state.SerializeToString())
        return state

    async def keep_feeding(self, period_s: float = 0.02) -> None:
        while True:
            self.push()
            await asyncio.sleep(period_s)


async def until(predicate: Callable[[], bool]) -> None:
    async with asyncio.timeout(TIMEOUT):
        while not predicate():
            await asyncio.sleep(0.005)


async def settle() -> None:
    """A few loop turns: anything the link had scheduled has been delivered."""
    for _ in range(5):
        await asyncio.sleep(0)


async def feed(session: RobotSession, robot: FakeSdkRobot, **fields: Any) -> None:
    """Push one state and wait until the session has read it (delivered or dropped)."""
    stats = session.telemetry_stats
    before = stats.ok + stats.bad
    robot.push(**fields)
    await until(lambda: stats.ok + stats.bad > before)


@asynccontextmanager
async def sdk_robot(
    *, commands_track: bool = False, **session_options: Any
) -> AsyncIterator[tuple[RobotSession, FakeSdkRobot, InProcessLink]]:
    link = InProcessLink(WireProtocol.SDK, commands_track=commands_track)
    robot = FakeSdkRobot(link)
    await link.robot.open(robot.on_command)
    try:
        async with RobotSession(link.client, **session_options) as session:
            yield session, robot, link
    finally:
        await link.robot.close()


async def received(robot: FakeSdkRobot, count: int) -> list[vendor_command.RobotCommand]:
    await until(lambda: len(robot.payloads) >= count)
    await settle()
    assert len(robot.payloads) == count
    return robot.commands()


def pose() -> list[float]:
    """A motor-space pose inside every limit, with both ankles off centre."""
    positions = [0.0] * 25
    for a, b in ANKLE_PAIRS:
        positions[a], positions[b] = ankle_motors(0.2, -0.05)
    return positions


def trajectory(positions: list[float], **options: Any) -> pb.TrajectoryRequest:
    return codec.full_trajectory([codec.joint_segment(positions, **options)])


BODIES: list[tuple[str, Callable[[], codec.CommandBody]]] = [
    ("velocity", lambda: codec.velocity(0.3, 0.1, -0.2)),
    ("zero velocity", codec.zero_velocity),
    ("STAND", lambda: codec.mode("STAND")),
    ("DAMP", lambda: codec.mode("DAMP")),
    ("trajectory", lambda: trajectory(pose())),
]
BODY_IDS = [name for name, _ in BODIES]
BODY_MAKERS = [make for _, make in BODIES]


# ----------------------------------------------------------- epoch and shapes
async def test_the_first_send_waits_for_a_state_and_copies_its_epoch() -> None:
    async with sdk_robot() as (session, robot, _):
        task = asyncio.create_task(session.send(codec.mode("STAND")))
        await settle()
        assert not task.done() and robot.payloads == []
        robot.epoch = 77
        robot.push()
        named = await asyncio.wait_for(task, TIMEOUT)
        [command] = await received(robot, 1)
    assert command.firmware_epoch_id == 77
    assert command.mode == STAND
    assert named.sequence == command.sequence and named.WhichOneof("command") == "mode"


async def test_with_no_state_at_all_a_send_gives_up_and_sends_nothing() -> None:
    async with sdk_robot(lost_after=0.05) as (session, robot, _):
        with pytest.raises(NotReached, match="telemetry not reported"):
            await session.send(codec.mode("STAND"))
        await settle()
        assert robot.payloads == []


async def test_every_command_has_mode_control_version_epoch_and_a_sequence() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        named = [await session.send(make()) for make in BODY_MAKERS]
        commands = await received(robot, len(BODIES))
    shapes = [
        (c.mode, c.command_control, c.WhichOneof("command_data"), c.protocol_version)
        for c in commands
    ]
    assert shapes == [
        (MOVE, POLICY, "policy", 1),
        (MOVE, POLICY, "policy", 1),
        (STAND, POLICY, None, 1),
        (vendor_common.CONTROL_MODE_DAMP, POLICY, None, 1),
        (MOVE, TRAJECTORY, "all_trajectory", 1),
    ]
    assert [c.firmware_epoch_id for c in commands] == [EPOCH] * len(BODIES)
    assert (commands[0].policy.vx, commands[0].policy.vy, commands[0].policy.vyaw) == (
        f32(0.3),
        f32(0.1),
        f32(-0.2),
    )
    assert (commands[1].policy.vx, commands[1].policy.vy, commands[1].policy.vyaw) == (0, 0, 0)
    sequences = [c.sequence for c in commands]
    assert 0 not in sequences
    assert all(codec.serial_ahead(b, a) for a, b in itertools.pairwise(sequences))
    # What send() returns (and session.sent keeps) names each command and its sequence.
    assert [n.sequence for n in named] == sequences
    assert [n.timestamp_us for n in named] == [c.timestamp_us for c in commands]
    assert [n.WhichOneof("command") for n in session.sent] == [
        "velocity",
        "velocity",
        "mode",
        "mode",
        "trajectory",
    ]
    assert not any(c.HasField("eol") for c in commands)


async def test_every_command_carries_the_epoch_of_the_latest_state() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await session.send(codec.mode("STAND"))
        robot.epoch = EPOCH + 1
        await feed(session, robot)
        await session.send(codec.mode("STAND"))
        commands = await received(robot, 2)
    assert [c.firmware_epoch_id for c in commands] == [EPOCH, EPOCH + 1]


# ------------------------------------------------------ the wrong bytes, never
def _as_cloud_command(payload: bytes) -> str | None:
    """The arm the maker's CloudCommand reads in `payload` (None: none, or it does not parse)."""
    try:
        return vendor_cloud.CloudCommand.FromString(payload).WhichOneof("command")
    except DecodeError:
        return None


@pytest.mark.parametrize("make", BODY_MAKERS, ids=BODY_IDS)
async def test_sdk_commands_never_read_as_a_cloud_command(
    make: Callable[[], codec.CommandBody],
) -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await session.send(make())
        await received(robot, 1)
    assert _as_cloud_command(robot.payloads[0]) is None
    ours = codec.decode_command(robot.payloads[0])
    assert ours is None or ours.WhichOneof("command") is None


@pytest.mark.parametrize("make", BODY_MAKERS, ids=BODY_IDS)
async def test_a_cloud_session_never_sends_robot_command_shapes(
    make: Callable[[], codec.CommandBody],
) -> None:
    link = InProcessLink(WireProtocol.CLOUD)
    payloads: list[bytes] = []

    def on_command(payload: bytes, received_us: int, *, lossy: bool = False) -> None:
        payloads.append(payload)

    await link.robot.open(on_command)
    async with RobotSession(link.client) as session:
        body = make()
        await session.send(body)
        await until(lambda: len(payloads) == 1)
    await link.robot.close()
    cloud = vendor_cloud.CloudCommand.FromString(payloads[0])
    assert cloud.WhichOneof("command") in ("velocity", "mode", "trajectory")
    try:
        seen = vendor_command.RobotCommand.FromString(payloads[0])
    except DecodeError:
        return
    assert seen.WhichOneof("command_data") is None
    assert not (seen.mode == MOVE and seen.HasField("policy"))
    assert seen.protocol_version != 1
    ours = robot_io.decode_robot_command(payloads[0])
    assert ours is not None
    with pytest.raises(CommandError):
        robot_io.check_robot_command(ours)


# ------------------------------------------------------------------ the ankles
def _joint_floats(name: str) -> st.SearchStrategy[float]:
    limit = DEFAULT_LIMITS[name]
    assert limit is not None
    # As float32 (what the wire carries), which rounds within the limit checks' slack.
    return st.floats(limit.low, limit.high).map(f32)


@st.composite
def poses(draw: st.DrawFn) -> tuple[list[float], list[tuple[float, float]]]:
    """A motor-space pose inside every limit, and each ankle's (pitch, roll)."""
    positions = [
        0.0 if i in ANKLE_INDICES else draw(_joint_floats(name))
        for i, name in enumerate(JOINT_NAMES)
    ]
    angles = []
    for a, b in ANKLE_PAIRS:
        pitch = draw(st.floats(-0.35, 0.35))
        roll = draw(st.floats(-0.1, 0.1))
        positions[a], positions[b] = (f32(m) for m in ankle_motors(pitch, roll))
        angles.append((pitch, roll))
    return positions, angles


GAINS = st.one_of(
    st.just(None), st.lists(st.floats(0.0, 500.0, width=32), min_size=25, max_size=25)
)


async def _send_target(
    positions: list[float], kp: list[float] | None
) -> vendor_command.RobotCommand:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await session.send(trajectory(positions, kp=kp))
        [command] = await received(robot, 1)
    return command


@settings(max_examples=40)
@given(poses(), GAINS)
def test_a_motor_space_target_arrives_as_pitch_and_roll_and_converts_back(
    drawn: tuple[list[float], list[tuple[float, float]]], kp: list[float] | None
) -> None:
    positions, angles = drawn
    command = asyncio.run(_send_target(positions, kp))
    assert (command.mode, command.command_control) == (MOVE, TRAJECTORY)
    assert command.WhichOneof("command_data") == "all_trajectory"
    sent = list(command.all_trajectory.positions)
    for (a, b), (pitch, roll) in zip(ANKLE_PAIRS, angles, strict=True):
        motor_a, motor_b = positions[a], positions[b]
        assert math.isclose(sent[a], (motor_a - motor_b) / 4.04, abs_tol=1e-6)
        assert math.isclose(sent[b], -(motor_a + motor_b) / 1.6, abs_tol=1e-6)
        assert math.isclose(sent[a], pitch, abs_tol=1e-6)
        assert math.isclose(sent[b], roll, abs_tol=1e-6)
    for i in set(range(25)) - ANKLE_INDICES:
        assert sent[i] == positions[i]  # every other joint bit for bit
    back = sdk.from_firmware_positions(sent)
    assert all(math.isclose(x, y, abs_tol=2e-6) for x, y in zip(back, positions, strict=True))
    assert list(command.all_trajectory.kp) == (kp or [])  # gains pass through unchanged


@given(st.lists(st.floats(-0.35, 0.35), min_size=2, max_size=2))
def test_the_conversion_is_its_own_inverse(pitches: list[float]) -> None:
    firmware = [0.0] * 25
    for (a, b), pitch in zip(ANKLE_PAIRS, pitches, strict=True):
        firmware[a], firmware[b] = pitch, -pitch / 4
    again = sdk.to_firmware_positions(sdk.from_firmware_positions(firmware))
    assert all(math.isclose(x, y, abs_tol=1e-12) for x, y in zip(again, firmware, strict=True))


OUTSIDE = [
    ("L_Ankle", 4, 0.36, 0.0, "pitch"),
    ("L_Ankle", 4, -0.36, 0.0, "pitch"),
    ("R_Ankle", 10, 0.0, 0.11, "roll"),
    ("R_Ankle", 10, 0.0, -0.11, "roll"),
]


@pytest.mark.parametrize(("ankle", "index", "pitch", "roll", "axis"), OUTSIDE)
async def test_an_ankle_outside_its_pitch_or_roll_limit_is_refused_and_nothing_sent(
    ankle: str, index: int, pitch: float, roll: float, axis: str
) -> None:
    positions = [0.0] * 25
    positions[index], positions[index + 1] = ankle_motors(pitch, roll)
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        with pytest.raises(JointLimitError, match=rf"{ankle} {axis}="):
            await session.send(trajectory(positions))
        await settle()
        assert robot.payloads == []
    with pytest.raises(JointLimitError, match=rf"{ankle} {axis}="):
        sdk.to_firmware_positions(positions)


REFUSED: list[tuple[str, Callable[[], pb.TrajectoryRequest], str]] = [
    ("stored", lambda: codec.stored_trajectory("wave"), "no stored trajectories"),
    (
        "two segments",
        lambda: codec.full_trajectory([codec.joint_segment(pose())] * 2),
        "one PD target per message",
    ),
    ("upper only", lambda: codec.full_trajectory([codec.joint_segment(pose())], True), "upper"),
]


@pytest.mark.parametrize(("make", "match"), [r[1:] for r in REFUSED], ids=[r[0] for r in REFUSED])
@pytest.mark.parametrize("with_state", [True, False])
async def test_what_the_sdk_protocol_cannot_carry_is_refused_and_nothing_sent(
    make: Callable[[], pb.TrajectoryRequest], match: str, with_state: bool
) -> None:
    async with sdk_robot() as (session, robot, _):
        if with_state:
            await feed(session, robot)
        # Refused at once, before any wait for a state.
        with pytest.raises(CommandError, match=match):
            await session.send(make())
        await settle()
        assert robot.payloads == []
        assert len(session.sent) == 0


# ---------------------------------------------------------------- version skew
@pytest.mark.parametrize("version", [0, 2])
async def test_a_robot_of_another_protocol_version_is_not_commanded(version: int) -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot, protocol_version=version)
        for make in BODY_MAKERS:
            with pytest.raises(VersionSkew, match=f"protocol_version {version}") as raised:
                await session.send(make())
            assert raised.value.exit_code == 3
            assert "--allow-version-skew" in str(raised.value)
        await settle()
        assert robot.payloads == []
        assert session.latest is not None  # it can still be watched


@pytest.mark.parametrize("version", [0, 2])
async def test_allow_version_skew_sends_our_version_anyway(version: int) -> None:
    async with sdk_robot(allow_version_skew=True) as (session, robot, _):
        await feed(session, robot, protocol_version=version)
        await session.send(codec.mode("STAND"))
        [command] = await received(robot, 1)
    assert command.protocol_version == 1


# ---------------------------------------------------------------- lossy routing
LOSSY = {
    "velocity": True,
    "zero velocity": False,
    "STAND": False,
    "DAMP": False,
    "trajectory": True,
}


@pytest.mark.parametrize("commands_track", [True, False])
async def test_only_streamed_setpoints_go_on_the_lossy_track(commands_track: bool) -> None:
    async with sdk_robot(commands_track=commands_track) as (session, robot, link):
        await feed(session, robot)
        lossy_counts = []
        for make in BODY_MAKERS:
            await session.send(make())
            lossy_counts.append(link.lossy_commands)
        commands = await received(robot, len(BODIES))
    expected = [commands_track and LOSSY[name] for name in BODY_IDS]
    assert robot.lossy == expected
    assert lossy_counts == [sum(expected[: i + 1]) for i in range(len(expected))]
    # Packets and frames share one sequence.
    sequences = [c.sequence for c in commands]
    assert all(codec.serial_ahead(b, a) for a, b in itertools.pairwise(sequences))


# ------------------------------------------------------------ restart detection
def _new_epoch(robot: FakeSdkRobot) -> dict[str, Any]:
    robot.epoch += 1
    return {}


def _sequence_back_1001(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence - 1001}


def _clock_back_over_1s(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"timestamp_us": robot.clock_us - 1_000_001}


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        (_new_epoch, "firmware_epoch_id"),
        (_sequence_back_1001, "state sequence fell back"),
        (_clock_back_over_1s, "firmware clock went back"),
    ],
    ids=["new epoch", "sequence back 1001", "clock back 1.000001 s"],
)
async def test_a_firmware_restart_is_counted_and_releases_motion(
    change: Callable[[FakeSdkRobot], dict[str, Any]], reason: str
) -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await feed(session, robot)
        guard = MotionGuard(session)
        guard.check()  # nothing yet
        await feed(session, robot, **change(robot))
        assert session.state_watch.restarts == 1
        assert reason in session.state_watch.last_restart
        # The restarted robot's frame is delivered: it is the state now.
        assert session.latest is not None and session.latest.state is not None
        assert session.latest.state.sequence == robot.sequence
        with pytest.raises(RobotRestarted, match="robot restarted") as raised:
            guard.check()
        assert raised.value.exit_code == 1
        # A motion started after the restart is not held up by it.
        MotionGuard(session).check()
        # Commands now carry the new boot's epoch.
        await session.send(codec.mode("STAND"))
        [command] = await received(robot, 1)
    assert command.firmware_epoch_id == robot.epoch


def _duplicate(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence, "timestamp_us": robot.clock_us}


def _one_back(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence - 1, "timestamp_us": robot.clock_us - 100_000}


def _1000_back(robot: FakeSdkRobot) -> dict[str, Any]:
    return {"sequence": robot.sequence - 1000, "timestamp_us": robot.clock_us - 900_000}


@pytest.mark.parametrize(
    "stray", [_duplicate, _one_back, _1000_back], ids=["duplicate", "back 1", "back 1000"]
)
async def test_a_duplicate_or_reordered_state_is_dropped(
    stray: Callable[[FakeSdkRobot], dict[str, Any]],
) -> None:
    async with sdk_robot() as (session, robot, _):
        seen: list[int] = []

        async def read() -> None:
            async for frame in session.telemetry():
                seen.append(frame.sequence)

        reader = asyncio.create_task(read())
        await until(lambda: session.readers() == 1)
        await feed(session, robot)
        await feed(session, robot)
        last = robot.sequence, robot.clock_us
        guard = MotionGuard(session)
        await feed(session, robot, **stray(robot))
        assert session.state_watch.dropped == 1
        assert session.state_watch.restarts == 0
        guard.check()
        assert session.latest is not None and session.latest.sequence == last[0]
        robot.sequence, robot.clock_us = last
        await feed(session, robot)
        await until(lambda: len(seen) == 3)
        reader.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await reader
    first = FIRST_STATE_SEQUENCE
    assert seen == [first, first + 1, first + 2]


async def test_a_state_sequence_that_wraps_is_neither_a_restart_nor_dropped() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot, sequence=2**32 - 1)
        await feed(session, robot)  # 0
        await feed(session, robot)  # 1
        assert (session.state_watch.restarts, session.state_watch.dropped) == (0, 0)
        assert session.latest is not None and session.latest.sequence == 1


async def test_a_clock_back_by_exactly_1_s_is_not_a_restart() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        await feed(session, robot, timestamp_us=robot.clock_us - 1_000_000)
        assert (session.state_watch.restarts, session.state_watch.dropped) == (0, 0)


# --------------------------------------------------------------------- frames
async def test_a_frame_carries_the_state_its_mode_and_protocol() -> None:
    async with sdk_robot() as (session, robot, _):
        pushed = robot.state(current_mode=vendor_common.CONTROL_MODE_FAULT_DAMP, error_flags=3)
        pushed.battery.soc_percent = 42.0
        pushed.active_alerts.add(id=2, severity=0, value=85)
        stats = session.telemetry_stats
        robot.link.robot.push_telemetry(pushed.SerializeToString())
        await until(lambda: stats.ok == 1)
        frame = session.latest
    assert frame is not None
    assert frame.mode is RobotMode.FAULT_DAMP and frame.mode.limp
    assert frame.protocol is WireProtocol.SDK
    assert isinstance(frame.state, io.RobotState)
    assert frame.state.SerializeToString(deterministic=True) == pushed.SerializeToString(
        deterministic=True
    )
    assert frame.state.battery.soc_percent == 42.0
    assert frame.message.fw_mode == 5
    assert frame.message.error_flags == 3 and frame.message.alert_count == 1
    assert frame.size == pushed.ByteSize()


async def test_fault_damp_during_a_motion_ends_it_as_limp() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot, current_mode=STAND)
        guard = MotionGuard(session)
        guard.check()
        await feed(session, robot, current_mode=vendor_common.CONTROL_MODE_FAULT_DAMP)
        with pytest.raises(RobotWentLimp):
            guard.check()


# ---------------------------------------------------------------------- a walk
async def test_a_restart_mid_walk_ends_it_with_robot_restarted_and_a_zero() -> None:
    async with sdk_robot() as (session, robot, _):
        await feed(session, robot)
        feeding = asyncio.create_task(robot.keep_feeding())
        result, sends = MotionResult(), list[Sent]()
        task = asyncio.create_task(
            walk(
                session,
                codec.velocity(vx=0.3),
                rate_hz=20.0,
                duration_s=None,
                wait_s=TIMEOUT,
                on_send=sends.append,
                result=result,
            )
        )
        try:
            await until(lambda: len(sends) >= 3)
            robot.epoch = EPOCH + 1  # the feeder's next state is the new boot's
            with pytest.raises(RobotRestarted, match="robot restarted"):
                await asyncio.wait_for(task, TIMEOUT)
            assert result.final_sequence is not None
            await until(
                lambda: (
                    bool(robot.payloads) and robot.commands()[-1].sequence == result.final_sequence
                )
            )
        finally:
            feeding.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await feeding
    commands = robot.commands()
    last = commands[-1]
    assert (last.mode, last.command_control, last.WhichOneof("command_data")) == (
        MOVE,
        POLICY,
        "policy",
    )
    assert (last.policy.vx, last.policy.vy, last.policy.vyaw) == (0.0, 0.0, 0.0)
    assert "robot restarted" in result.reason
    assert sends[-1].final
    # No held velocity ever reached the new boot: only the zero carries its epoch.
    moving = [c for c in commands if c.policy.vx != 0.0]
    assert moving and all(c.firmware_epoch_id == EPOCH for c in moving)
    assert all(c.policy.vx == f32(0.3) for c in moving)
