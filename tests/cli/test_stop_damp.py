"""`asimov stop` and `asimov damp` against the simulator."""

from __future__ import annotations

import json

import pytest
from cli_helpers import FAST, Run
from terminal import answered_on_a_terminal

from asimov_cli.session.notices import StopRequest, read_stop_notice
from asimov_cli.sim import SimRobot
from asimov_cli.transports import inprocess
from asimov_cli.wire import edge_cloud_pb2 as pb


def test_stop_sends_two_zeros_without_waiting_for_telemetry(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "stop_telemetry_after_s=0", "stop", "--json")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["sent"] == "zero_velocity" and out["notice_sent"] is False
    (robot,) = sim_robots
    assert [c.kind for c in robot.commands] == ["velocity", "velocity"]
    assert [c.command.sequence for c in robot.commands] == out["sequences"]
    assert all(c.command.velocity == pb.VelocityCommand() for c in robot.commands)


def test_stop_human_output_says_what_it_did(run: Run) -> None:
    result = run(*FAST, "stop")
    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith("zero velocity sent to the built-in simulated robot (seq ")
    assert result.stdout.endswith("; no other clients to tell; cloud protocol\n")


def test_damp_without_a_terminal_or_yes_is_refused_and_sends_nothing(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "damp")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: the robot is in STAND: DAMP makes every joint limp and a standing "
        "robot collapses; pass --yes to confirm (no terminal to ask on); nothing was sent\n"
    )
    assert sim_robots[0].commands == []


def test_damp_yes_sends_damp_once_and_waits_for_it(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*FAST, "damp", "--yes", "--json")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["sent"] == "MODE_DAMP" and out["mode_before"] == "STAND" and out["mode"] == "DAMP"
    commands = sim_robots[0].commands
    assert [c.command.mode.mode for c in commands] == [pb.MODE_DAMP]
    assert commands[0].command.sequence == out["sequence"]
    # The in-process simulator has no other clients: no notice heard, no second DAMP.
    assert out["sequences"] == [out["sequence"]] and out["notice_sent"] is False


def test_damp_with_others_in_the_room_tells_them_and_sends_a_second_damp(
    run: Run, sim_robots: list[SimRobot], monkeypatch: pytest.MonkeyPatch
) -> None:
    notices: list[bytes] = []

    async def someone_heard(self: object, topic: str, payload: bytes) -> bool:
        notices.append(payload)
        return True  # as over LiveKit: another client in the room

    monkeypatch.setattr(inprocess._ClientEnd, "send_notice", someone_heard)
    result = run(*FAST, "damp", "--yes")
    assert result.exit_code == 0, result.stderr
    commands = sim_robots[0].commands
    assert [c.command.mode.mode for c in commands] == [pb.MODE_DAMP, pb.MODE_DAMP]
    first, second = (c.command.sequence for c in commands)
    assert result.stdout == (
        f"robot is in DAMP (was STAND; seq {first}, {second}); cloud protocol; "
        "stop notice sent to the room\n"
    )
    (notice,) = notices
    assert read_stop_notice(notice, "", 0.0) == StopRequest("", 0.0, first, damp=True)


def test_damp_of_a_robot_already_limp_needs_no_confirmation(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "start_mode=DAMP", "damp")
    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith("robot is in DAMP (was DAMP; seq ")
    assert len(sim_robots[0].commands) == 1


def _damp_on_a_terminal(answer: bytes) -> tuple[int, str, str]:
    """`asimov --sim damp` with a pty as stdin, the question answered; (code, out, err)."""
    return answered_on_a_terminal([*FAST, "damp"], answer)


def test_damp_on_a_terminal_asks_and_yes_sends_it() -> None:
    code, out, err = _damp_on_a_terminal(b"y\n")
    assert code == 0, err
    assert err.startswith(
        "The robot is in STAND: DAMP makes every joint limp and a standing robot collapses. "
        "Send DAMP? [y/N] "
    )
    assert out.startswith("robot is in DAMP (was STAND; seq ")


def test_damp_on_a_terminal_declined_exits_4_and_sends_nothing() -> None:
    code, out, err = _damp_on_a_terminal(b"\n")
    assert code == 4
    assert out == ""
    assert err.endswith("asimov: error: DAMP not sent\n")
