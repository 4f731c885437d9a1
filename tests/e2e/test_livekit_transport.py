"""The LiveKit transport against a real livekit-server: what crosses the wire, and each failure.

The robot side is the simulator (`SimRunner`) over `LiveKitRobotEndpoint`, a
participant in the same room; the client is a `RobotSession` over
`LiveKitTransport`. Timeouts are generous bounds, never assertions.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager

import harness
import pytest

from asimov_cli.model.joints import JOINT_INDEX
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.session.errors import (
    AuthError,
    LinkError,
    NotReached,
    RobotLeft,
    RobotNotFound,
    ServerUnreachable,
    UsageError,
)
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import ReceivedCommand, SimConfig, SimRobot, SimRunner
from asimov_cli.transports.livekit import (
    LiveKitRobotEndpoint,
    LiveKitTransport,
    default_identity,
    mint_token,
)
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

ROBOT = "robot-sim"
BOUND_S = 20.0  # an upper bound for anything to arrive; not a latency claim


def client_token(server: harness.LiveKitServer, room: str, identity: str = "") -> str:
    return mint_token(server.api_key, server.api_secret, room, identity or default_identity())


def transport(server: harness.LiveKitServer, room: str, **kwargs: float | str) -> LiveKitTransport:
    kwargs.setdefault("discovery_timeout", 10.0)
    return LiveKitTransport(server.url, client_token(server, room), **kwargs)  # type: ignore[arg-type]


@asynccontextmanager
async def sim_robot(
    server: harness.LiveKitServer, room: str, config: SimConfig | None = None
) -> AsyncIterator[SimRunner]:
    """A simulated robot in `room` as participant ROBOT."""
    token = mint_token(server.api_key, server.api_secret, room, ROBOT, robot=True)
    runner = SimRunner(SimRobot(config), LiveKitRobotEndpoint(server.url, token))
    async with runner:
        yield runner


async def frames(session: RobotSession, count: int) -> list[TelemetryFrame]:
    """The next `count` telemetry frames."""

    async def take() -> list[TelemetryFrame]:
        got: list[TelemetryFrame] = []
        async for frame in session.telemetry():
            got.append(frame)
            if len(got) == count:
                break
        return got

    return await asyncio.wait_for(take(), BOUND_S)


async def until(predicate: Callable[[], bool], what: str) -> None:
    """Poll `predicate` until it holds (bounded)."""
    for _ in range(int(BOUND_S / 0.05)):
        if predicate():
            return
        await asyncio.sleep(0.05)
    raise AssertionError(f"{what} did not happen within {BOUND_S:g} s")


def command_for(runner: SimRunner, sequence: int) -> ReceivedCommand | None:
    return next((c for c in runner.robot.commands if c.command.sequence == sequence), None)


# ------------------------------------------------------------------ telemetry
@pytest.mark.livekit
@pytest.mark.parametrize("robot_first", [True, False], ids=["robot-first", "client-first"])
async def test_telemetry_arrives_in_order_with_25_joints(
    livekit: harness.LiveKitServer, room_name: str, robot_first: bool
) -> None:
    link = transport(livekit, room_name)
    if robot_first:
        async with sim_robot(livekit, room_name), RobotSession(link) as session:
            got = await frames(session, 5)
    else:
        session = RobotSession(link)
        opening = asyncio.create_task(session.__aenter__())
        joined = lambda: link._room is not None and link._room.isconnected()  # noqa: E731
        await until(joined, "the client joining")  # it is in the room, waiting for a robot
        async with sim_robot(livekit, room_name):
            await asyncio.wait_for(opening, BOUND_S)
            try:
                got = await frames(session, 5)
            finally:
                await session.close()
    assert link.robot == ROBOT
    sequences = [f.sequence for f in got]
    assert sequences == sorted(sequences) and len(set(sequences)) == 5
    assert all(len(f.message.joint_pos) == 25 for f in got)
    assert all(len(f.message.joint_temp) == 25 for f in got)
    assert got[-1].mode is RobotMode.STAND


# ------------------------------------------------------------------- commands
@pytest.mark.livekit
async def test_commands_arrive_byte_exact(livekit: harness.LiveKitServer, room_name: str) -> None:
    async with (
        sim_robot(livekit, room_name) as runner,
        RobotSession(transport(livekit, room_name)) as session,
    ):
        walk = await session.send(codec.velocity(vx=0.3, vy=-0.1, vyaw=0.25))
        # Legs at zero (inside every published leg limit), arms bent within theirs.
        positions = [0.0] * 25
        for name, value in (("L_Shoulder_Roll", -0.1), ("L_Elbow", 0.3), ("R_Shoulder_Roll", 0.1)):
            positions[JOINT_INDEX[name]] = value
        positions[JOINT_INDEX["R_Elbow"]] = -0.3
        pose = codec.joint_segment(positions, kp=[40.0] * 25, kd=[1.0] * 25)
        arms = await session.send(codec.full_trajectory([pose, pose], upper_only=True))
        damp = await session.send(codec.mode("DAMP"))
        await until(lambda: command_for(runner, damp.sequence) is not None, "the DAMP command")

        for sent in (walk, arms, damp):
            received = command_for(runner, sent.sequence)
            assert received is not None
            assert received.payload == sent.SerializeToString()
            assert received.command.timestamp_us == sent.timestamp_us
        # Clock-seeded: rising, each at least the clock (10 ms units) when it was sent.
        sequences = [c.command.sequence for c in runner.robot.commands]
        assert sequences == [walk.sequence, arms.sequence, damp.sequence]
        assert sequences == sorted(set(sequences))
        assert all(c.sequence >= c.timestamp_us // 10_000 & 0xFFFFFFFF for c in (walk, arms, damp))
        got_walk = command_for(runner, walk.sequence)
        assert got_walk is not None and got_walk.kind == "velocity"
        assert got_walk.command.velocity.vx == pytest.approx(0.3)
        assert got_walk.command.velocity.vyaw == pytest.approx(0.25)
        got_arms = command_for(runner, arms.sequence)
        assert got_arms is not None and got_arms.command.trajectory.upper_only
        assert len(got_arms.command.trajectory.full.segments[1].positions) == 25
        got_damp = command_for(runner, damp.sequence)
        assert got_damp is not None and got_damp.command.mode.mode == pb.MODE_DAMP
        # ... and the robot's state comes back over telemetry.
        await session.wait_for_mode(RobotMode.DAMP, timeout=BOUND_S)


@pytest.mark.livekit
async def test_oversized_command_is_refused_before_sending(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    link = transport(livekit, room_name)
    async with sim_robot(livekit, room_name) as runner, RobotSession(link) as session:
        with pytest.raises(UsageError, match="over the 15360-byte"):
            await link.send_command(b"\x08" * (15 * 1024 + 1))
        stand = await session.send(codec.mode("STAND"))
        await until(lambda: command_for(runner, stand.sequence) is not None, "the STAND command")
        assert [c.payload for c in runner.robot.commands] == [stand.SerializeToString()]
        assert runner.robot.undecodable == 0


# --------------------------------------------------------------------- events
@pytest.mark.livekit
async def test_system_events_arrive(livekit: harness.LiveKitServer, room_name: str) -> None:
    async with (
        sim_robot(livekit, room_name) as runner,
        RobotSession(transport(livekit, room_name)) as session,
    ):
        events = session.events()
        runner.robot.inject_error(pb.SUBSYSTEM_CAMERA, "CAMERA_OPEN_FAILED", "no /dev/video0")
        kinds: set[str] = set()

        async def collect() -> None:
            async for event in events:
                kinds.add(event.kind)
                if event.kind == "error":
                    assert event.message.error.code == "CAMERA_OPEN_FAILED"
                    assert event.message.error.subsystem == pb.SUBSYSTEM_CAMERA
                if {"error", "diagnostics"} <= kinds:
                    return

        await asyncio.wait_for(collect(), BOUND_S)
        assert session.event_stats.bad == 0


# ------------------------------------------------------------ robot lifecycle
@pytest.mark.livekit
async def test_robot_restart_resumes_telemetry(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    first = sim_robot(livekit, room_name)
    await first.__aenter__()
    async with RobotSession(transport(livekit, room_name, rejoin_timeout=30.0)) as session:
        try:
            before = await frames(session, 3)
        finally:
            await first.__aexit__(None, None, None)
        # A new robot process: same identity, fresh state, starting in DAMP.
        async with sim_robot(livekit, room_name, SimConfig(start_mode=RobotMode.DAMP)) as runner:
            after = await session.wait_for_mode(RobotMode.DAMP, timeout=BOUND_S)
            stand = await session.send(codec.mode("STAND"))
            await until(lambda: command_for(runner, stand.sequence) is not None, "STAND")
    assert before[-1].mode is RobotMode.STAND
    assert after.mode is RobotMode.DAMP


@pytest.mark.livekit
async def test_robot_replaced_by_same_identity_keeps_telemetry(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    link = transport(livekit, room_name, rejoin_timeout=30.0)
    async with sim_robot(livekit, room_name), RobotSession(link) as session:
        await frames(session, 2)
        # The new process joins before the old one has left (a crash and restart).
        async with sim_robot(livekit, room_name, SimConfig(start_mode=RobotMode.DAMP)):
            await session.wait_for_mode(RobotMode.DAMP, timeout=BOUND_S)


@pytest.mark.livekit
async def test_robot_leaving_raises_robot_left(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    robot = sim_robot(livekit, room_name)
    await robot.__aenter__()
    async with RobotSession(transport(livekit, room_name, rejoin_timeout=1.0)) as session:
        try:
            await frames(session, 2)
        finally:
            await robot.__aexit__(None, None, None)
        with pytest.raises(RobotLeft, match=rf"robot {ROBOT} left room {room_name}"):
            await frames(session, 1000)
        with pytest.raises(RobotLeft):
            await session.send(codec.zero_velocity())


@pytest.mark.livekit
@pytest.mark.parametrize("side", ["robot", "client"])
async def test_full_reconnect_of_either_side_keeps_the_link(
    livekit: harness.LiveKitServer, room_name: str, side: str
) -> None:
    from livekit import rtc

    link = transport(livekit, room_name, rejoin_timeout=30.0)
    async with sim_robot(livekit, room_name) as runner, RobotSession(link) as session:
        await frames(session, 2)
        endpoint = runner.endpoint
        assert isinstance(endpoint, LiveKitRobotEndpoint)
        room = endpoint._room if side == "robot" else link._room
        assert room is not None
        # The SDK rebuilds its connection and republishes the data track.
        await room.simulate_scenario(rtc.SimulateScenarioKind.SIMULATE_FULL_RECONNECT)
        # A command sent while the robot is away is refused (LinkError) or, in
        # the instant before its leaving is seen, lost; so a user would retry.
        for _ in range(10):
            try:
                await session.send(codec.mode("DAMP"))
                await session.wait_for_mode(RobotMode.DAMP, timeout=2.0)
                break
            except (LinkError, NotReached):
                await asyncio.sleep(0.5)
        assert session.latest is not None and session.latest.mode is RobotMode.DAMP
        assert any(c.kind == "mode" for c in runner.robot.commands)
        await frames(session, 5)


@pytest.mark.livekit
@pytest.mark.filterwarnings("ignore:The HMAC key is:UserWarning")  # the dev secret is short
async def test_client_removed_by_server_ends_the_streams(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    from livekit import api

    identity = default_identity()
    link = LiveKitTransport(livekit.url, client_token(livekit, room_name, identity))
    async with sim_robot(livekit, room_name), RobotSession(link) as session:
        await frames(session, 2)
        http_url = livekit.url.replace("ws://", "http://")
        async with api.LiveKitAPI(http_url, livekit.api_key, livekit.api_secret) as server_api:
            await server_api.room.remove_participant(
                api.RoomParticipantIdentity(room=room_name, identity=identity)
            )
        with pytest.raises(
            LinkError, match=f"disconnected from the LiveKit server at {livekit.url}"
        ):
            await frames(session, 1000)


# ------------------------------------------------------------------- failures
@pytest.mark.livekit
async def test_room_without_robot_is_robot_not_found(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    async with sim_robot(livekit, f"{room_name}-other"):
        link = transport(livekit, room_name, discovery_timeout=1.5)
        with pytest.raises(RobotNotFound, match=rf"no robot in room {room_name}\b") as raised:
            await asyncio.wait_for(RobotSession(link).__aenter__(), BOUND_S)
    assert "within 1.5 s; participants seen: none" in str(raised.value)


@pytest.mark.livekit
async def test_named_robot_absent_lists_participants(
    livekit: harness.LiveKitServer, room_name: str
) -> None:
    async with sim_robot(livekit, room_name):
        link = transport(livekit, room_name, robot_identity="robot-other", discovery_timeout=1.5)
        with pytest.raises(RobotNotFound, match=rf"participants seen: {ROBOT}"):
            await asyncio.wait_for(RobotSession(link).__aenter__(), BOUND_S)


@pytest.mark.livekit
async def test_token_signed_with_wrong_secret_is_auth_error(
    livekit: harness.LiveKitServer, room_name: str, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.WARNING, logger="livekit")  # the CLI's default hides it
    forged = mint_token(livekit.api_key, "not-the-secret", room_name, default_identity())
    link = LiveKitTransport(livekit.url, forged, connect_timeout=10.0)
    with pytest.raises(AuthError, match="rejected the token") as raised:
        await asyncio.wait_for(RobotSession(link).__aenter__(), BOUND_S)
    assert forged not in str(raised.value)
    assert "401" in caplog.text  # the SDK logged the refusal ...
    assert forged not in caplog.text  # ... without the token
    assert "401 Unauthorized" in str(raised.value)


@pytest.mark.livekit
async def test_server_down_is_server_unreachable(livekit: harness.LiveKitServer) -> None:
    link = LiveKitTransport(livekit.dead_url, client_token(livekit, "any"), connect_timeout=3.0)
    with pytest.raises(
        ServerUnreachable, match=f"cannot reach LiveKit server at {livekit.dead_url}"
    ):
        await asyncio.wait_for(RobotSession(link).__aenter__(), BOUND_S)


@pytest.mark.livekit
async def test_silent_address_is_server_unreachable_within_connect_timeout(
    livekit: harness.LiveKitServer,
) -> None:
    # 10.77.0.9 is on the namespace's link but nobody answers: the SDK would
    # retry for longer than the connect timeout on its own.
    url = "ws://10.77.0.9:7880"
    link = LiveKitTransport(url, client_token(livekit, "any"), connect_timeout=2.0)
    with pytest.raises(ServerUnreachable, match=r"within 2 s"):
        await asyncio.wait_for(RobotSession(link).__aenter__(), BOUND_S)


@pytest.mark.parametrize(
    ("grants", "complaint"),
    [
        ({"can_publish_data": False}, "lacks canPublishData"),
        ({"can_subscribe": False}, "lacks canSubscribe"),
        ({"room_join": False}, "does not grant roomJoin"),
    ],
)
async def test_token_lacking_a_grant_is_refused_before_connecting(
    grants: dict[str, bool], complaint: str
) -> None:
    from livekit import api

    video = api.VideoGrants(**{"room_join": True, "room": "robot-1", **grants})  # type: ignore[arg-type]
    token = api.AccessToken("devkey", "a-secret-long-enough-for-pyjwt-32b").with_identity("me")
    jwt = token.with_grants(video).to_jwt()
    # No server: the URL is never dialled, the token is refused first.
    link = LiveKitTransport("ws://10.77.0.1:7880", jwt)
    with pytest.raises(AuthError, match=complaint):
        await RobotSession(link).__aenter__()


async def test_not_a_token_is_auth_error() -> None:
    link = LiveKitTransport("ws://10.77.0.1:7880", "devkey:secret")
    assert link.description == "room ? at ws://10.77.0.1:7880"
    with pytest.raises(AuthError, match="not a JWT"):
        await RobotSession(link).__aenter__()
