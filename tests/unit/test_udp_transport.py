"""A real RobotSession over UdpTransport against a small edge of raw sockets on 127.0.0.1.

The edge (udp_edge.py) serves /api/version, records every command datagram
(read back with the maker's RobotCommand) and sends the maker's RobotStates
to the client's state port. Ports are free ones, never the lane's 8850/8851,
and the state port is bound on 127.0.0.1 only.
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import socket
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import pytest
from asimov_protocol.v1 import asimov_common_pb2 as vendor_common
from asimov_protocol.v1 import asimov_state_pb2 as vendor_state
from udp_edge import (
    EPOCH,
    FIRST_STATE_SEQUENCE,
    HOST,
    OTHER_HOST,
    FakeEdge,
    document,
    free_udp_port,
    http_answer,
    running_edge,
    until,
)

from asimov_cli.session.errors import LaneBusy, LinkError, RobotNotFound, UnsupportedRobot
from asimov_cli.session.session import RobotSession
from asimov_cli.transports.udp import UdpTransport
from asimov_cli.wire import codec
from asimov_cli.wire.protocols import WireProtocol


def transport_for(edge: FakeEdge, **options: Any) -> UdpTransport:
    """A UdpTransport to the edge, its state port bound on 127.0.0.1."""
    values: dict[str, Any] = {
        "command_port": edge.command_port,
        "state_port": edge.state_port,
        "state_bind": HOST,
        "version_port": edge.version.port,
        "discovery_timeout": 5.0,
    }
    return UdpTransport(HOST, **(values | options))


@asynccontextmanager
async def feeding(edge: FakeEdge) -> AsyncIterator[None]:
    """The edge sends states while the block runs."""
    task = asyncio.create_task(edge.keep_sending())
    try:
        yield
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task


def port_is_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind((HOST, port))
        except OSError:
            return False
    return True


async def no_datagram_arrives(edge: FakeEdge) -> None:
    """Nothing reached the edge's command socket (given a moment to arrive)."""
    await asyncio.sleep(0.05)
    assert edge.payloads == []


# ------------------------------------------------------------------ state in
async def test_state_flows_in_and_is_decoded() -> None:
    async with running_edge() as edge, feeding(edge):
        transport = transport_for(edge)
        async with RobotSession(transport) as robot:
            assert robot.protocol is WireProtocol.SDK
            frame = await robot.wait_for(
                lambda f: f.sequence >= FIRST_STATE_SEQUENCE + 3, 5.0, "a few frames"
            )
            assert frame.state is not None and frame.state.firmware_epoch_id == EPOCH
            assert frame.mode.name == "STAND"
            assert robot.telemetry_stats.bad == 0
        assert transport.description == f"robot at {HOST} over UDP"
        assert transport.metadata() == {
            "source": "udp",
            "host": HOST,
            "address": HOST,
            "command_port": str(edge.command_port),
            "state_port": str(edge.state_port),
            "robot_model": "asimov_1",
            "robot_os_version": "0.2.3",
        }
    assert port_is_free(edge.state_port)  # closed with the session


async def test_a_velocity_goes_out_as_one_robot_command_datagram() -> None:
    async with (
        running_edge() as edge,
        feeding(edge),
        RobotSession(transport_for(edge)) as robot,
    ):
        named = await robot.send(codec.velocity(0.25, -0.1, 0.5))
        await until(lambda: len(edge.payloads) == 1)
    [command] = edge.commands()
    assert command.mode == vendor_common.CONTROL_MODE_MOVE
    assert command.command_control == vendor_common.COMMAND_CONTROL_POLICY
    assert command.WhichOneof("command_data") == "policy"
    assert (command.policy.vx, command.policy.vy) == pytest.approx((0.25, -0.1))
    assert command.policy.vyaw == pytest.approx(0.5)
    assert command.protocol_version == 1
    assert command.firmware_epoch_id == EPOCH
    assert command.sequence == named.sequence != 0


async def test_a_datagram_from_another_address_is_dropped_before_decoding() -> None:
    async with running_edge() as edge, feeding(edge):
        transport = transport_for(edge)
        async with RobotSession(transport) as robot:
            await robot.wait_for_telemetry(5.0)
            stranger = vendor_state.RobotState(
                sequence=2**31, firmware_epoch_id=99, joint_pos=[0.0] * 25, protocol_version=1
            )
            edge.send_raw(stranger.SerializeToString(), OTHER_HOST)
            edge.send_raw(b"\xff junk", OTHER_HOST)
            await until(lambda: transport.dropped_wrong_source == 2)
            await robot.wait_for(lambda f: f.sequence > FIRST_STATE_SEQUENCE + 5, 5.0, "more")
            assert robot.telemetry_stats.bad == 0  # never decoded
            assert robot.state_watch.restarts == 0
            assert robot.latest is not None and robot.latest.sequence < 2**31


