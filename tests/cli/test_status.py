"""`asimov status` against the simulator: the verdict, its problems, the JSON keys, and silence."""

from __future__ import annotations

import json
import signal
import termios
from pathlib import Path

import pytest
from cli_helpers import FAST, Run, signal_after
from terminal import Terminal

from asimov_cli.sim import SimRobot

VENDOR_KEYS = [
    "robot", "mode", "host", "verdict", "ready", "problems", "robot_mode", "armed",
    "battery_percent", "faults", "alerts", "error_flags", "max_joint_temp_c", "state_rate_hz",
    "state_age_s", "fresh",
]  # fmt: skip
OWN_KEYS = ["protocol", "frames", "frames_lost", "clock_offset_ms"]
SDK = ("--sim-set", "protocol=sdk")
CLOSED = ("--url", "ws://127.0.0.1:9", "--api-key", "k", "--api-secret", "s", "--room", "r")


def status_json(
    run: Run, *args: str, sample: str | None = None, code: int = 0
) -> dict[str, object]:
    """`asimov ARGS status --json [--sample S]`, its exit code checked; the object."""
    result = run(*args, "status", "--json", *(["--sample", sample] if sample else []))
    assert result.exit_code == code, result.stderr
    out = json.loads(result.stdout)
    assert isinstance(out, dict)
    return out


def codes(out: dict[str, object]) -> list[str]:
    problems = out["problems"]
    assert isinstance(problems, list)
    return [p["code"] for p in problems]


