"""`asimov play-trajectory` on the simulator: the stream the robot got, its end, and refusals."""

from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest
from cli_helpers import FAST, Run, ndjson, signal_after

from asimov_cli.sim import SimRobot
from asimov_cli.wire import edge_cloud_pb2 as pb

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
WAVE = str(EXAMPLES / "wave.json")
POSE = str(EXAMPLES / "pose_change.csv")


def kinds(robot: SimRobot) -> list[str]:
    return [c.kind for c in robot.commands]


@pytest.mark.parametrize("example", [WAVE, POSE])
def test_an_example_streams_one_segment_per_message_then_stand(
    run: Run, sim_robots: list[SimRobot], example: str
) -> None:
    result = run(*FAST, "play-trajectory", example, "--json")
    assert result.exit_code == 0, result.stderr
    *sent, summary = ndjson(result.stdout)
    assert summary["summary"]["reason"] == "done"  # type: ignore[index]
    (robot,) = sim_robots
    assert kinds(robot) == ["trajectory"] * (len(sent) - 1) + ["mode"]
    assert robot.commands[-1].command.mode.mode == pb.MODE_STAND
    for received in robot.commands[:-1]:
        request = received.command.trajectory
        (segment,) = request.full.segments
        assert len(segment.positions) == 25
        assert segment.duration == pytest.approx(0.02)
        assert received.applied, received.note
    # The robot was in a trajectory session, and STAND ended it.
    assert robot.commands[0].mode_after.value == "MOVE"
    assert robot.commands[-1].mode_after.value == "STAND"
    assert [c.command.sequence for c in robot.commands] == [line["sequence"] for line in sent]
    assert "play-trajectory: done after" in result.stderr and "STAND sent" in result.stderr


def test_dry_run_prints_the_plan_and_connects_to_nothing(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run("play-trajectory", WAVE, "--dry-run", "--json")  # no robot named at all
    assert result.exit_code == 0, result.stderr
    plan = json.loads(result.stdout)["plan"]
    assert plan["segment_count"] > 0 and plan["ankle_space"] == "motor"
    assert plan["peak_speed"]["joint"] and plan["ramp_s"].startswith("computed at start")
    human = run("play-trajectory", POSE, "--dry-run")
    assert human.exit_code == 0, human.stderr
    assert "peak speed" in human.stdout and "ankles      motor space" in human.stdout
    assert sim_robots == []


def test_a_robot_in_damp_is_refused_unless_from_damp(run: Run, sim_robots: list[SimRobot]) -> None:
    refused = run(*FAST, "--sim-set", "start_mode=DAMP", "play-trajectory", WAVE)
    assert refused.exit_code == 3
    assert refused.stderr.startswith("asimov: error: the robot is in DAMP: run `asimov stand`")
    assert sim_robots[0].commands == []
    allowed = run(*FAST, "--sim-set", "start_mode=DAMP", "play-trajectory", WAVE, "--from-damp")
    assert allowed.exit_code == 0, allowed.stderr
    assert kinds(sim_robots[1])[-1] == "mode" and len(sim_robots[1].commands) > 10


def test_stale_telemetry_mid_trajectory_sends_stand_at_once(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "--sim-set", "stop_telemetry_after_s=1.5", "play-trajectory", POSE)
    assert result.exit_code == 1
    assert "asimov: error: telemetry went stale" in result.stderr
    robot = sim_robots[0]
    assert robot.commands[-1].kind == "mode"
    assert robot.commands[-1].command.mode.mode == pb.MODE_STAND
    assert pb.MODE_DAMP not in [c.command.mode.mode for c in robot.commands if c.kind == "mode"]


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_mid_trajectory_sends_stand(signum: signal.Signals, code: int) -> None:
    ended = signal_after([*FAST, "play-trajectory", POSE, "--json"], 5, signum)
    assert all(line["sent"] == "trajectory" for line in ended.before)
    assert ended.returncode == code, ended.stderr
    *sent, summary = ended.after
    assert sent[-1]["final"] is True and sent[-1]["mode"] == "MODE_STAND"
    assert all(line["sent"] == "trajectory" for line in sent[:-1])
    assert summary["summary"]["reason"] == "interrupted"  # type: ignore[index]
    assert b"Traceback" not in ended.stderr


def test_hold_keeps_streaming_the_final_pose_until_ctrl_c(tmp_path: Path) -> None:
    short = tmp_path / "nod.csv"
    short.write_text("t,Neck_Pitch\n0.0,0.0\n0.4,0.1\n")
    args = [*FAST, "play-trajectory", str(short), "--hold", "--json"]
    ended = signal_after(args, 150, signal.SIGINT)  # 3 s at 50 Hz, well past the 0.4 s
    assert ended.returncode == 130, ended.stderr
    assert all(line["sent"] == "trajectory" and not line["final"] for line in ended.before)
    *rest, summary = ended.after
    assert rest[-1]["mode"] == "MODE_STAND" and rest[-1]["final"] is True
    assert summary["summary"]["reason"] == "interrupted"  # type: ignore[index]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.json"], "missing.json"),
        (["--interp", "cubic", WAVE], "--interp must be linear or minjerk, got 'cubic'"),
        ([WAVE, "--speed-fraction", "0"], "speed fraction must be above 0"),
        ([WAVE, "--rate", "5"], "--rate must be within 20..100 Hz, got 5"),
        ([WAVE, "--rate", "150"], "--rate must be within 20..100 Hz, got 150"),
        ([], "play-trajectory needs a FILE"),
        (["--id", "wave", WAVE], "--id plays a stored trajectory"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_sent(
    run: Run, sim_robots: list[SimRobot], args: list[str], message: str
) -> None:
    result = run(*FAST, "play-trajectory", *args)
    assert result.exit_code == 2
    assert result.stderr.startswith("asimov: error: ") and message in result.stderr
    assert len(result.stderr.splitlines()) == 1
    assert sim_robots == []


def test_a_directory_or_binary_file_is_refused(
    run: Run, sim_robots: list[SimRobot], tmp_path: Path
) -> None:
    binary = tmp_path / "noise.csv"
    binary.write_bytes(bytes(range(256)))
    for target in (tmp_path, binary):
        result = run(*FAST, "play-trajectory", str(target))
        assert result.exit_code == 2, result.stderr
        assert result.stderr.startswith(f"asimov: error: {target}")
    assert sim_robots == []


def test_id_sends_the_stored_trajectory_request_as_given(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*FAST, "play-trajectory", "--id", "wave-7", "--json")
    assert result.exit_code == 0, result.stderr
    (received,) = sim_robots[0].commands
    assert received.command.trajectory.id == "wave-7"
    assert json.loads(result.stdout)["sequence"] == received.command.sequence