async def test_a_wrong_joint_count_and_junk_from_the_robot_are_dropped() -> None:
    async with (
        running_edge() as edge,
        feeding(edge),
        RobotSession(transport_for(edge)) as robot,
    ):
        edge.send_raw(b"\xff\xff")
        edge.send_raw(edge.state(joint_pos=[0.0] * 24).SerializeToString())
        await until(lambda: robot.telemetry_stats.bad == 2)
        # Counted as undecodable, never delivered (test_session_sdk_state shows the session's side).
        assert robot.telemetry_stats.last_error == "RobotState with 24 joint positions, expected 25"


async def test_a_firmware_restart_is_counted_by_the_session() -> None:
    async with (
        running_edge() as edge,
        feeding(edge),
        RobotSession(transport_for(edge)) as robot,
    ):
        await robot.wait_for_telemetry(5.0)
        edge.epoch += 1
        await until(lambda: robot.state_watch.restarts == 1)
        assert "firmware_epoch_id" in robot.state_watch.last_restart


async def test_diag_reads_the_version_answer_as_system_info() -> None:
    async with (
        running_edge() as edge,
        feeding(edge),
        RobotSession(transport_for(edge)) as robot,
    ):
        info = await robot.system_info()
    assert info == {"robot_model": "asimov_1", "robot_os_version": "0.2.3"}


# ------------------------------------------------------------------ refusals
async def test_a_busy_state_port_is_lane_busy_and_sends_nothing() -> None:
    async with running_edge() as edge:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
            holder.bind((HOST, edge.state_port))
            with pytest.raises(LaneBusy) as caught:
                await RobotSession(transport_for(edge)).__aenter__()
        await no_datagram_arrives(edge)
        assert len(edge.version.requests) == 1  # the gate came first
    message = str(caught.value)
    assert caught.value.exit_code == 3
    assert message == (
        f"UDP port {edge.state_port} on this machine is held by another process (another "
        f"asimov or the vendor SDK receiving {HOST}'s state): only one receives the robot's "
        "state; `asimov stop` works beside it"
    )


async def test_no_state_is_robot_not_found_naming_this_machines_address() -> None:
    async with running_edge() as edge:
        transport = transport_for(edge, discovery_timeout=0.2)
        with pytest.raises(RobotNotFound) as caught:
            await transport.open(RobotSession(transport))
        await no_datagram_arrives(edge)
    assert caught.value.exit_code == 3
    assert str(caught.value) == (
        f"no state from {HOST} within 0.2 s; the edge sends state only to its udp-state-host: "
        f"set it to 127.0.0.1 (port {edge.state_port}) in the manager's Edge parameters, "
        "and check udp-control is on"
    )
    assert port_is_free(edge.state_port)


async def sending(edge: FakeEdge, payload: bytes, source: str = HOST) -> None:
    """`payload` every 20 ms until cancelled (a datagram before the bind is lost)."""
    while True:
        edge.send_raw(payload, source)
        await asyncio.sleep(0.02)


@asynccontextmanager
async def sending_during(
    edge: FakeEdge, *payloads: bytes, source: str = HOST
) -> AsyncIterator[None]:
    tasks = [asyncio.create_task(sending(edge, p, source)) for p in payloads]
    try:
        yield
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)


async def test_only_a_robot_state_of_25_joints_ends_the_discovery_wait() -> None:
    async with running_edge() as edge:
        transport = transport_for(edge, discovery_timeout=0.3)
        few_joints = edge.state(joint_pos=[0.0] * 12).SerializeToString()
        with pytest.raises(RobotNotFound) as caught:
            async with sending_during(edge, few_joints, b"\x0a\x05ab"):
                await transport.open(RobotSession(transport))
    assert re.search(
        r"within 0\.3 s \([0-9]+ datagram\(s\) from it were not RobotStates of 25 joints\);",
        str(caught.value),
    )


