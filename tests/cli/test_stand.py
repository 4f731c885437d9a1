"""`asimov stand` against the simulator: what the user sees and the exit code."""

from __future__ import annotations

import json

from cli_helpers import Run


def test_stand_from_damp_waits_for_the_robot_to_report_stand(run: Run) -> None:
    result = run("--sim", "--sim-set", "start_mode=DAMP", "stand")
    assert result.exit_code == 0, result.stderr
    assert result.stdout == "robot is in STAND (was DAMP; seq 1)\n"


def test_stand_json_reports_what_was_sent_and_reached(run: Run) -> None:
    result = run("--sim", "--sim-set", "start_mode=DAMP", "stand", "--json")
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout) == {
        "sent": "MODE_STAND",
        "sequence": 1,
        "mode_before": "DAMP",
        "mode": "STAND",
    }


def test_stand_not_reported_in_time_exits_3(run: Run) -> None:
    # The simulated robot takes about a second to ramp up from DAMP.
    result = run("--sim", "--sim-set", "start_mode=DAMP", "stand", "--timeout", "0.2")
    assert result.exit_code == 3
    assert result.stdout == ""
    assert result.stderr == (
        "asimov: error: mode STAND not reported within 0.2 s (last seen DAMP)\n"
    )


def test_stand_without_a_robot_is_a_usage_error(run: Run) -> None:
    result = run("stand")
    assert result.exit_code == 2
    assert result.stderr.startswith("asimov: error: no robot to talk to")
