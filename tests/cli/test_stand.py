"""`asimov stand` against the simulator: what the user sees, what the robot got, the exit code."""

from __future__ import annotations

import json
import re

from cli_helpers import Run

from asimov_cli.sim import SimRobot
from asimov_cli.wire import edge_cloud_pb2 as pb


def test_stand_from_damp_waits_for_stand_and_the_ramp(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run("--sim", "--sim-set", "start_mode=DAMP", "stand")
    assert result.exit_code == 0, result.stderr
    assert re.fullmatch(
        r"robot is in STAND \(was DAMP; seq \d+\); settled after \d+\.\d s \((joints still|"
        r"stand ramp time over)\); cloud protocol\n",
        result.stdout,
    )
    (robot,) = sim_robots
    assert [c.command.mode.mode for c in robot.commands] == [pb.MODE_STAND]
    assert not robot.ramping  # the ramp was over before the command returned


def test_stand_json_reports_what_was_sent_and_reached(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run("--sim", "--sim-set", "start_mode=DAMP", "stand", "--json")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["sequence"] == sim_robots[0].commands[0].command.sequence
    assert {k: out[k] for k in ("sent", "mode_before", "mode")} == {
        "sent": "MODE_STAND",
        "mode_before": "DAMP",
        "mode": "STAND",
    }
    assert 0 < out["settled_after_s"] <= 2.5
    assert isinstance(out["joints_still"], bool)


def test_stand_when_already_standing_returns_once_the_joints_are_still(run: Run) -> None:
    result = run("--sim", "stand", "--json")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["mode_before"] == "STAND" and out["joints_still"] is True


def test_stand_no_wait_sends_and_returns(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run("--sim", "--sim-set", "start_mode=DAMP", "stand", "--no-wait")
    assert result.exit_code == 0, result.stderr
    assert re.fullmatch(r"STAND sent \(seq \d+\); not waiting; cloud protocol\n", result.stdout)
    assert len(sim_robots[0].commands) == 1


def test_stand_not_reported_in_time_exits_3(run: Run) -> None:
    # A motor over temperature: the robot refuses STAND and stays in DAMP.
    result = run(
        "--sim", "--sim-set", "start_mode=DAMP", "--sim-set", "hot_joint=3", "stand",
        "--timeout", "0.5",
    )  # fmt: skip
    assert result.exit_code == 3
    assert result.stdout == ""
    assert result.stderr == (
        "asimov: error: mode STAND not reported within 0.5 s (last seen DAMP)\n"
    )


def test_stand_without_a_robot_is_a_usage_error(run: Run) -> None:
    result = run("stand")
    assert result.exit_code == 2
    assert result.stderr.startswith("asimov: error: no robot to talk to")
