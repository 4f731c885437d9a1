"""RobotSession over a fake transport: what crossed the wire, what readers saw, how it ended.

The fake records every command payload and lets a test call the session's sink
methods with encoded protobuf bytes; clocks are injected so freshness and
timestamps are exact.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import AsyncIterator

import pytest

from asimov_cli.model.joints import JOINT_INDEX, JointLimitError, merged_limits
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import EventFrame, LinkHealth, TelemetryFrame
from asimov_cli.session.errors import LinkError, NotReached, RobotLeft
from asimov_cli.session.session import RobotSession
from asimov_cli.session.transport import Transport, TransportSink
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire.codec import CommandError

TIMEOUT = 10.0
T0_US = 1_700_000_000_000_000


class FakeTransport(Transport):
    """Records command payloads; `deliver_*` plays the robot's side into the session's sink."""

    def __init__(self) -> None:
        self.payloads: list[bytes] = []
        self.sink: TransportSink | None = None
        self.closes = 0

    async def open(self, sink: TransportSink) -> None:
        self.sink = sink

    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        self.payloads.append(payload)

    async def close(self) -> None:
        self.closes += 1

    @property
    def description(self) -> str:
        return "fake"

    def commands(self) -> list[pb.CloudCommand]:
        decoded = [codec.decode_command(p) for p in self.payloads]
        assert all(c is not None for c in decoded)
        return [c for c in decoded if c is not None]

    def deliver_telemetry(
        self, payload: bytes | pb.EdgeTelemetry, received_us: int = T0_US
    ) -> None:
        assert self.sink is not None, "session did not open the transport"
        raw = payload if isinstance(payload, bytes) else payload.SerializeToString()
        self.sink.on_telemetry(raw, received_us)

    def deliver_event(self, message: pb.EdgeEvent, received_us: int = T0_US) -> None:
        assert self.sink is not None, "session did not open the transport"
        self.sink.on_event(message.SerializeToString(), received_us)

    def lose_link(self, error: Exception) -> None:
        assert self.sink is not None, "session did not open the transport"
        self.sink.on_link_lost(error)


class FakeMonotonic:
    """A monotonic clock that only moves when the test says so."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


class FakeWallClock:
    """Microsecond wall clock: T0, T0+1000, T0+2000, ... one tick per reading."""

    def __init__(self) -> None:
        self.readings: list[int] = []

    def __call__(self) -> int:
        value = T0_US + 1000 * len(self.readings)
        self.readings.append(value)
        return value


def frame(sequence: int, fw_mode: int = pb.FW_MODE_STAND) -> pb.EdgeTelemetry:
    return pb.EdgeTelemetry(timestamp_us=T0_US + sequence, sequence=sequence, fw_mode=fw_mode)  # type: ignore[arg-type]


def make(**kwargs: object) -> tuple[RobotSession, FakeTransport, FakeMonotonic, FakeWallClock]:
    transport = FakeTransport()
    mono = FakeMonotonic()
    wall = FakeWallClock()
    session = RobotSession(transport, monotonic=mono, clock_us=wall, **kwargs)  # type: ignore[arg-type]
    return session, transport, mono, wall


async def take(stream: AsyncIterator[TelemetryFrame], count: int) -> list[int]:
    sequences: list[int] = []
    async with asyncio.timeout(TIMEOUT):
        async for item in stream:
            sequences.append(item.sequence)
            if len(sequences) == count:
                break
    return sequences


def positions(**targets: float) -> list[float]:
    values = [0.0] * 25
    values[JOINT_INDEX["L_Knee"]] = 0.5  # inside 0.00..1.50
    for name, value in targets.items():
        values[JOINT_INDEX[name]] = value
    return values


def trajectory(**segment: object) -> pb.TrajectoryRequest:
    seg = pb.JointSegment(**segment)  # type: ignore[arg-type]
    return pb.TrajectoryRequest(full=pb.FullTrajectory(segments=[seg]))


# ---------------------------------------------------------------- send()
async def test_send_wraps_each_body_in_the_next_envelope() -> None:
    session, transport, _, wall = make()
    bodies: list[codec.CommandBody] = [
        codec.velocity(vx=0.3, vyaw=-0.5),
        codec.mode("DAMP"),
        codec.stored_trajectory("wave"),
    ]
    async with session:
        returned = [await session.send(body) for body in bodies]
    crossed = transport.commands()
    # Clock-seeded: the first is the wall clock in 10 ms units, then one up per command.
    first = T0_US // 10_000 & 0xFFFFFFFF
    assert [c.sequence for c in crossed] == [first, first + 1, first + 2]
    assert [c.timestamp_us for c in crossed] == wall.readings == [T0_US, T0_US + 1000, T0_US + 2000]
    assert crossed[0].velocity == bodies[0] and crossed[0].WhichOneof("command") == "velocity"
    assert crossed[1].mode.mode == pb.MODE_DAMP and crossed[1].WhichOneof("command") == "mode"
    assert crossed[2].trajectory.id == "wave"
    assert list(session.sent) == crossed == returned


