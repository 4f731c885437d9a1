"""How `asimov status` looks to people: the verdict first, then the problems, then the numbers.

Everything is built as Rich `Text` (never markup), and every string that came
from the robot is escaped (asimov_cli.model.text.escape_control), so an alert
name or a fault cannot move the cursor or inject styles.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Group
from rich.text import Text

from asimov_cli.model.text import escape_control

if TYPE_CHECKING:
    from asimov_cli.stats.status_window import StatusReport

_COLOURS = {"READY": "green", "NOT READY": "yellow", "FAULTED": "red"}


def render_status(
    report: StatusReport, where: tuple[str | None, str, str | None], *, watching: bool = False
) -> Group:
    """The report as lines: a coloured verdict badge, one line per problem, the key numbers."""
    verdict = str(report.verdict)
    colour = _COLOURS[verdict]
    robot, lane, host = where
    head = Text()
    head.append(f"  {verdict}  ", style=f"bold reverse {colour}")
    head.append("  ")
    head.append(escape_control(" · ".join(x for x in (robot, lane, host) if x)), style="dim")
    lines: list[Text] = [head]
    for problem in report.problems:
        line = Text("  ")
        mark, style = ("✗", "bold yellow") if problem.blocking else ("!", "yellow")
        if problem.code == "faulted":
            style = "bold red"
        line.append(f"{mark} {problem.code}", style=style)
        line.append(f"  {escape_control(problem.message)}")
        lines.append(line)
    if not report.problems:
        lines.append(Text("  no problems", style="green"))
    if report.numbers["robot_mode"] is not None:  # nothing to tell before the first state
        lines.extend(_numbers(report.numbers))
    if watching:
        lines.append(Text("q or Ctrl-C to quit", style="dim"))
    return Group(*lines)


def _numbers(n: dict[str, object]) -> list[Text]:
    mode = n["robot_mode"]
    armed = {True: "armed", False: "not armed", None: "armed unknown"}[_bool(n["armed"])]
    battery = n["battery_percent"]
    hottest = n["max_joint_temp_c"]
    first = Text("  robot mode ")
    first.append(escape_control(str(mode)) if mode is not None else "-", style="bold")
    if mode in ("STAND", "MOVE"):
        first.append(f" ({armed})")
    first.append(f"   battery {_number(battery, '.0f', ' %')}")
    first.append(f"   hottest joint {_number(hottest, '.0f', ' °C')}")
    faults = ", ".join(escape_control(str(f)) for f in _list(n["faults"])) or "none"
    alerts = ", ".join(escape_control(str(a)) for a in _list(n["alerts"])) or "none"
    flags = n["error_flags"]
    second = Text(f"  faults {faults}   alerts {alerts}")
    if isinstance(flags, int) and flags:
        second.append(f"   error_flags {flags:#x}")
    age = n["state_age_s"]
    fresh = "fresh" if n["fresh"] else "stale" if age is not None else "no state"
    third = Text(f"  state {n['state_rate_hz']} Hz, {fresh}")
    if isinstance(age, float | int):
        third.append(f" ({age:.2f} s old)")
    third.append(f"   frames {n['frames']}, lost {n['frames_lost']}")
    offset = n["clock_offset_ms"]
    if isinstance(offset, float | int):
        third.append(f"   edge clock {offset:+.1f} ms")
    if n.get("protocol"):
        third.append(f"   {n['protocol']} protocol")
    return [first, second, third]


def _bool(value: object) -> bool | None:
    return value if isinstance(value, bool) else None


def _list(value: object) -> list[object]:
    return list(value) if isinstance(value, list) else []


def _number(value: object, spec: str, unit: str) -> str:
    if isinstance(value, float | int) and not isinstance(value, bool):
        return f"{value:{spec}}{unit}"
    return "not reported"
