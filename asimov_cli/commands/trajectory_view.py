"""What `asimov play-trajectory` shows: the plan of a dry run, a progress bar, a closing line."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn
from rich.table import Table
from rich.text import Text

from asimov_cli.commands.motion_output import final_words, protocol_words
from asimov_cli.commands.output import stderr_console, stdout_console
from asimov_cli.model.text import escape_control

if TYPE_CHECKING:
    from asimov_cli.motion.ending import MotionResult, Sent
    from asimov_cli.motion.trajectory_plan import TrajectoryPlan


def _rad(value: float | None) -> str:
    return "-" if value is None else f"{value:+.3f}"


def print_plan(plan: TrajectoryPlan) -> None:
    """The dry run's report on stdout: timing, peak speed, ankle space, per-joint ranges."""
    from asimov_cli.motion.plan_summary import RAMP_AT_START

    console = stdout_console()
    ramp = RAMP_AT_START if plan.ramp_s is None else f"{plan.ramp_s:.2f} s"
    lines = [
        f"file        {plan.source}",
        f"keyframes   {plan.keyframe_count}, {plan.interp} interpolation"
        f"{', upper body only' if plan.upper_only else ''}",
        f"duration    {plan.duration_s:.2f} s + ramp ({ramp})",
        f"segments    {plan.segment_count} at {plan.rate_hz:g} Hz, each held "
        f"{plan.segment_duration_s * 1000:.0f} ms",
        f"ankles      {plan.ankle_space} space (motors A/B, as telemetry reports them)",
    ]
    peak = plan.peak
    if peak is not None:
        lines.append(
            f"peak speed  {peak.joint} {peak.speed:.2f} rad/s at {peak.at_s:.2f} s ({peak.span}); "
            f"allowed {peak.allowed:.2f} = {plan.speed_fraction:g} × "
            f"{peak.limit:g}{'' if peak.published else ' (unpublished: fallback)'}"
        )
    for line in lines:
        console.print(Text(line))
    table = Table("joint", "min rad", "max rad", box=None, pad_edge=False)
    for joint in plan.ranges:
        if joint.moved:
            table.add_row(joint.name, _rad(joint.low), _rad(joint.high))
    console.print(table)
    held = sum(1 for j in plan.ranges if not j.moved and "Ankle " not in j.name)
    if held:
        console.print(Text(f"{held} joints not named in the file hold their measured position"))


class TrajectoryProgress:
    """A Rich progress bar on stderr while the trajectory plays (terminals only)."""

    def __init__(self, plan: TrajectoryPlan, hold: bool) -> None:
        console = stderr_console()
        self._progress = Progress(
            TextColumn("trajectory"),
            BarColumn(),
            TaskProgressColumn(),
            TimeRemainingColumn(),
            TextColumn("{task.fields[status]}"),
            console=console,
            disable=not console.is_terminal,
            transient=True,
        )
        self._task = self._progress.add_task("play", total=plan.segment_count, status="")
        self._hold = hold

    def __enter__(self) -> TrajectoryProgress:
        self._progress.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self._progress.__exit__(None, None, None)

    def update(self, sent: Sent) -> None:
        """Advance by one segment; show the robot's mode and the link age."""
        age = "-" if sent.link_age_s is None else f"{sent.link_age_s * 1000:.0f} ms"
        status = f"robot {sent.mode}  link {age}"
        if self._hold and sent.remaining_s is None:
            status += "  holding: Ctrl-C to STAND"
        self._progress.update(self._task, advance=0 if sent.final else 1, status=status)


def play_summary(plan: TrajectoryPlan | None, result: MotionResult) -> None:
    """The closing line on stderr."""
    total = "" if plan is None else f" of {plan.segment_count}"
    line = (
        f"play-trajectory: {result.reason} after {result.elapsed_s:.1f} s "
        f"({result.commands}{total} segments sent); {final_words(result, 'STAND')}"
        f"{protocol_words(result)}"
    )
    stderr_console().print(Text(escape_control(line)))  # the reason can name a room identity
