"""HybridTransport: UDP (the test edge of udp_edge.py) with the in-process link as the room.

The room is a real Transport (the in-process link's client); what its robot
end pushes stands for what the robot publishes in its LiveKit room, and what
the link's sink is told stands for what the LiveKit transport tells it.
"""

from __future__ import annotations

import asyncio
import logging
import socket
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import pytest
from test_udp_transport import feeding, port_is_free, transport_for
from udp_edge import FIRST_STATE_SEQUENCE, HOST, FakeEdge, running_edge, until

from asimov_cli.media.frames import AudioChunk, VideoFrame
from asimov_cli.session.errors import LinkError, ObserveOnly, UnsupportedRobot
from asimov_cli.session.notices import STOP_TOPIC, stop_notice
from asimov_cli.session.session import RobotSession
from asimov_cli.session.transport import Transport, TransportSink
from asimov_cli.transports.hybrid import HybridTransport
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire.protocols import WireProtocol

ROOM_INFO = '{"robot_model": "asimov_1", "robot_os_version": "0.2.5", "serial": "menlo-0001"}'


@asynccontextmanager
async def hybrid() -> AsyncIterator[tuple[RobotSession, HybridTransport, FakeEdge, InProcessLink]]:
    """An open session over UDP to a fed test edge, with an in-process room."""
    link = InProcessLink(WireProtocol.SDK)
    async with running_edge() as edge, feeding(edge):
        transport = HybridTransport(transport_for(edge), link.client)
        async with RobotSession(transport) as session:
            yield session, transport, edge, link


def room_sink(link: InProcessLink) -> TransportSink:
    """What the room was given to deliver to (the hybrid's wrapper)."""
    assert link.sink is not None
    return link.sink


async def test_state_comes_over_udp_and_the_rooms_is_dropped() -> None:
    async with hybrid() as (session, transport, _, link):
        room_state = pb.EdgeTelemetry(sequence=2**31).SerializeToString()
        assert link.robot.push_telemetry(room_state)
        await until(lambda: transport.room_telemetry_dropped == 1)
        frame = await session.wait_for(
            lambda f: f.sequence > FIRST_STATE_SEQUENCE + 2, 5.0, "UDP state"
        )
        assert frame.sequence < 2**31
        assert session.telemetry_stats.bad == 0
        assert transport.protocol is WireProtocol.SDK
        assert transport.receives_state


async def test_commands_go_over_udp_and_notices_come_from_the_room() -> None:
    async with hybrid() as (session, _, edge, link):
        sent = await session.send(codec.velocity(0.2))
        await until(lambda: len(edge.payloads) == 1)
        assert edge.commands()[0].sequence == sent.sequence
        room_sink(link).on_notice(STOP_TOPIC, stop_notice(sent.sequence, 1), "sdk-c1-other")
        assert session.stop_count == 1
        assert session.last_stop is not None and session.last_stop.sender == "sdk-c1-other"


async def test_events_from_the_room_pass() -> None:
    async with hybrid() as (session, _, _, link):
        stream = session.events()
        first = asyncio.ensure_future(anext(stream))
        await until(lambda: session.readers() == 1)
        event = pb.EdgeEvent(timestamp_us=5)
        event.error.code = "E_TEST"
        room_sink(link).on_event(event.SerializeToString(), 7)
        got = await asyncio.wait_for(first, 5.0)
        await stream.aclose()
    assert got.received_us == 7
    assert got.message.error.code == "E_TEST"


async def test_a_lost_room_leaves_driving_alone_and_says_so(
    caplog: pytest.LogCaptureFixture,
) -> None:
    async with hybrid() as (session, transport, edge, link):
        with caplog.at_level(logging.WARNING, logger="asimov_cli.transports.hybrid"):
            room_sink(link).on_link_lost(LinkError("robot sdk-robot left the room\x1b[2J"))
        assert transport.room_lost
        assert not session.is_lost
        await session.send(codec.zero_velocity())
        await until(lambda: len(edge.payloads) == 1)
        assert await session.broadcast_stop(1) is False
        await session.wait_for(lambda f: f.sequence > FIRST_STATE_SEQUENCE + 2, 5.0, "state")
    [record] = caplog.records
    assert record.getMessage() == (
        "the room the built-in simulated robot was lost (robot sdk-robot left the room\\x1b[2J): "
        "driving goes on over UDP; camera, microphone and speaker are gone"
    )


async def test_a_room_that_drops_out_is_a_warning_not_an_interruption(
    caplog: pytest.LogCaptureFixture,
) -> None:
    async with hybrid() as (session, transport, _, link):
        with caplog.at_level(logging.WARNING, logger="asimov_cli.transports.hybrid"):
            room_sink(link).on_link_interrupted("reconnecting to the LiveKit server")
        assert session.interruption_count == 0  # a running motion goes on
        assert transport.room_interruptions == 1 and not transport.room_lost
    [record] = caplog.records
    assert record.getMessage().endswith(
        "dropped (reconnecting to the LiveKit server): driving goes on over UDP; camera, "
        "microphone and speaker are gone until it is back"
    )


