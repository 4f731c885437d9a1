"""`asimov walk` on the simulator: what the robot received, what the user saw, the exit code."""

from __future__ import annotations

import itertools
import json
import os
import pty
import signal
import subprocess
import sys

import pytest
from cli_helpers import FAST, Run, ndjson, signal_after, spawn

from asimov_cli.sim import SimRobot


def velocities(robot: SimRobot) -> list[tuple[float, float, float]]:
    return [
        (c.command.velocity.vx, c.command.velocity.vy, c.command.velocity.vyaw)
        for c in robot.commands
        if c.kind == "velocity"
    ]


def test_walk_resends_the_velocity_then_a_zero(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*FAST, "walk", "--vx", "0.3", "--vyaw", "-0.2", "--duration", "0.6", "--json")
    assert result.exit_code == 0, result.stderr
    lines = ndjson(result.stdout)
    *sent, summary = lines
    assert summary["summary"]["reason"] == "done"  # type: ignore[index]
    assert summary["summary"]["exit_code"] == 0  # type: ignore[index]
    assert [line["final"] for line in sent] == [False] * (len(sent) - 1) + [True]
    assert all(line["vx"] == 0.3 and line["vyaw"] == -0.2 for line in sent[:-1])
    assert (sent[-1]["vx"], sent[-1]["vy"], sent[-1]["vyaw"]) == (0.0, 0.0, 0.0)
    assert len(sent) >= 3  # 10 Hz for 0.6 s, however loaded the machine
    # What crossed the wire: the same commands, in order, ending in a zero.
    (robot,) = sim_robots
    got = velocities(robot)
    assert got[-1] == (0.0, 0.0, 0.0)
    assert got[:-1] == [pytest.approx((0.3, 0.0, -0.2))] * (len(got) - 1)
    assert [c.command.sequence for c in robot.commands] == [line["sequence"] for line in sent]
    assert all(c.applied for c in robot.commands)
    assert "walk: done after" in result.stderr and "zero velocity sent" in result.stderr


