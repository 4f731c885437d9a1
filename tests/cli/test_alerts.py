"""`asimov alerts` against the simulator: what the user sees and the exit codes."""

from __future__ import annotations

import re

import pytest
from cli_helpers import FAST, Run, ndjson

from asimov_cli.commands.alerts import EXIT_CRITICAL
from asimov_cli.sim import SimRobot

HOT = ("--sim-set", "hot_joint=3")  # L_Knee starts at 85 °C: MOTOR_OVERTEMP, DAMP latched
WARM = ("--sim-set", "hot_joint=3", "--sim-set", "hot_joint_c=65")  # MOTOR_TEMP_HIGH only
COOLING = ("--sim-set", "time_scale=100")  # 85 °C falls below 70 °C within half a second
ALERT_KEYS = {
    "id",
    "name",
    "severity",
    "severity_name",
    "catalog_severity",
    "critical",
    "source_id",
    "joint",
    "value",
    "threshold",
    "first_set_us",
    "active_us",
    "description",
}
CLOCK = r"\d\d:\d\d:\d\d\.\d{3}"
COLOUR_CODE = re.compile(r"\x1b\[(?:[0-9]+;)*(?:3[0-8]|9[0-7])(?:;[0-9]+)*m")


def lines(text: str) -> list[str]:
    return [line.rstrip() for line in text.splitlines()]


def test_no_alerts_exits_0(run: Run, sim_robots: list[SimRobot]) -> None:
    result = run(*FAST, "alerts")
    assert result.exit_code == 0, result.stderr
    head, flags = lines(result.stdout)
    assert re.fullmatch(r"no active alerts \(telemetry #\d+, mode STAND\)", head)
    assert flags == "error_flags 0x00000000: none"
    assert result.stderr == ""
    assert [robot.commands for robot in sim_robots] == [[]]  # alerts only listens


def test_a_warning_is_listed_and_exits_0(run: Run) -> None:
    result = run(*FAST, *WARM, "alerts")
    assert result.exit_code == 0, result.stderr
    head, columns, row, flags = lines(result.stdout)
    assert head.startswith("1 active alert (telemetry #")
    assert columns.split() == ["SEVERITY", "ALERT", "SOURCE", "VALUE/THRESHOLD", "ACTIVE"]
    assert re.fullmatch(r"warning\s+MOTOR_TEMP_HIGH\s+L_Knee\s+65/60\s+\d+\.\d s", row)
    assert flags == "error_flags 0x00000000: none"


def test_a_critical_alert_exits_5_with_the_latched_damp(run: Run) -> None:
    result = run(*FAST, *HOT, "alerts")
    assert result.exit_code == EXIT_CRITICAL == 5, result.stderr
    head, _, first, second, flags = lines(result.stdout)
    assert re.fullmatch(r"2 active alerts, 1 critical \(telemetry #\d+, mode DAMP\)", head)
    assert re.fullmatch(r"critical\s+MOTOR_OVERTEMP\s+L_Knee\s+85/80\s+\d+\.\d s", first)
    assert re.fullmatch(r"warning\s+MOTOR_TEMP_HIGH\s+L_Knee\s+85/60\s+\d+\.\d s", second)
    assert flags == "error_flags 0x00000009: DAMP latched; critical faults MOTOR_OVERTEMP"
    assert result.stderr == ""


def test_severity_is_coloured_and_no_color_is_honoured(run: Run) -> None:
    coloured = run(*FAST, *HOT, "alerts", env={"FORCE_COLOR": "1"})
    assert "\x1b[1;31mcritical" in coloured.stdout and "\x1b[33mwarning" in coloured.stdout
    assert COLOUR_CODE.search(coloured.stdout)
    plain = run(*FAST, *HOT, "alerts", env={"FORCE_COLOR": "1", "NO_COLOR": "1"})
    # NO_COLOR drops colours (bold may stay, as no-color.org allows).
    assert plain.exit_code == 5 and "critical" in plain.stdout
    assert not COLOUR_CODE.search(plain.stdout)


def test_json_snapshot_is_one_object(run: Run) -> None:
    result = run(*FAST, *HOT, "alerts", "--json")
    assert result.exit_code == 5, result.stderr
    (snapshot,) = ndjson(result.stdout)
    assert list(snapshot) == [
        "protocol",
        "received_us",
        "sequence",
        "fw_timestamp_us",
        "fw_mode",
        "critical",
        "alerts",
        "error_flags",
    ]
    assert snapshot["fw_mode"] == "FW_MODE_DAMP" and snapshot["critical"] is True
    alerts = snapshot["alerts"]
    assert isinstance(alerts, list) and [a["name"] for a in alerts] == [
        "MOTOR_OVERTEMP",
        "MOTOR_TEMP_HIGH",
    ]
    overtemp = alerts[0]
    assert set(overtemp) == ALERT_KEYS
    assert (overtemp["joint"], overtemp["source_id"], overtemp["value"]) == ("L_Knee", 3, 85)
    assert overtemp["severity_name"] == "CRITICAL" and overtemp["critical"] is True
    assert isinstance(overtemp["active_us"], int) and overtemp["active_us"] >= 0
    assert snapshot["error_flags"] == {
        "value": 9,
        "damp_latched": True,
        "faults": ["MOTOR_OVERTEMP"],
    }
    quiet = run(*FAST, "alerts", "--json")
    assert quiet.exit_code == 0
    (calm,) = ndjson(quiet.stdout)
    assert calm["alerts"] == [] and calm["critical"] is False