async def test_system_info_is_the_rooms_and_else_the_version_answer() -> None:
    async with hybrid() as (session, transport, _, link):
        assert await session.system_info() == {
            "robot_model": "asimov_1",
            "robot_os_version": "0.2.3",
        }  # the in-process room has no RPC: UDP's /api/version answer
        link.system_info = lambda: ROOM_INFO
        info = await session.system_info()
        assert info is not None and info["serial"] == "menlo-0001"

        def failing() -> str:
            raise LinkError("edge.getSystemInfo timed out")

        link.system_info = failing
        info = await session.system_info()
        assert info is not None and info["robot_os_version"] == "0.2.3"
        transport.room_lost = True
        link.system_info = lambda: ROOM_INFO
        info = await session.system_info()
        assert info is not None and "serial" not in info


async def test_what_a_hybrid_link_says_of_itself() -> None:
    async with hybrid() as (_, transport, edge, _):
        assert transport.description == (
            f"robot at {HOST} over UDP, with the built-in simulated robot for media"
        )
        assert not transport.watch_only and not transport.room_watch_only
        assert not transport.commands_track
        about = transport.metadata()
    assert about["source"] == "hybrid"
    assert about["host"] == HOST and about["state_port"] == str(edge.state_port)
    assert about["robot_os_version"] == "0.2.3"
    assert about["room_source"] == "sim" and about["room_robot_identity"] == "sim"


class _RefusingRoom(Transport):
    """A room that cannot be joined (a LiveKit server that refuses the token)."""

    def __init__(self) -> None:
        self.closed = 0

    async def open(self, sink: TransportSink) -> None:
        raise LinkError("the LiveKit server refused the token")

    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        raise AssertionError("commands go over UDP")

    async def close(self) -> None:
        self.closed += 1

    @property
    def description(self) -> str:
        return "room robot-menlo-0001"


async def test_a_room_that_fails_to_open_closes_udp_and_ends_the_command() -> None:
    async with running_edge() as edge, feeding(edge):
        room = _RefusingRoom()
        transport = HybridTransport(transport_for(edge), room)
        with pytest.raises(LinkError, match="refused the token"):
            await RobotSession(transport).__aenter__()
        assert port_is_free(edge.state_port)  # UDP let go of the state port
        assert edge.payloads == []
        assert transport.udp.version is not None  # UDP opened first, gated
        await transport.close()  # safe after a failed open
    assert room.closed == 1


async def test_udp_opens_first_so_a_busy_state_port_never_joins_the_room() -> None:
    async with running_edge() as edge:
        link = InProcessLink(WireProtocol.SDK)
        transport = HybridTransport(transport_for(edge), link.client)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
            holder.bind((HOST, edge.state_port))
            with pytest.raises(LinkError, match="held by another process"):
                await RobotSession(transport).__aenter__()
        assert link.sink is None  # the room was never opened


async def test_signing_in_waits_for_udp_so_a_refused_gate_never_asks_the_manager() -> None:
    asked: list[bool] = []
    link = InProcessLink(WireProtocol.SDK)

    async def sign_in() -> Transport:
        asked.append(transport.udp.version is not None)  # the gate read the version first
        return link.client

    async with running_edge() as edge, feeding(edge):
        transport = HybridTransport(transport_for(edge), sign_in=sign_in)
        assert transport.description.endswith("with its room for media")
        async with RobotSession(transport):
            assert asked == [True]
            assert transport.room is link.client
    other = b'{"robot_model": "asimov_2", "robot_os_version": "0.2.5"}'
    async with running_edge(other) as edge:
        transport = HybridTransport(transport_for(edge), sign_in=sign_in)
        with pytest.raises(UnsupportedRobot, match="asimov_2"):
            await RobotSession(transport).__aenter__()
    assert asked == [True]  # the manager was not asked for the refused robot


# ---------------------------------------------------------------------- media
async def test_media_is_the_rooms_once_it_is_open_and_none_on_udp() -> None:
    link = InProcessLink(WireProtocol.SDK)
    async with running_edge() as edge, feeding(edge):
        transport = HybridTransport(transport_for(edge), link.client)
        assert transport.media is None  # the room is not open yet
        assert transport.udp.media is None  # UDP carries no media
        async with RobotSession(transport):
            media = transport.media
            assert media is not None
            camera = await link.robot.media.open_camera("camera", 4, 2)
            frames: list[VideoFrame] = []
            watching = await media.watch_camera(frames.append, camera="camera")
            camera.push(bytes(range(24)), 4, 2)
            await until(lambda: len(frames) == 1)
            assert media.cameras() == ["camera"] and frames[0].rgb == bytes(range(24))
            await watching.close()
            heard: list[AudioChunk] = []
            link.robot.media.on_speaker(heard.append, lambda track: None)
            speaker = await media.open_speaker(16000, 1)
            await speaker.play(bytes(320))
            await until(lambda: len(heard) == 1)
            await speaker.close()


async def test_a_room_that_may_only_watch_refuses_the_speaker_and_sends_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    link = InProcessLink(WireProtocol.SDK)
    monkeypatch.setattr(type(link.client), "watch_only", property(lambda self: True))
    heard: list[AudioChunk] = []
    link.robot.media.on_speaker(heard.append, lambda track: None)
    async with running_edge() as edge, feeding(edge):
        transport = HybridTransport(transport_for(edge), link.client)
        async with RobotSession(transport):
            assert transport.room_watch_only and not transport.watch_only
            media = transport.media
            assert media is not None
            with pytest.raises(ObserveOnly, match="needs a control credential"):
                await media.open_speaker(16000, 1)
    assert heard == []
