"""The robot's side of the UDP lane: datagrams in from anyone, RobotState out from the bound port.

Real sockets on 127.0.0.1, every port chosen by the kernel (port 0): never
8850/8851, which another process may hold. Commands are built with the
maker's classes and state read back with them, as a client of the lane would.
The holds (velocity zeroed and trajectory DAMP 2 s after the last packet) are
shown on the robot's own clock, not by waiting.
"""

from __future__ import annotations

import asyncio
import socket
from collections.abc import AsyncIterator

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as maker_cmd
from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state

from asimov_cli.commands.connection import sim_config
from asimov_cli.commands.sim_udp import UDP_SETTINGS
from asimov_cli.model.modes import RobotMode
from asimov_cli.session.errors import LinkError
from asimov_cli.session.transport import CommandHandler, RobotEndpoint
from asimov_cli.sim import ReceivedCommand, SimRobot, SimRunner
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.sim.record import DATAGRAM
from asimov_cli.transports.edge_lanes import BothLanes
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.transports.udp_robot import UdpRobotEndpoint, resolve_state_address

LOCAL = "127.0.0.1"


def udp_socket() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((LOCAL, 0))
    sock.setblocking(False)
    return sock


def command(sequence: int, **fields: object) -> bytes:
    """A RobotCommand as the maker's SDK sends it: epoch 0, protocol_version 1."""
    base: dict[str, object] = {"sequence": sequence, "protocol_version": 1, "firmware_epoch_id": 0}
    return maker_cmd.RobotCommand(**(base | fields)).SerializeToString()


def velocity(sequence: int, vx: float) -> bytes:
    cmd = maker_cmd.RobotCommand.FromString(command(sequence, mode=2, command_control=0))
    cmd.policy.vx = vx
    return cmd.SerializeToString()


async def receive(sock: socket.socket, timeout: float = 5.0) -> tuple[bytes, tuple[str, int]]:
    loop = asyncio.get_running_loop()
    async with asyncio.timeout(timeout):
        data, address = await loop.sock_recvfrom(sock, 65536)
    return data, address


class Got:
    """A CommandHandler that keeps what it was given."""

    def __init__(self) -> None:
        self.commands: list[tuple[bytes, str]] = []
        self.arrived = asyncio.Event()

    def __call__(
        self, payload: bytes, received_us: int, *, lossy: bool = False, sender: str = ""
    ) -> None:
        self.commands.append((payload, sender))
        self.arrived.set()


@pytest.fixture
async def state_socket() -> AsyncIterator[socket.socket]:
    sock = udp_socket()
    yield sock
    sock.close()


# ------------------------------------------------------------------ endpoint
async def test_every_datagram_goes_to_the_robot_with_its_sender(
    state_socket: socket.socket,
) -> None:
    endpoint = UdpRobotEndpoint(
        bind=LOCAL, command_port=0, state_host=LOCAL, state_port=state_socket.getsockname()[1]
    )
    got = Got()
    await endpoint.open(got)
    try:
        anyone = udp_socket()
        anyone.sendto(b"\x01\x02not a command", endpoint.listening)
        async with asyncio.timeout(5):
            await got.arrived.wait()
        assert got.commands == [(b"\x01\x02not a command", f"{LOCAL}:{anyone.getsockname()[1]}")]
        assert endpoint.commands_received == 1
        assert endpoint.last_sender == f"{LOCAL}:{anyone.getsockname()[1]}"
        anyone.close()
    finally:
        await endpoint.close()
        await endpoint.close()  # twice is fine


async def test_state_leaves_from_the_command_socket_to_the_state_host(
    state_socket: socket.socket,
) -> None:
    endpoint = UdpRobotEndpoint(
        bind=LOCAL, command_port=0, state_host="localhost", state_port=state_socket.getsockname()[1]
    )
    await endpoint.open(Got())
    try:
        assert endpoint.push_telemetry(b"state-1")
        data, source = await receive(state_socket)
        assert data == b"state-1"
        assert source == endpoint.listening  # the client filters on this address
        assert endpoint.frames_sent == 1
        await endpoint.send_event(b"no events in the sdk protocol")  # dropped, no error
    finally:
        await endpoint.close()
    assert not endpoint.push_telemetry(b"after close")