def test_a_standing_sim_is_ready_with_the_vendors_keys_and_is_sent_nothing(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    out = status_json(run, *FAST)
    assert list(out) == VENDOR_KEYS + OWN_KEYS
    assert out["verdict"] == "READY" and out["ready"] is True and out["problems"] == []
    assert (out["robot"], out["mode"], out["host"]) == (None, "sim", None)
    assert out["robot_mode"] == "STAND" and out["armed"] is True and out["fresh"] is True
    assert out["faults"] == [] and out["alerts"] == [] and out["error_flags"] == 0
    assert isinstance(out["frames"], int) and out["frames"] > 0
    assert out["frames_lost"] == 0 and out["protocol"] == "cloud"
    assert isinstance(out["state_rate_hz"], float) and out["state_rate_hz"] > 0
    assert isinstance(out["clock_offset_ms"], float)  # the edge's wall clock (cloud only)
    assert isinstance(out["max_joint_temp_c"], float)
    (robot,) = sim_robots
    assert robot.commands == []


def test_an_sdk_sim_reports_its_battery_and_no_clock_offset(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    out = status_json(run, *FAST, *SDK)
    assert out["verdict"] == "READY" and out["protocol"] == "sdk"
    assert isinstance(out["battery_percent"], float) and 0 < out["battery_percent"] <= 100
    assert out["clock_offset_ms"] is None  # its clock counts from the firmware's boot
    assert sim_robots[0].commands == []


def test_the_human_view_says_the_verdict_first_then_the_numbers(run: Run) -> None:
    result = run(*FAST, "status")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["READY", "sim"]
    assert lines[1].strip() == "no problems"
    assert lines[2].strip().startswith("robot mode STAND (armed)   battery not reported")
    assert "\x1b" not in result.stdout  # not a terminal: no colour


def test_a_robot_that_sends_nothing_is_not_ready_with_no_state(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    args = (*FAST, "--sim-set", "stop_telemetry_after_s=0")
    out = status_json(run, *args, sample="0.3", code=3)
    assert out["verdict"] == "NOT READY" and out["ready"] is False
    assert out["problems"] == [
        {"code": "no_state", "message": "the robot has not reported state", "blocking": True}
    ]
    assert out["robot_mode"] is None and out["fresh"] is False and out["frames"] == 0
    result = run(*args, "status", "--sample", "0.3")
    assert result.exit_code == 3
    assert result.stdout.splitlines()[0].split() == ["NOT", "READY", "sim"]
    assert all(robot.commands == [] for robot in sim_robots)


def test_state_that_stopped_coming_is_stale_and_blocking(run: Run) -> None:
    # Frames stop 0.2 s in; the report comes 1.5 s in, so the latest is over 1 s old.
    args = (*FAST, "--sim-set", "stop_telemetry_after_s=0.2")
    out = status_json(run, *args, sample="1.5", code=3)
    assert codes(out)[0] == "stale_state" and out["fresh"] is False
    assert out["problems"][0]["blocking"] is True  # type: ignore[index]
    rate = out["state_rate_hz"]
    assert isinstance(rate, float) and rate < 25  # sent at 50 Hz, then nothing


def test_a_session_that_cannot_connect_is_not_ready_with_its_reason(run: Run) -> None:
    out = status_json(run, *CLOSED, "--connect-timeout", "1", code=3)
    assert list(out) == VENDOR_KEYS + OWN_KEYS
    assert (out["mode"], out["host"]) == ("livekit", "127.0.0.1:9")
    (problem,) = out["problems"]  # type: ignore[misc]
    assert problem["code"] == "not_connected" and problem["blocking"] is True
    assert "cannot reach LiveKit server at ws://127.0.0.1:9" in problem["message"]
    assert "\n" not in problem["message"]
    result = run(*CLOSED, "--connect-timeout", "1", "status")
    assert result.exit_code == 3 and result.stderr == ""
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["NOT", "READY", "livekit", "·", "127.0.0.1:9"]
    assert lines[1].strip().startswith("✗ not_connected  cannot reach LiveKit server")
    assert len(lines) == 2  # no numbers without a state


def test_a_latched_overtemperature_is_faulted_exit_5(run: Run, sim_robots: list[SimRobot]) -> None:
    out = status_json(run, *FAST, *SDK, "--sim-set", "hot_joint=3", code=5)
    assert out["verdict"] == "FAULTED" and out["ready"] is True  # faulted, but live
    assert out["robot_mode"] == "FAULT_DAMP" and out["armed"] is False
    assert out["faults"] == ["MOTOR_OVERTEMP"] and "MOTOR_OVERTEMP" in out["alerts"]  # type: ignore[operator]
    assert codes(out)[:2] == ["faulted", "alerts"]
    assert "hot_joint" in codes(out) and out["max_joint_temp_c"] >= 80  # type: ignore[operator]
    assert all(not p["blocking"] for p in out["problems"])  # type: ignore[attr-defined, index]
    assert sim_robots[0].commands == []


def test_a_warm_joint_is_information_and_the_robot_still_ready(run: Run) -> None:
    out = status_json(run, *FAST, "--sim-set", "hot_joint=3", "--sim-set", "hot_joint_c=75")
    assert out["verdict"] == "READY"
    hot = [p for p in out["problems"] if p["code"] == "hot_joint"]  # type: ignore[attr-defined, index]
    assert hot == [
        {
            "code": "hot_joint",
            "message": "L_Knee is at 75 °C, at or over 70 °C, the overtemperature clear point",
            "blocking": False,
        }
    ]


def test_the_dashboards_thresholds_decide_what_is_hot(run: Run, clean_env: Path) -> None:
    (clean_env / "dashboard.toml").write_text("[temperature]\nwarn_c = 20.0\n")
    out = status_json(run, *FAST)
    assert "hot_joint" in codes(out) and out["verdict"] == "READY"
    (clean_env / "dashboard.toml").write_text("[temperature]\nwarn_c = 'hot'\n")
    result = run(*FAST, "status")
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr.startswith("asimov: error: ") and result.stderr.count("\n") == 1


def test_a_leaning_robot_is_not_armed_but_ready(run: Run) -> None:
    out = status_json(run, *FAST, "--sim-set", "lean_deg=40")
    assert out["verdict"] == "READY" and out["armed"] is False
    assert codes(out) == ["not_armed"]
    assert out["problems"][0]["message"].startswith("the robot is tilted 40°")  # type: ignore[index]


def test_version_skew_is_reported_as_information(run: Run, sim_robots: list[SimRobot]) -> None:
    out = status_json(run, *FAST, *SDK, "--sim-set", "protocol_version=2")
    assert out["verdict"] == "READY" and codes(out) == ["version_skew"]
    assert "protocol_version 2" in out["problems"][0]["message"]  # type: ignore[index]
    assert sim_robots[0].commands == []


def test_lost_frames_are_counted(run: Run) -> None:
    out = status_json(run, *FAST, "--sim-set", "drop_fraction=0.5", sample="1")
    assert isinstance(out["frames_lost"], int) and out["frames_lost"] > 0


def test_a_replay_is_judged_as_it_plays(run: Run, tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    assert run(*FAST, "--record", str(path), "tail", "telemetry", "--count", "30").exit_code == 0
    out = status_json(run, "--replay", str(path), sample="0.3")
    assert out["mode"] == "replay" and out["robot_mode"] == "STAND"


def test_bad_sample_is_a_usage_error(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*FAST, "status", "--sample", "0")
    assert result.exit_code == 2 and sim_robots == []


def test_watch_json_prints_one_object_per_refresh_until_ctrl_c() -> None:
    ended = signal_after([*FAST, "status", "--watch", "--json"], 3, signal.SIGINT)
    assert ended.returncode == 130
    assert all(list(line) == VENDOR_KEYS + OWN_KEYS for line in ended.before)
    assert all(line["verdict"] == "READY" for line in ended.before[1:])


def test_watch_on_a_terminal_ends_on_q_with_the_verdicts_code_and_restores_it(
    tmp_path: Path,
) -> None:
    with Terminal(tmp_path, [*FAST, "--sim-set", "lean_deg=40", "status", "--watch"]) as term:
        before = termios.tcgetattr(term.master)
        term.wait_for_output(b"not_armed")
        term.wait_for_output(b"q or Ctrl-C to quit")
        term.type("q")
        assert term.wait() == 0  # READY: not armed is information
        after = termios.tcgetattr(term.master)
        assert after[3] & (termios.ICANON | termios.ECHO) == termios.ICANON | termios.ECHO
        assert after == before
        assert term.received() == []


def test_watch_on_a_terminal_ends_on_ctrl_c_with_130(tmp_path: Path) -> None:
    with Terminal(tmp_path, [*FAST, "status", "--watch"]) as term:
        term.wait_for_output(b"q or Ctrl-C to quit")
        term.signal(signal.SIGINT)
        assert term.wait() == 130
        lflag = termios.tcgetattr(term.master)[3]
        assert lflag & termios.ICANON and lflag & termios.ECHO
        assert term.received() == []


@pytest.mark.parametrize(
    ("args", "fields"),
    [
        (["--sim"], (None, "sim", None)),
        (["--url", "wss://lab.example.com", "--token", "t"], (None, "livekit", "lab.example.com")),
        (["--url", "ws://u:p@10.0.0.2:7880/x", "--token", "t"], (None, "livekit", "10.0.0.2:7880")),
        (["--url", "ws://[::1]:7880", "--token", "t"], (None, "livekit", "[::1]:7880")),
    ],
)
def test_connection_fields_name_the_lane_and_host_never_credentials(
    args: list[str], fields: tuple[object, ...]
) -> None:
    from asimov_cli.commands.status import connection_fields
    from asimov_cli.config import ConnectionFlags, resolve_connection

    flags = ConnectionFlags(
        sim="--sim" in args,
        url=args[args.index("--url") + 1] if "--url" in args else None,
        token="t" if "--token" in args else None,
    )
    assert connection_fields(resolve_connection(flags, {}, None)) == fields


def test_connection_fields_of_a_replay() -> None:
    from asimov_cli.commands.status import connection_fields
    from asimov_cli.config import ConnectionOptions

    assert connection_fields(ConnectionOptions(replay="r.mcap")) == (None, "replay", None)


def test_connection_fields_of_a_saved_robot_name_it_and_its_manager() -> None:
    from asimov_cli.commands.status import connection_fields
    from asimov_cli.config import ConnectionOptions

    options = ConnectionOptions(
        manager="http://192.168.22.32:8080", credential="c", label="l", saved_robot="lab"
    )
    assert connection_fields(options) == ("lab", "livekit", "192.168.22.32:8080")


def test_connection_fields_on_the_udp_lanes_name_the_robots_address() -> None:
    from asimov_cli.commands.status import connection_fields
    from asimov_cli.config import ConnectionOptions

    udp = ConnectionOptions(mode="udp", udp_host="192.168.22.32", saved_robot="lab")
    assert connection_fields(udp) == ("lab", "udp", "192.168.22.32")
    hybrid = ConnectionOptions(mode="hybrid", udp_host="10.0.0.5", manager="http://10.0.0.5")
    assert connection_fields(hybrid) == (None, "hybrid", "10.0.0.5")
