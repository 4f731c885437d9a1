"""`asimov balance` against the simulator: MOVE at zero velocity once armed, and nothing else."""

from __future__ import annotations

import json
import signal
from pathlib import Path

from cli_helpers import FAST, Run
from terminal import Terminal, answered_on_a_terminal

from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import SimRobot
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io

LEANING = ("--sim-set", "lean_deg=40")  # never armed: gravity z -0.77
# The client sees an upright robot armed after 0.5 s; the simulated firmware needs
# 0.5 s of sim time, 50 s here: the zero velocity goes and MOVE never comes.
SLOW_TO_ARM = ("--sim-set", "time_scale=0.01", "--sim-set", "armed=false")


def zeros_only(robot: SimRobot) -> bool:
    return all(
        c.kind == "velocity" and c.command.velocity == pb.VelocityCommand() for c in robot.commands
    )


def test_from_stand_it_waits_for_arming_then_sends_a_zero_and_the_robot_is_in_move(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "balance", "--yes", "--json")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert (out["mode_before"], out["mode"], out["armed"]) == ("STAND", "MOVE", True)
    assert out["armed_after_s"] >= 0.5  # the hold is watched from the first frame
    assert out["move_after_s"] is not None and out["exit_code"] == 0 and out["reason"] == "done"
    (robot,) = sim_robots
    assert robot.mode is RobotMode.MOVE
    assert robot.commands and zeros_only(robot)
    assert [c.command.sequence for c in robot.commands] == [s["sequence"] for s in out["sent"]]
    assert result.stderr.startswith("waiting up to 10 s for the robot to arm")


def test_the_human_line_says_it_is_balancing(run: Run) -> None:
    result = run(*FAST, "balance", "-y")
    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith("robot is balancing in MOVE at zero velocity (was STAND; ")
    assert result.stdout.endswith("; cloud protocol\n")


def test_in_move_a_zero_goes_at_once_without_a_question(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "start_mode=MOVE", "balance", "--json")
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert (out["mode_before"], out["mode"], out["armed_after_s"]) == ("MOVE", "MOVE", None)
    (robot,) = sim_robots
    assert len(robot.commands) >= 1 and zeros_only(robot)
    assert result.stderr == ""  # no arming wait, no question


def test_the_sdk_protocol_gets_move_policy_with_a_zero(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "protocol=sdk", "balance", "-y")
    assert result.exit_code == 0, result.stderr
    (robot,) = sim_robots
    assert robot.mode is RobotMode.MOVE and robot.commands
    for received in robot.commands:
        command = received.command
        assert isinstance(command, io.RobotCommand)
        assert command.mode == io.CONTROL_MODE_MOVE
        assert command.command_control == io.COMMAND_CONTROL_POLICY
        assert command.WhichOneof("command_data") == "policy"
        assert (command.policy.vx, command.policy.vy, command.policy.vyaw) == (0.0, 0.0, 0.0)


def test_not_armed_in_time_is_exit_3_and_nothing_is_sent(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, *LEANING, "balance", "-y", "--arm-timeout", "0.8")
    assert result.exit_code == 3
    assert result.stderr.splitlines()[-1].startswith(
        "asimov: error: the robot was not armed within 0.8 s (robot mode STAND)"
    )
    assert result.stderr.endswith("nothing was sent\n")
    assert sim_robots[0].commands == []


def test_not_armed_json_says_what_happened(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*FAST, *LEANING, "balance", "-y", "--arm-timeout", "0.3", "--json")
    assert result.exit_code == 3
    out = json.loads(result.stdout)
    assert out["sent"] == [] and out["armed"] is False and out["exit_code"] == 3
    assert out["reason"].startswith("the robot was not armed within 0.3 s")
    assert sim_robots[0].commands == []


def test_move_not_reported_after_the_zero_sends_another_zero(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, *SLOW_TO_ARM, "balance", "-y", "--timeout", "0.3", "--json")
    assert result.exit_code == 3
    out = json.loads(result.stdout)
    assert out["mode"] == "STAND" and len(out["sent"]) >= 2
    assert out["reason"].startswith("the zero velocity was sent, but mode MOVE not reported")
    (robot,) = sim_robots
    assert len(robot.commands) >= 2 and zeros_only(robot)


def test_without_a_terminal_or_yes_it_is_refused_and_sends_nothing(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "balance")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: the robot is in STAND: balancing enters MOVE, and the walking policy "
        "starts moving its legs to keep it upright; pass --yes to confirm (no terminal to ask "
        "on); nothing was sent\n"
    )
    assert sim_robots[0].commands == []


def test_a_limp_robot_is_refused_with_exit_3_and_nothing_sent(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "start_mode=DAMP", "balance", "-y")
    assert result.exit_code == 3 and result.stdout == ""
    assert result.stderr == (
        "asimov: error: the robot is in DAMP: the firmware enters MOVE from STAND only; run "
        "`asimov stand` first; nothing was sent\n"
    )
    faulted = run(*FAST, "--sim-set", "protocol=sdk", "--sim-set", "hot_joint=3", "balance", "-y")
    assert faulted.exit_code == 3 and "FAULT_DAMP" in faulted.stderr
    assert all(robot.commands == [] for robot in sim_robots)


def test_a_recording_takes_no_balance(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    assert run(*FAST, "--record", str(path), "tail", "telemetry", "--count", "3").exit_code == 0
    result = run("--replay", str(path), "balance", "-y")
    assert result.exit_code == 2 and "nothing was sent" in result.stderr


def _balance_on_a_terminal(answer: bytes) -> tuple[int, str, str]:
    """`asimov --sim balance` with a pty as stdin, the question answered; (code, out, err)."""
    return answered_on_a_terminal([*FAST, "balance"], answer)


def test_on_a_terminal_it_asks_and_yes_balances() -> None:
    code, out, err = _balance_on_a_terminal(b"y\n")
    assert code == 0, err
    assert err.startswith(
        "The robot is in STAND: balancing enters MOVE, and the walking policy starts moving "
        "its legs to keep it upright. Balance? [y/N] "
    )
    assert out.startswith("robot is balancing in MOVE")


def test_on_a_terminal_declining_exits_4_and_sends_nothing() -> None:
    code, out, err = _balance_on_a_terminal(b"n\n")
    assert code == 4 and out == ""
    assert err.endswith("asimov: error: nothing was sent\n")


def test_ctrl_c_while_waiting_for_arming_sends_nothing(tmp_path: Path) -> None:
    args = [*FAST, *LEANING, "balance", "-y", "--arm-timeout", "60"]
    with Terminal(tmp_path, args) as term:
        term.wait_for_output(b"for the robot to arm")
        term.signal(signal.SIGINT)
        assert term.wait() == 130
        assert term.received() == []


def test_ctrl_c_after_the_zero_sends_another_zero(tmp_path: Path) -> None:
    args = [*FAST, *SLOW_TO_ARM, "balance", "-y", "--timeout", "60"]
    with Terminal(tmp_path, args) as term:
        term.until("the first zero velocity", lambda: len(term.velocities()) >= 1)
        term.signal(signal.SIGINT)
        assert term.wait() == 130
        velocities = term.velocities()
        assert len(velocities) >= 2 and set(velocities) == {(0.0, 0.0, 0.0)}
        assert len(term.received()) == len(velocities)  # velocities only
