"""`asimov dashboard` refuses what it cannot do before it opens anything (one line, exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_helpers import Run

from asimov_cli.sim import SimRobot


def test_without_a_terminal_it_says_so_and_sends_nothing(
    run: Run, sim_robots: list[SimRobot]
) -> None:
    result = run("--sim", "dashboard")
    assert result.exit_code == 2
    assert result.stderr == "asimov: error: the dashboard needs a terminal (stdin and stdout)\n"
    assert sim_robots == []  # no robot was even started


def test_a_soft_limit_beyond_the_wire_is_refused(run: Run) -> None:
    result = run("--sim", "dashboard", "--max-vx", "2.5")
    assert result.exit_code == 2
    assert result.stderr.startswith("asimov: error: --max-vx must be above 0")
    assert "Traceback" not in result.stderr


def test_a_bad_thresholds_file_is_one_line(run: Run, clean_env: Path) -> None:
    (clean_env / "dashboard.toml").write_text("[temperature]\nwarn_c = 90\ntrip_c = 80\n")
    result = run("--sim", "dashboard")
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and "dashboard.toml" in result.stderr


def test_an_unknown_camera_renderer_is_one_line(
    run: Run, sim_robots: list[SimRobot], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ASIMOV_CAMERA_GRAPHICS", "ascii-art")
    result = run("--sim", "dashboard", "--camera-panel")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: ASIMOV_CAMERA_GRAPHICS must be one of auto, halfblock, kitty, sixel; "
        "got 'ascii-art'\n"
    )
    assert sim_robots == []