async def test_nobody_listening_on_the_state_port_never_stops_the_edge() -> None:
    gone = udp_socket()
    port = gone.getsockname()[1]
    gone.close()
    endpoint = UdpRobotEndpoint(bind=LOCAL, command_port=0, state_host=LOCAL, state_port=port)
    got = Got()
    await endpoint.open(got)
    try:
        for _ in range(20):
            endpoint.push_telemetry(b"state")  # True or False, never an exception
            await asyncio.sleep(0.001)
        sender = udp_socket()
        sender.sendto(b"still listening", endpoint.listening)
        async with asyncio.timeout(5):
            await got.arrived.wait()
        sender.close()
        assert endpoint.frames_sent + endpoint.send_errors >= 20 - endpoint.frames_refused
    finally:
        await endpoint.close()


async def test_a_busy_command_port_is_one_line_naming_it() -> None:
    taken = udp_socket()
    port = taken.getsockname()[1]
    endpoint = UdpRobotEndpoint(bind=LOCAL, command_port=port, state_host=LOCAL, state_port=9)
    try:
        with pytest.raises(
            LinkError, match=rf"^cannot listen for commands on UDP {LOCAL}:{port}: "
        ) as error:
            await endpoint.open(Got())
    finally:
        taken.close()
    assert "\n" not in str(error.value)


async def test_a_state_host_of_another_family_is_refused_when_opened() -> None:
    endpoint = UdpRobotEndpoint(bind=LOCAL, command_port=0, state_host="::1", state_port=9)
    with pytest.raises(LinkError, match="the UDP state host: cannot resolve '::1'"):
        await endpoint.open(Got())
    with pytest.raises(ValueError, match="cannot resolve"):
        resolve_state_address("::1", 9, socket.AF_INET)


# ------------------------------------------------------------- the simulator
def udp_robot() -> SimRobot:
    return SimRobot(sim_config(UDP_SETTINGS))


async def test_the_sim_sends_state_at_200_hz_and_obeys_a_raw_client(
    state_socket: socket.socket,
) -> None:
    robot = udp_robot()
    endpoint = UdpRobotEndpoint(
        bind=LOCAL, command_port=0, state_host=LOCAL, state_port=state_socket.getsockname()[1]
    )
    received: list[ReceivedCommand] = []
    async with SimRunner(robot, endpoint, on_received=received.append):
        loop = asyncio.get_running_loop()
        frames: list[maker_state.RobotState] = []
        end = loop.time() + 1.0
        while loop.time() < end:
            data, _ = await receive(state_socket)
            frames.append(maker_state.RobotState.FromString(data))
        assert len(frames) > 50  # ~200; a loose bound for a busy machine
        assert [f.sequence for f in frames] == sorted(f.sequence for f in frames)
        client = udp_socket()
        sender = f"{LOCAL}:{client.getsockname()[1]}"
        client.sendto(command(1, mode=maker_common.CONTROL_MODE_DAMP), endpoint.listening)
        await until_mode(state_socket, "CONTROL_MODE_DAMP")
        client.sendto(command(2, mode=maker_common.CONTROL_MODE_STAND), endpoint.listening)
        await until_mode(state_socket, "CONTROL_MODE_STAND")
        client.close()
    assert [(r.applied, r.path, r.sender) for r in received] == [(True, DATAGRAM, sender)] * 2
    assert received[0].as_record()["sender"] == sender
    assert received[0].as_record()["firmware_epoch_id"] == 0


async def until_mode(sock: socket.socket, name: str) -> None:
    async with asyncio.timeout(5):
        while True:
            data, _ = await receive(sock)
            state = maker_state.RobotState.FromString(data)
            if maker_common.ControlMode.Name(state.current_mode) == name:
                return


