"""`asimov damp`'s DAMP over the in-process link: the notice that goes with it, and the second DAMP.

The in-process link has no one else in the room; here its `send_notice` stands
for a room with another client in it, and records what it was asked to send.
"""

from __future__ import annotations

import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import pytest

from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.damp import SECOND_DAMP_AFTER_S, hold_damp, send_damp
from asimov_cli.session.notices import (
    MAX_NOTICE_BYTES,
    STOP_TOPIC,
    read_stop_notice,
    stop_notice,
)
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import edge_cloud_pb2 as pb

BOUND_S = 10.0


@asynccontextmanager
async def room(
    others: bool,
) -> AsyncIterator[tuple[RobotSession, SimRobot, list[tuple[str, bytes, float]]]]:
    link = InProcessLink()
    robot = SimRobot(SimConfig(telemetry_hz=50.0))
    notices: list[tuple[str, bytes, float]] = []

    async def send_notice(topic: str, payload: bytes) -> bool:
        notices.append((topic, payload, time.monotonic()))
        return others

    link.client.send_notice = send_notice  # type: ignore[method-assign]
    async with SimRunner(robot, link.robot), RobotSession(link.client) as session:
        await session.wait_for_telemetry(BOUND_S)
        yield session, robot, notices


async def test_damp_tells_the_room_and_sends_a_second_damp_after_it() -> None:
    async with room(others=True) as (session, robot, notices):
        sent = await send_damp(session)
        told_at = time.monotonic()
        await hold_damp(session, sent)
        second_at = time.monotonic()
        await session.wait_for_mode(RobotMode.DAMP, BOUND_S)
    assert [(c.kind, c.command.mode.mode) for c in robot.commands] == [
        ("mode", pb.MODE_DAMP),
        ("mode", pb.MODE_DAMP),
    ]
    assert sent.told and sent.sequences == [c.command.sequence for c in robot.commands]
    ((topic, payload, _),) = notices
    assert topic == STOP_TOPIC
    request = read_stop_notice(payload, "me", 0.0)
    assert request.damp and request.sequence == sent.first.sequence
    assert second_at - told_at >= SECOND_DAMP_AFTER_S


async def test_with_no_one_to_tell_damp_is_sent_once() -> None:
    async with room(others=False) as (session, robot, notices):
        sent = await send_damp(session)
        await hold_damp(session, sent)
    assert [c.command.mode.mode for c in robot.commands] == [pb.MODE_DAMP]
    assert sent.sequences == [sent.first.sequence] and not sent.told
    assert len(notices) == 1  # asked; the link said nobody heard it


@pytest.mark.parametrize(
    ("payload", "damp"),
    [
        (stop_notice(5, 1, damp=True), True),
        (stop_notice(5, 1), False),
        (b'{"asimov":"stop","damp":"yes"}', False),  # only JSON true marks it
        (b'{"asimov":"stop","damp":1}', False),
        (b"", False),  # a stop whose text is not known (an older sender)
        (b'{"damp":true' + b" " * MAX_NOTICE_BYTES + b"}", False),  # too long to read
    ],
)
def test_only_a_readable_damp_notice_is_read_as_one(payload: bytes, damp: bool) -> None:
    request = read_stop_notice(payload, "asimov-bob@desk", 0.0)
    assert request.damp is damp
    expected = "stopped by asimov-bob@desk, who sent DAMP" if damp else "stopped by asimov-bob@desk"
    assert request.by() == expected
    assert read_stop_notice(payload, "", 0.0).by().startswith("stopped by an unnamed client")
