"""`asimov status`'s human view: verdict first, robot text escaped, no markup read from it."""

from __future__ import annotations

import io

from rich.console import Console

from asimov_cli.commands.status_view import render_status
from asimov_cli.model.readiness import Problem, Verdict
from asimov_cli.stats.status_window import StatusReport

NUMBERS: dict[str, object] = {
    "robot_mode": "DAMP",
    "armed": False,
    "battery_percent": 55.0,
    "faults": ["EVIL\x1b]52;c;aGk=\x07"],
    "alerts": ["[bold]x[/bold]\u202e"],
    "error_flags": 9,
    "max_joint_temp_c": 81.0,
    "state_rate_hz": 10.0,
    "state_age_s": 0.1,
    "fresh": True,
    "protocol": "sdk",
    "frames": 10,
    "frames_lost": 1,
    "clock_offset_ms": None,
}


def shown(report: StatusReport, color: bool = False) -> str:
    out = io.StringIO()
    console = Console(file=out, force_terminal=color, no_color=not color, width=200)
    console.print(render_status(report, (None, "livekit", "lab\x1b[2J:7880")))
    return out.getvalue()


def test_robot_text_is_escaped_and_never_read_as_markup() -> None:
    problem = Problem("faulted", "the firmware latched DAMP (EVIL\x1b]52;c;aGk=\x07)", False)
    text = shown(StatusReport(Verdict.FAULTED, (problem,), NUMBERS), color=True)
    assert "\x07" not in text and "\x1b]" not in text and "\u202e" not in text
    assert "EVIL\\x1b]52;c;aGk=\\x07" in text
    assert "[bold]x[/bold]\\u202e" in text  # shown as written, not as bold
    assert "lab\\x1b[2J:7880" in text


def test_the_verdict_comes_first_then_problems_then_numbers() -> None:
    problem = Problem("stale_state", "the latest state is 1.2 s old (limit 0.5 s)", True)
    lines = shown(StatusReport(Verdict.NOT_READY, (problem,), NUMBERS)).splitlines()
    assert lines[0].split()[:2] == ["NOT", "READY"]
    assert lines[1].strip() == "✗ stale_state  the latest state is 1.2 s old (limit 0.5 s)"
    assert lines[2].strip().startswith("robot mode DAMP   battery 55 %   hottest joint 81 °C")
    assert "error_flags 0x9" in lines[3]
    assert lines[4].strip().startswith("state 10.0 Hz, fresh (0.10 s old)   frames 10, lost 1")