async def test_state_only_from_another_address_is_named_in_the_silence() -> None:
    async with running_edge() as edge:
        transport = transport_for(edge, discovery_timeout=0.3)
        with pytest.raises(RobotNotFound) as caught:
            async with sending_during(edge, edge.state().SerializeToString(), source=OTHER_HOST):
                await transport.open(RobotSession(transport))
    assert re.search(
        r"\([0-9]+ datagram\(s\) from other addresses were dropped: state must come from "
        r"127\.0\.0\.1\);",
        str(caught.value),
    )


@pytest.mark.parametrize(
    ("answer", "allow"),
    [
        (http_answer(document(os_version="0.2.2")), False),
        (http_answer(document(model="asimov_2")), False),
        (http_answer(b"not json"), True),  # the waiver never covers an unreadable answer
    ],
    ids=["0.2.2", "another model", "unreadable, waived"],
)
async def test_a_gate_refusal_opens_no_socket_and_sends_nothing(answer: bytes, allow: bool) -> None:
    async with running_edge(answer) as edge:
        with pytest.raises(UnsupportedRobot, match=r"nothing was sent$"):
            await RobotSession(transport_for(edge, allow_unsupported=allow)).__aenter__()
        await no_datagram_arrives(edge)
        assert port_is_free(edge.state_port)


async def test_allow_unsupported_waives_the_model_and_version_check() -> None:
    async with running_edge(http_answer(document(os_version="0.3.0"))) as edge, feeding(edge):
        transport = transport_for(edge, allow_unsupported=True)
        async with RobotSession(transport) as robot:
            await robot.send(codec.mode("STAND"))
            await until(lambda: len(edge.payloads) == 1)
    assert transport.metadata()["robot_os_version"] == "0.3.0"


async def test_a_refused_command_port_is_a_link_error_in_one_line() -> None:
    async with running_edge() as edge, feeding(edge):
        closed = free_udp_port()  # nothing listens: loopback answers ICMP port unreachable
        transport = transport_for(edge, command_port=closed)
        async with RobotSession(transport) as robot:
            with pytest.raises(LinkError) as caught:
                for _ in range(200):
                    await robot.send(codec.zero_velocity())
                    await asyncio.sleep(0.01)
    assert str(caught.value) == (
        f"{HOST} refused UDP commands on port {closed} (nothing listens there): check "
        "udp-control is on in the manager's Edge parameters"
    )


# ------------------------------------------------------------------ send only
async def test_a_send_only_transport_sends_epoch_0_without_binding_the_state_port() -> None:
    async with running_edge() as edge:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as dashboard:
            dashboard.bind((HOST, edge.state_port))  # a running receiver holds the port
            transport = transport_for(edge, receives_state=False, discovery_timeout=60.0)
            async with RobotSession(transport) as robot:
                assert not transport.receives_state
                await robot.stop()
                await until(lambda: len(edge.payloads) == 1)
        assert len(edge.version.requests) == 1  # the gate still runs
    [command] = edge.commands()
    assert command.firmware_epoch_id == 0
    assert command.mode == vendor_common.CONTROL_MODE_MOVE
    assert (command.policy.vx, command.policy.vy, command.policy.vyaw) == (0.0, 0.0, 0.0)
    assert command.protocol_version == 1
    assert "state_port" not in transport.metadata()


async def test_stop_tells_the_asimov_that_holds_the_state_port_and_no_one_else() -> None:
    async with running_edge() as edge, feeding(edge):
        async with RobotSession(transport_for(edge)) as driving:
            sender = RobotSession(transport_for(edge, receives_state=False))
            async with sender:
                sent = await sender.stop()
                assert await sender.broadcast_stop(sent.sequence)  # someone holds the port
            await until(lambda: driving.stop_count == 1)
            assert driving.last_stop is not None
            assert driving.last_stop.sender == "asimov stop on this machine"
            assert driving.last_stop.sequence == sent.sequence
            assert driving.telemetry_stats.bad == 0  # the notice never reached the decoder
        alone = RobotSession(transport_for(edge, receives_state=False))
        async with alone:
            assert not await alone.broadcast_stop(1)  # nobody holds the port: no one to tell


async def test_close_is_safe_twice_and_before_open() -> None:
    async with running_edge() as edge, feeding(edge):
        transport = transport_for(edge)
        await transport.close()
        async with RobotSession(transport):
            pass
        await transport.close()
        assert port_is_free(edge.state_port)
        with pytest.raises(LinkError, match="not connected"):
            await transport.send_command(b"\x08\x01")