def test_on_this_lane_a_velocity_holds_2_s_after_the_last_packet() -> None:
    robot = udp_robot()
    assert robot.handle_command(velocity(1, 0.3), 0, sender="10.0.0.9:5000") is not None
    assert robot.mode is RobotMode.MOVE
    robot.step(1.9)
    assert robot.walking_velocity.vx == pytest.approx(0.3)
    robot.step(0.2)
    assert robot.walking_velocity.vx == 0.0
    assert robot.mode is RobotMode.MOVE  # zeroed, still balancing


def test_on_this_lane_a_trajectory_damps_2_s_after_its_last_setpoint() -> None:
    robot = udp_robot()
    robot.step(0.1)
    cmd = maker_cmd.RobotCommand.FromString(command(1, mode=2, command_control=1))
    cmd.all_trajectory.positions.extend(STAND_POSE)
    record = robot.handle_command(cmd.SerializeToString(), 0)
    assert record is not None and record.applied, record
    robot.step(1.9)
    assert robot.mode is RobotMode.MOVE and robot.in_trajectory_session
    robot.step(0.2)
    assert robot.mode is RobotMode.DAMP
    assert [d.reason for d in robot.auto_damps] == ["trajectory session timeout"]


def test_the_lane_settings_are_the_edges_and_set_may_change_them() -> None:
    config = sim_config(UDP_SETTINGS)
    assert (config.telemetry_hz, config.velocity_timeout_s, config.trajectory_timeout_s) == (
        200.0,
        2.0,
        2.0,
    )
    assert str(config.protocol) == "sdk"
    assert sim_config((*UDP_SETTINGS, "telemetry_hz=50")).telemetry_hz == 50.0
    assert sim_config(()).trajectory_timeout_s == 0.2  # elsewhere: as before


# ------------------------------------------------------------------ both lanes
class Lane(RobotEndpoint):
    """A robot endpoint that keeps what it was given (and may fail to open)."""

    def __init__(self, name: str, log: list[str], *, fails: bool = False) -> None:
        self.name, self.log, self.fails = name, log, fails
        self.frames: list[bytes] = []
        self.on_command: CommandHandler | None = None

    async def open(self, on_command: CommandHandler) -> None:
        self.log.append(f"open {self.name}")
        if self.fails:
            raise LinkError(f"{self.name} failed")
        self.on_command = on_command

    def push_telemetry(self, payload: bytes) -> bool:
        self.frames.append(payload)
        return True

    async def send_event(self, payload: bytes) -> None:
        raise AssertionError("no events on these lanes")

    async def close(self) -> None:
        self.log.append(f"close {self.name}")


async def test_both_lanes_take_commands_udp_every_frame_and_the_room_one_in_n() -> None:
    log: list[str] = []
    udp, room = Lane("udp", log), Lane("room", log)
    both = BothLanes(udp, room, room_every=20)
    got = Got()
    await both.open(got)
    assert log == ["open udp", "open room"]
    assert udp.on_command is got and room.on_command is got
    for n in range(45):
        assert both.push_telemetry(b"%d" % n)
    await both.send_event(b"dropped")
    await both.close()
    assert len(udp.frames) == 45
    assert room.frames == [b"0", b"20", b"40"]
    assert log[2:] == ["close room", "close udp"]


def test_both_lanes_have_the_rooms_media() -> None:
    link = InProcessLink()
    assert BothLanes(Lane("udp", []), link.robot, room_every=1).media is link.robot.media
    assert BothLanes(Lane("udp", []), Lane("room", []), room_every=1).media is None


async def test_a_room_that_fails_closes_udp_again() -> None:
    log: list[str] = []
    both = BothLanes(Lane("udp", log), Lane("room", log, fails=True), room_every=20)
    with pytest.raises(LinkError, match="room failed"):
        await both.open(Got())
    assert log == ["open udp", "open room", "close udp"]