def test_sequences_rise_by_one_from_the_clock(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*FAST, "walk", "--vx", "0.1", "--duration", "0.3", "--json")
    assert result.exit_code == 0, result.stderr
    (robot,) = sim_robots
    sequences = [c.command.sequence for c in robot.commands]
    first_us = robot.commands[0].command.timestamp_us
    assert sequences[0] >= (first_us // 10_000) & 0xFFFFFFFF
    assert all(b > a for a, b in itertools.pairwise(sequences))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--vx", "0.5"],
            "--vx 0.5 m/s is above the soft limit 0.4 m/s; pass --max-vx 0.5 to allow it",
        ),
        (
            ["--vy", "-0.45"],
            "--vy -0.45 m/s is above the soft limit 0.4 m/s; pass --max-vy 0.45 to allow it",
        ),
        (
            ["--vyaw", "1"],
            "--vyaw 1 rad/s is above the soft limit 0.8 rad/s; pass --max-vyaw 1 to allow it",
        ),
        (["--vx", "2.5", "--max-vx", "3"], "--max-vx must be above 0 and at most the wire's 2"),
        (["--vx", "nan"], "--vx must be a finite number, got nan"),
        (["--vyaw", "inf"], "--vyaw must be a finite number, got inf"),
        (["--rate", "100"], "--rate must be within 2..50 Hz, got 100"),
        (
            ["--duration", "61"],
            "--duration must be within 0..60 s, got 61 (use --hold to walk until Ctrl-C)",
        ),
        (
            ["--duration", "0"],
            "--duration must be within 0..60 s, got 0 (use --hold to walk until Ctrl-C)",
        ),
        (["--hold", "--duration", "2"], "--hold and --duration cannot be used together"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_sent(
    run: Run, sim_robots: list[SimRobot], args: list[str], message: str
) -> None:
    result = run(*FAST, "walk", *args)
    assert result.exit_code == 2
    assert result.stderr == f"asimov: error: {message}\n"
    assert result.stdout == ""
    assert sim_robots == []  # refused before the session (and its robot) existed


def test_a_raised_soft_limit_allows_a_faster_walk(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*FAST, "walk", "--vx", "0.6", "--max-vx", "0.6", "--duration", "0.2")
    assert result.exit_code == 0, result.stderr
    assert velocities(sim_robots[0])[0] == pytest.approx((0.6, 0.0, 0.0))


def test_a_robot_in_damp_is_refused_with_exit_3_and_nothing_sent(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "start_mode=DAMP", "walk", "--vx", "0.3")
    assert result.exit_code == 3
    assert result.stderr == (
        "asimov: error: the robot is in DAMP: run `asimov stand` first; any velocity was not sent\n"
    )
    assert sim_robots[0].commands == []


def test_stale_telemetry_stops_the_walk_with_a_zero_and_exit_1(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "stop_telemetry_after_s=0.5", "walk", "--hold", "--json")
    assert result.exit_code == 1
    assert result.stderr.splitlines()[-1].startswith("asimov: error: telemetry went stale")
    summary = json.loads(result.stdout.splitlines()[-1])["summary"]
    assert summary["exit_code"] == 1 and summary["final_sequence"] is not None
    got = velocities(sim_robots[0])
    assert got[-1] == (0.0, 0.0, 0.0)
    # Motion stopped with the telemetry: at 10 Hz for 0.5 s, then a stale check.
    assert len(got) < 15


@pytest.mark.parametrize(
    ("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)]
)
def test_a_signal_ends_the_walk_with_a_zero(signum: signal.Signals, code: int) -> None:
    ended = signal_after([*FAST, "walk", "--vx", "0.2", "--hold", "--json"], 1, signum)
    assert ended.before[0]["vx"] == 0.2 and ended.before[0]["final"] is False
    assert ended.returncode == code, ended.stderr
    *sent, summary = ended.after
    assert sent[-1]["final"] is True and sent[-1]["vx"] == 0.0
    assert summary["summary"]["reason"] == "interrupted"  # type: ignore[index]
    assert summary["summary"]["exit_code"] == code  # type: ignore[index]
    assert b"Traceback" not in ended.stderr


@pytest.mark.parametrize(
    ("connection", "message"),
    [
        (["--url", "ftp://example.invalid"], "--url must start with ws://"),
        (["--url", "ws://127.0.0.1:9"], "no credentials for ws://127.0.0.1:9"),
    ],
)
def test_a_bad_connection_is_exit_2_before_anything_is_sent(
    run: Run, connection: list[str], message: str
) -> None:
    result = run(*connection, "walk", "--vx", "0.1")
    assert result.exit_code == 2
    assert result.stderr.startswith("asimov: error: ") and message in result.stderr
    assert len(result.stderr.splitlines()) == 1


def test_a_stop_started_after_a_walk_sends_higher_sequences() -> None:
    # Two processes, one after the other: the cross-process rule, not one encoder counting.
    with spawn([*FAST, "walk", "--vx", "0.1", "--duration", "0.5", "--json"]) as first:
        walk_out, _ = first.communicate(timeout=60)
    with spawn([*FAST, "stop", "--json"]) as second:
        stop_out, _ = second.communicate(timeout=60)
    assert first.returncode == 0 and second.returncode == 0
    walked = [line["sequence"] for line in ndjson(walk_out.decode())[:-1]]
    stopped = json.loads(stop_out)["sequences"]
    assert min(stopped) > max(walked)  # type: ignore[type-var]


def test_on_a_terminal_stderr_shows_velocity_time_left_mode_and_link_age() -> None:
    leader, follower = pty.openpty()
    child = subprocess.Popen(
        [sys.executable, "-m", "asimov_cli", *FAST, "walk", "--vx", "0.3", "--duration", "1"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=follower,
        env={**os.environ, "NO_COLOR": "1", "COLUMNS": "160"},
    )
    os.close(follower)
    screen = b""
    try:
        while True:
            try:
                chunk = os.read(leader, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            screen += chunk
        assert child.wait(timeout=30) == 0
    finally:
        if child.poll() is None:
            child.kill()
        os.close(leader)
    text = screen.decode(errors="replace")
    assert "walking vx +0.30 vy +0.00 vyaw +0.00" in text
    assert " s left" in text and "robot MOVE" in text and "link " in text and " ms" in text
    assert "walk: done after" in text
