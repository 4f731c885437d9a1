"""`asimov diag` against the simulator: the diagnostics tables, the link, JSON and exit codes."""

from __future__ import annotations

import re

import pytest
from cli_helpers import FAST, Run, ndjson

from asimov_cli.sim import SimRobot
from asimov_cli.wire import edge_cloud_pb2 as pb

# Diagnostics every 0.1 s of real time, telemetry at 50 Hz.
QUICK = (*FAST, "--sim-set", "diagnostics_every_s=0.1")
DIAGNOSTICS_FIELDS = [f.name for f in pb.EdgeDiagnostics.DESCRIPTOR.fields]
LINK_KEYS = [
    "measured_s",
    "frames",
    "span_s",
    "rate_hz",
    "interval_ms",
    "fw_age_ms",
    "sequence",
    "applied_cmd",
]


def lines(text: str) -> list[str]:
    return [line.rstrip() for line in text.splitlines()]


def test_human_view_shows_diagnostics_can_buses_and_link(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run(*QUICK, "diag", "--window", "0.5")
    assert result.exit_code == 0, result.stderr
    shown = lines(result.stdout)
    assert re.fullmatch(
        r"Edge diagnostics  \(event #\d+, received \d\d:\d\d:\d\d\.\d{3}\)", shown[0]
    )
    assert shown[1:8] == [
        "controller   none",
        "provisioned  yes",
        "cloud        connected",
        "BLE          not connected",
        "camera       active",
        "mic          active",
        shown[7],
    ]
    assert re.fullmatch(
        r"ONNX         avg \d+\.\d\d ms, max \d+\.\d\d ms, \d+ inferences", shown[7]
    )
    assert shown[8] == ""
    assert shown[9].split() == [
        "CAN",
        "BUS",
        "FRAMES",
        "SENT",
        "FRAMES",
        "RECEIVED",
        "ERRORS",
        "BUS-OFFS",
    ]
    buses = [line.split() for line in shown[10:14]]
    assert [bus[0] for bus in buses] == ["0", "1", "2", "3"]
    assert all(int(bus[1]) >= int(bus[2]) > 0 for bus in buses)
    assert shown[14] == ""
    assert re.fullmatch(r"Link  \(measured here over 0\.\d s\)", shown[15])
    assert re.fullmatch(
        r"telemetry    \d+\.\d frames/s, \d+ frames, interval \d+\.\d–\d+\.\d ms \(p50 \d+\.\d\)",
        shown[16],
    )
    assert re.fullmatch(r"fw_age_ms    p50 \d, p95 \d, max \d", shown[17])
    assert shown[18] == "sequence     0 lost, 0 reordered, 0 duplicates"
    assert shown[19] == "applied_cmd  none (no command applied yet)"
    assert len(shown) == 20
    assert result.stderr == ""
    assert [robot.commands for robot in sim_robots] == [[]]  # diag only listens


def test_json_is_one_object_with_the_exact_diagnostics_and_the_link(run: Run) -> None:
    result = run(*QUICK, "--sim-set", "drop_fraction=0.3", "diag", "--window", "0.5", "--json")
    assert result.exit_code == 0, result.stderr
    (report,) = ndjson(result.stdout)
    keys = ["protocol", "received_us", "sequence", "timestamp_us", "diagnostics", "link"]
    assert list(report) == keys and report["protocol"] == "cloud"
    diagnostics = report["diagnostics"]
    assert isinstance(diagnostics, dict) and list(diagnostics) == DIAGNOSTICS_FIELDS
    assert len(diagnostics["can_health"]) == 4 and diagnostics["provisioned"] is True
    link = report["link"]
    assert isinstance(link, dict) and list(link) == LINK_KEYS
    assert link["measured_s"] >= 0.5 and link["frames"] >= 10
    assert 20 <= link["rate_hz"] <= 80  # 50 Hz less the drops, on a busy machine
    assert set(link["interval_ms"]) == {"min", "p50", "max"}
    assert set(link["fw_age_ms"]) == {"p50", "p95", "max"}
    sequence = link["sequence"]
    # 30 % of the frames are dropped on the way: every gap is counted as lost.
    assert sequence["lost"] > 0 and sequence["reordered"] == 0
    assert link["frames"] + sequence["lost"] == sequence["last"] - sequence["first"] + 1
    assert link["applied_cmd"] is None


def test_watch_reports_each_diagnostics_event_until_count(run: Run) -> None:
    result = run(*QUICK, "diag", "--window", "0.2", "--watch", "--count", "3", "--json")
    assert result.exit_code == 0, result.stderr
    reports = ndjson(result.stdout)
    assert len(reports) == 3
    sequences = [report["sequence"] for report in reports]
    assert sequences == sorted(sequences) and len(set(sequences)) == 3
    # After the first, each report covers the link since the one before.
    assert all(report["link"]["measured_s"] < 0.5 for report in reports[1:])  # type: ignore[index]
    human = run(*QUICK, "diag", "--window", "0.2", "--watch", "-n", "2")
    assert human.exit_code == 0, human.stderr
    assert human.stdout.count("Edge diagnostics  (event #") == 2


def test_no_diagnostics_is_exit_3(run: Run) -> None:
    result = run(*FAST, "--sim-set", "diagnostics_every_s=100", "diag", "--timeout", "0.5")
    assert result.exit_code == 3
    assert result.stdout == ""
    assert result.stderr == "asimov: error: no diagnostics within 0.5 s\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--count", "2"), "asimov: error: --count needs --watch\n"),
        (("--window", "0"), None),
        (("--window", "nan"), None),
        (("--window", "inf"), None),
        (("--timeout", "-1"), None),
        (("--timeout", "inf"), None),
        (("--watch", "--count", "0"), None),
    ],
)
def test_bad_input_is_exit_2_and_nothing_is_sent(
    run: Run, sim_robots: list[SimRobot], args: tuple[str, ...], message: str | None
) -> None:
    result = run("--sim", "diag", *args)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    if message is not None:
        assert result.stderr == message
    assert sim_robots == []  # refused before a robot was started
