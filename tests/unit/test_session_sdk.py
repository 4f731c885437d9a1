"""RobotSession with a robot that speaks the SDK protocol, over the in-process link.

The robot's end is the test's: it records the command packets and pushes
RobotState frames built with the maker's own classes; every command is read
back with the maker's `asimov.io.RobotCommand`. So these tests check what
crossed the wire, as a real robot would read it.
"""

from __future__ import annotations

import asyncio
import itertools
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
from udp_edge import standing_state

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    ankle_motors,
)
from asimov_cli.session.errors import NotReached
from asimov_cli.session.sdk import VersionSkew
from asimov_cli.session.session import RobotSession
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire import edge_cloud_pb2 as pb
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
        return standing_state(self.sequence, self.clock_us, self.epoch, **fields)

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