async def test_stop_sends_a_zero_velocity() -> None:
    session, transport, _, _ = make()
    async with session:
        await session.stop()
    (command,) = transport.commands()
    assert command.WhichOneof("command") == "velocity"
    assert (command.velocity.vx, command.velocity.vy, command.velocity.vyaw) == (0.0, 0.0, 0.0)


REFUSED: dict[str, codec.CommandBody] = {
    "vx over 2 m/s": pb.VelocityCommand(vx=2.5),
    "vy nan": pb.VelocityCommand(vy=math.nan),
    "vyaw -inf": pb.VelocityCommand(vyaw=-math.inf),
    "mode 7": pb.ModeCommand(mode=7),  # type: ignore[arg-type]
    "24 positions": trajectory(positions=[0.0] * 24),
    "kp of 3": trajectory(positions=positions(), kp=[10.0] * 3),
    "kd 6": trajectory(positions=positions(), kd=[6.0] * 25),
    "no id nor full": pb.TrajectoryRequest(upper_only=True),
    "empty id": pb.TrajectoryRequest(id=""),
}


@pytest.mark.parametrize("body", REFUSED.values(), ids=REFUSED.keys())
async def test_send_refuses_a_bad_body_and_sends_nothing(body: codec.CommandBody) -> None:
    session, transport, _, _ = make()
    async with session:
        with pytest.raises(CommandError):
            await session.send(body)
        assert transport.payloads == [] and list(session.sent) == []
        # The refused body did not use up a sequence number.
        await session.send(codec.zero_velocity())
    assert [c.sequence for c in transport.commands()] == [T0_US // 10_000 & 0xFFFFFFFF]


async def test_send_refuses_a_target_outside_a_known_joint_limit() -> None:
    session, transport, _, _ = make()
    async with session:
        with pytest.raises(JointLimitError, match="L_Knee"):
            await session.send(trajectory(positions=positions(L_Knee=-0.5)))
    assert transport.payloads == []


async def test_user_joint_limits_let_the_same_target_through() -> None:
    limits = merged_limits({"L_Knee": (-1.0, 1.5)})
    session, transport, _, _ = make(joint_limits=limits)
    async with session:
        await session.send(trajectory(positions=positions(L_Knee=-0.5)))
    (command,) = transport.commands()
    assert command.trajectory.full.segments[0].positions[3] == pytest.approx(-0.5)


# ----------------------------------------------------------- telemetry()
async def test_every_reader_gets_every_frame() -> None:
    session, transport, _, _ = make()
    async with session:
        first = asyncio.create_task(take(session.telemetry(), 5))
        second = asyncio.create_task(take(session.telemetry(), 5))
        await asyncio.sleep(0)  # both readers subscribe
        for seq in range(1, 6):
            transport.deliver_telemetry(frame(seq))
            await asyncio.sleep(0)
        assert await first == await second == [1, 2, 3, 4, 5]


async def test_a_slow_reader_loses_its_oldest_frames_not_the_newest() -> None:
    session, transport, _, _ = make()
    async with session:
        stream = session.telemetry()
        pending = asyncio.ensure_future(anext(stream))
        await asyncio.sleep(0)  # subscribed and waiting, then never scheduled while frames pour in
        for seq in range(1, 101):
            transport.deliver_telemetry(frame(seq))
        first = await asyncio.wait_for(pending, TIMEOUT)
        rest = await take(stream, 63)
        await stream.aclose()  # type: ignore[attr-defined]
    assert [first.sequence, *rest] == list(range(37, 101))


async def test_undecodable_frames_are_counted_not_delivered() -> None:
    session, transport, _, _ = make()
    async with session:
        reader = asyncio.create_task(take(session.telemetry(), 2))
        await asyncio.sleep(0)
        transport.deliver_telemetry(frame(1))
        transport.deliver_telemetry(b"")
        transport.deliver_telemetry(b"\x0a\xff")
        transport.deliver_telemetry(frame(2))
        assert await reader == [1, 2]
        stats = session.telemetry_stats
        assert (stats.ok, stats.empty, stats.malformed) == (2, 1, 1)
        transport.deliver_telemetry(b"\x0a\xff")
        assert session.latest is not None and session.latest.sequence == 2


# ---------------------------------------------------------------- health
async def test_health_goes_waiting_fresh_stale_lost() -> None:
    session, transport, mono, _ = make(stale_after=0.5, lost_after=2.0)
    seen: list[LinkHealth] = []
    async with session:
        seen.append(session.health)
        assert session.age_s is None
        transport.deliver_telemetry(frame(1))
        seen.append(session.health)
        mono.now += 0.5  # exactly stale_after: still fresh
        seen.append(session.health)
        mono.now += 0.01
        seen.append(session.health)
        mono.now += 1.5
        seen.append(session.health)
        assert session.age_s == pytest.approx(2.01)
        transport.deliver_telemetry(frame(2))
        seen.append(session.health)
    assert seen == [
        LinkHealth.WAITING,
        LinkHealth.FRESH,
        LinkHealth.FRESH,
        LinkHealth.STALE,
        LinkHealth.LOST,
        LinkHealth.FRESH,
    ]


# ---------------------------------------------------------- link lost
async def test_link_lost_reaches_readers_senders_and_waiters() -> None:
    session, transport, _, _ = make()
    error = RobotLeft("robot-1 left the room")
    async with session:
        telemetry = asyncio.create_task(take(session.telemetry(), 10))
        events: asyncio.Future[EventFrame] = asyncio.ensure_future(anext(session.events()))
        waiter = asyncio.create_task(session.wait_for_mode(RobotMode.MOVE, timeout=TIMEOUT))
        await asyncio.sleep(0)
        transport.deliver_telemetry(frame(1))
        transport.lose_link(error)
        for task in (telemetry, events, waiter):
            with pytest.raises(RobotLeft) as raised:
                await asyncio.wait_for(task, TIMEOUT)
            assert raised.value is error
        with pytest.raises(RobotLeft):
            await session.send(codec.zero_velocity())
        with pytest.raises(RobotLeft):
            await session.wait_for_mode(RobotMode.STAND, timeout=TIMEOUT)
    assert transport.payloads == []


# ---------------------------------------------------------------- close
async def test_close_ends_active_streams_and_is_safe_twice() -> None:
    session, transport, _, _ = make()
    async with session:
        telemetry = asyncio.create_task(take(session.telemetry(), 10))
        events_stream = session.events()
        event = asyncio.ensure_future(anext(events_stream))
        await asyncio.sleep(0)
        transport.deliver_telemetry(frame(1))
        transport.deliver_event(pb.EdgeEvent(sequence=7, error=pb.EdgeError(code="E1")))
        got = await asyncio.wait_for(event, TIMEOUT)
        assert got.kind == "error" and got.message.sequence == 7
        ending = asyncio.ensure_future(anext(events_stream))
        await asyncio.sleep(0)
        await session.close()
        await session.close()
        assert await asyncio.wait_for(telemetry, TIMEOUT) == [1]
        with pytest.raises(StopAsyncIteration):
            await asyncio.wait_for(ending, TIMEOUT)
    assert transport.closes >= 1


# --------------------------------------------------------- wait_for_mode
async def test_wait_for_mode_returns_on_the_frame_that_reports_it() -> None:
    session, transport, _, _ = make()

    async def robot() -> None:
        await asyncio.sleep(0)
        transport.deliver_telemetry(frame(1, pb.FW_MODE_STAND))
        await asyncio.sleep(0)
        transport.deliver_telemetry(frame(2, pb.FW_MODE_MOVE))

    async with session:
        feeder = asyncio.create_task(robot())
        reached = await asyncio.wait_for(session.wait_for_mode(RobotMode.MOVE, TIMEOUT), TIMEOUT)
        await feeder
    assert reached.sequence == 2 and reached.mode is RobotMode.MOVE


async def test_wait_for_mode_names_the_mode_and_the_last_seen_one_when_it_never_comes() -> None:
    transport = FakeTransport()
    async with RobotSession(transport) as session:  # real clocks: the timeout must elapse
        transport.deliver_telemetry(frame(1, pb.FW_MODE_STAND))
        with pytest.raises(NotReached) as raised:
            await asyncio.wait_for(session.wait_for_mode(RobotMode.MOVE, 0.3), TIMEOUT)
    assert "MOVE" in str(raised.value) and "last seen STAND" in str(raised.value)
    assert raised.value.exit_code == 3


async def test_firmware_damp_zero_is_damp_not_the_command_enums_stand() -> None:
    session, transport, _, _ = make()
    async with session:
        transport.deliver_telemetry(frame(1, pb.FW_MODE_DAMP))
        assert int(pb.FW_MODE_DAMP) == int(pb.MODE_STAND) == 0  # the trap this test guards
        reached = await asyncio.wait_for(session.wait_for_mode(RobotMode.DAMP, TIMEOUT), TIMEOUT)
    assert reached.mode is RobotMode.DAMP


async def test_after_close_nothing_is_sent_and_no_stream_starts() -> None:
    transport = FakeTransport()
    session = RobotSession(transport)
    await session.__aenter__()
    await session.close()
    with pytest.raises(LinkError, match="closed"):
        await session.send(codec.zero_velocity())
    with pytest.raises(LinkError, match="closed"):
        await anext(session.telemetry())
    assert transport.payloads == []


async def test_a_target_exactly_at_a_published_limit_survives_float32_rounding() -> None:
    transport = FakeTransport()
    positions = [0.0] * 25
    positions[JOINT_INDEX["L_Elbow"]] = 2.4435  # arrives as 2.4435000419... on the wire
    positions[JOINT_INDEX["R_Elbow"]] = -2.4435
    async with RobotSession(transport) as session:
        await session.send(codec.full_trajectory([codec.joint_segment(positions)]))
    assert len(transport.payloads) == 1
