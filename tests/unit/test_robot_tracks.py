"""Which participant is the robot and which protocol it speaks, judged from its data tracks.

The rule under test: a session never speaks one protocol to a robot of the
other. Every order in which tracks can be announced is tried (hypothesis).
"""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.transports.robot_tracks import RobotTracks, Verdict
from asimov_cli.wire.protocols import TRACK_PROTOCOL, WireProtocol

CLOUD, SDK = WireProtocol.CLOUD, WireProtocol.SDK


@pytest.mark.parametrize(("name", "protocol"), [("telemetry", CLOUD), ("state", SDK)])
def test_the_track_name_says_the_protocol(name: str, protocol: WireProtocol) -> None:
    tracks = RobotTracks()
    judged = tracks.judge(name, "robot-1")
    assert (judged.verdict, judged.protocol) == (Verdict.TAKE, protocol)
    assert (tracks.robot, tracks.protocol) == ("robot-1", protocol)


@pytest.mark.parametrize("name", ["commands", "camera", "", "Telemetry", "state "])
def test_other_tracks_are_not_a_robot(name: str) -> None:
    tracks = RobotTracks()
    assert tracks.judge(name, "someone").verdict is Verdict.IGNORE
    assert tracks.robot is None and tracks.protocol is None


def test_another_participant_is_ignored_once_the_robot_is_known() -> None:
    named = RobotTracks(robot="robot-1")
    assert named.judge("telemetry", "robot-2").verdict is Verdict.IGNORE
    taken = RobotTracks()
    taken.judge("state", "robot-1")
    assert taken.judge("state", "robot-2").verdict is Verdict.IGNORE
    assert (taken.robot, taken.protocol) == ("robot-1", SDK)


def test_a_robot_on_the_other_protocol_than_asked_is_refused_soon() -> None:
    tracks = RobotTracks(wanted=SDK)
    judged = tracks.judge("telemetry", "robot-1")
    assert judged.verdict is Verdict.REFUSE_SOON
    assert "speaks the cloud protocol" in judged.message and "nothing was sent" in judged.message
    assert tracks.protocol is None  # nothing taken: no bytes of either kind
    assert tracks.judge("state", "robot-1").verdict is Verdict.TAKE  # the wanted one came too
    assert tracks.protocol is SDK
    assert tracks.judge("telemetry", "robot-1").verdict is Verdict.IGNORE


def test_without_a_protocol_asked_for_a_second_protocol_is_a_conflict() -> None:
    tracks = RobotTracks()
    tracks.judge("telemetry", "robot-1")
    judged = tracks.judge("state", "robot-1")
    assert judged.verdict is Verdict.CONFLICT and "pass --protocol" in judged.message
    assert tracks.protocol is CLOUD  # unchanged: the link ends instead


def test_the_same_track_again_is_taken_again() -> None:
    tracks = RobotTracks()
    tracks.judge("state", "robot-1")
    assert tracks.judge("state", "robot-1").verdict is Verdict.TAKE  # republished after a restart


announcements = st.lists(
    st.tuples(
        st.sampled_from([*TRACK_PROTOCOL, "commands", "video"]),
        st.sampled_from(["robot-1", "robot-2", "client"]),
    ),
    max_size=12,
)


@given(
    wanted=st.sampled_from([None, CLOUD, SDK]),
    robot=st.sampled_from([None, "robot-1"]),
    seen=announcements,
)
def test_no_order_of_announcements_makes_a_session_speak_two_protocols(
    wanted: WireProtocol | None, robot: str | None, seen: list[tuple[str, str]]
) -> None:
    tracks = RobotTracks(wanted=wanted, robot=robot)
    spoken: set[WireProtocol] = set()
    robots: set[str] = set()
    for name, publisher in seen:
        judged = tracks.judge(name, publisher)
        if judged.verdict is Verdict.TAKE:
            assert judged.protocol is not None
            spoken.add(judged.protocol)
            robots.add(publisher)
            assert wanted is None or judged.protocol is wanted
            assert robot is None or publisher == robot
        if judged.verdict is Verdict.CONFLICT:
            break  # the client ends the link here
    assert len(spoken) <= 1 and len(robots) <= 1


def test_why_no_robot_was_found_names_the_robot_or_the_tracks_and_who_was_seen() -> None:
    named = RobotTracks(robot="robot-1").not_found("r", ["a", "b"], 1.5)
    assert named == "robot robot-1 not in room r within 1.5 s; participants seen: a, b"
    sdk = RobotTracks(wanted=WireProtocol.SDK).not_found("r", [], 2.0)
    assert sdk == (
        "no robot in room r (no participant publishes a 'state' data track) within 2 s; "
        "participants seen: none"
    )
    assert "'telemetry' or 'state'" in RobotTracks().not_found("r", [], 2.0)
