"""`asimov alerts` and `asimov diag` against `asimov sim` over a real livekit-server.

The robot is a separate process with a motor that starts hot, so its telemetry
carries a critical alert; both verbs only listen, which the robot's command
record confirms.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import test_cli_livekit
from test_cli_livekit import robot, run

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room


def test_alerts_reports_a_hot_motor_and_exits_5(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--set", "hot_joint=3", "--record", str(record)):
        result = run(env, "alerts", "--json")
        human = run(env, "alerts")
    assert result.returncode == 5, result.stderr
    snapshot = json.loads(result.stdout)
    assert snapshot["critical"] is True
    names = {alert["name"]: alert for alert in snapshot["alerts"]}
    assert names["MOTOR_OVERTEMP"]["joint"] == "L_Knee"
    assert names["MOTOR_OVERTEMP"]["value"] >= 80
    assert snapshot["error_flags"]["damp_latched"] is True
    assert human.returncode == 5
    assert "MOTOR_OVERTEMP" in human.stdout and "L_Knee" in human.stdout
    assert not record.exists() or record.read_text() == ""  # it only listened


def test_diag_shows_the_robots_diagnostics_and_the_link(
    env: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):
        result = run(env, "diag", "--window", "1.5", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    diagnostics = report["diagnostics"]
    assert diagnostics["cloud_connected"] is True and len(diagnostics["can_health"]) == 4
    assert diagnostics["onnx_count"] > 0 and diagnostics["onnx_avg_ms"] > 0
    link = report["link"]
    assert link["frames"] >= 5 and 5 < link["rate_hz"] < 15  # 10 Hz, generously
    assert link["sequence"]["lost"] == 0
    assert not record.exists() or record.read_text() == ""