def test_watch_streams_changes_until_count(run: Run) -> None:
    result = run(*FAST, *HOT, *COOLING, "alerts", "--watch", "--count", "4")
    # The overtemperature cleared as the knee cooled: nothing critical at the end.
    assert result.exit_code == 0, result.stderr
    shown = lines(result.stdout)
    assert len(shown) == 4
    assert re.fullmatch(
        rf"{CLOCK}  active   critical  MOTOR_OVERTEMP  L_Knee  85/80  active .+", shown[0]
    )
    assert re.fullmatch(
        rf"{CLOCK}  active   warning   MOTOR_TEMP_HIGH  L_Knee  85/60  active .+", shown[1]
    )
    assert re.fullmatch(
        rf"{CLOCK}  flags    error_flags 0x00000009: DAMP latched; critical faults MOTOR_OVERTEMP",
        shown[2],
    )
    assert re.fullmatch(
        rf"{CLOCK}  cleared  critical  MOTOR_OVERTEMP  L_Knee  85/80  after .+", shown[3]
    )


def test_watch_ending_with_a_critical_alert_active_exits_5(run: Run) -> None:
    result = run(*FAST, *HOT, "alerts", "--watch", "-n", "1")
    assert result.exit_code == 5, result.stderr
    assert len(lines(result.stdout)) == 1


def test_watch_json_is_one_object_per_change(run: Run) -> None:
    result = run(*FAST, *HOT, *COOLING, "alerts", "--watch", "--json", "--count", "4")
    assert result.exit_code == 0, result.stderr
    changes = ndjson(result.stdout)
    assert [c["change"] for c in changes] == ["active", "active", "error_flags", "cleared"]
    for change in changes:
        assert list(change) == [
            "change",
            "protocol",
            "received_us",
            "sequence",
            "fw_timestamp_us",
            "alert",
            "error_flags",
        ]
    assert changes[2]["alert"] is None
    assert changes[2]["error_flags"] == {
        "value": 9,
        "damp_latched": True,
        "faults": ["MOTOR_OVERTEMP"],
    }
    cleared = changes[3]["alert"]
    assert isinstance(cleared, dict) and cleared["name"] == "MOTOR_OVERTEMP"
    assert changes[3]["error_flags"] is None


def test_catalog_needs_no_robot(run: Run, sim_robots: list[SimRobot]) -> None:
    # No --sim, no URL, no credentials: nothing to connect to, and no need to.
    result = run("alerts", "--catalog")
    assert result.exit_code == 0, result.stderr
    shown = lines(result.stdout)
    assert shown[0].split() == ["ID", "NAME", "SEVERITY", "DESCRIPTION"]
    assert len(shown) == 1 + 48
    assert re.fullmatch(r"  2  MOTOR_OVERTEMP\s+critical  A motor became too hot\.", shown[3])
    assert re.fullmatch(r" 27  BMS_LOW_SOC\s+warning   Battery state of charge is low\.", shown[28])
    with_sim = run("--sim", "alerts", "--catalog")
    assert with_sim.exit_code == 0 and with_sim.stdout == result.stdout
    assert sim_robots == []  # not even the simulator was started


def test_catalog_json_is_ndjson(run: Run) -> None:
    result = run("alerts", "--catalog", "--json")
    assert result.exit_code == 0, result.stderr
    entries = ndjson(result.stdout)
    assert len(entries) == 48
    assert entries[2] == {
        "id": 2,
        "name": "MOTOR_OVERTEMP",
        "severity": "CRITICAL",
        "description": "A motor became too hot.",
    }
    assert {e["severity"] for e in entries} == {"CRITICAL", "WARNING", "INFO"}


def test_no_telemetry_is_exit_3(run: Run) -> None:
    result = run(*FAST, "--sim-set", "stop_telemetry_after_s=0", "alerts", "--timeout", "0.5")
    assert result.exit_code == 3
    assert result.stdout == ""
    assert result.stderr == "asimov: error: no telemetry within 0.5 s\n"


def test_watch_on_a_silent_link_warns_then_gives_up(run: Run) -> None:
    result = run(
        *FAST,
        *HOT,
        "--sim-set",
        "stop_telemetry_after_s=0.3",
        "alerts",
        "--watch",
        "--gap-timeout",
        "2.5",
    )
    assert result.exit_code == 1
    assert len(lines(result.stdout)) == 3  # the alerts active at the start, then silence
    assert result.stderr == (
        "asimov: warning: no telemetry for 2 s (link lost); waiting — Ctrl-C to stop\n"
        "asimov: error: telemetry stopped: nothing for 2.5 s (link lost)\n"
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--count", "2"), "asimov: error: --count needs --watch\n"),
        (
            ("--catalog", "--watch"),
            "asimov: error: --catalog and --watch cannot be used together\n",
        ),
        (("--watch", "--count", "0"), None),
        (("--timeout", "nan"), None),
        (("--timeout", "inf"), None),
        (("--gap-timeout", "-1"), None),
        (("--bogus",), None),
    ],
)
def test_bad_input_is_exit_2_and_nothing_is_sent(
    run: Run, sim_robots: list[SimRobot], args: tuple[str, ...], message: str | None
) -> None:
    result = run("--sim", "alerts", *args)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    if message is not None:
        assert result.stderr == message
    assert all(robot.commands == [] for robot in sim_robots)
    assert sim_robots == []  # refused before a robot was even started
