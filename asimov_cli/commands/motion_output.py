"""What a motion command shows while it runs: a live status line on stderr, or NDJSON on stdout.

Human view: while the command runs, one status line on stderr that updates in
place (only when stderr is a terminal), then one summary line. `--json`: one
object per command sent (the final zero or STAND has `"final": true`), then
one `{"summary": {...}}` object, on stdout.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

from rich.live import Live
from rich.text import Text

from asimov_cli.commands.output import stderr_console, write_line
from asimov_cli.commands.signals import exit_code_for
from asimov_cli.model.text import escape_control

if TYPE_CHECKING:
    from asimov_cli.motion.ending import MotionResult, Sent
    from asimov_cli.wire import edge_cloud_pb2 as pb


def command_record(sent: Sent) -> dict[str, object]:
    """The NDJSON object for one sent command."""
    command = sent.command
    kind = command.WhichOneof("command") or ""
    record: dict[str, object] = {
        "sent": kind,
        "sequence": command.sequence,
        "timestamp_us": command.timestamp_us,
    }
    if kind == "velocity":
        from asimov_cli.wire.jsonify import shortest_float32

        velocity = command.velocity
        record |= {name: shortest_float32(getattr(velocity, name)) for name in ("vx", "vy", "vyaw")}
    elif kind == "mode":
        from asimov_cli.wire import edge_cloud_pb2 as pb

        record["mode"] = pb.Mode.Name(command.mode.mode)
    record |= {
        "elapsed_s": round(sent.elapsed_s, 4),
        "robot_mode": str(sent.mode),
        "link_age_ms": None if sent.link_age_s is None else round(sent.link_age_s * 1000, 1),
        "final": sent.final,
    }
    return record


def summary_record(result: MotionResult, exit_code: int) -> dict[str, object]:
    """The closing NDJSON object."""
    return {
        "summary": {
            "commands": result.commands,
            "elapsed_s": round(result.elapsed_s, 3),
            "reason": result.reason,
            "final_sequence": result.final_sequence,
            "final_error": result.final_error,
            "final_confirmed": result.final_confirmed,
            "final_sends": result.final_sends,
            "final_skipped": result.final_skipped,
            "protocol": result.protocol,
            "exit_code": exit_code,
        }
    }


class MotionStatus:
    """A status line on stderr, redrawn in place while the motion runs (terminals only)."""

    def __init__(self, render: Callable[[Sent], Text]) -> None:
        self._render = render
        self._console = stderr_console()
        self._live: Live | None = None

    def __enter__(self) -> MotionStatus:
        if self._console.is_terminal:
            self._live = Live(Text(""), console=self._console, transient=True, auto_refresh=False)
            self._live.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.__exit__(None, None, None)
            self._live = None

    def update(self, sent: Sent) -> None:
        """Redraw the line for the latest command."""
        if self._live is not None:
            self._live.update(self._render(sent), refresh=True)

    def note(self, line: str) -> None:
        """One closing line on stderr (after the live line is gone); room text escaped."""
        self.__exit__()
        self._console.print(Text(escape_control(line)))


@contextlib.contextmanager
def reporting(result: MotionResult, as_json: bool, summarize: Callable[[], None]) -> Iterator[None]:
    """Around a motion: on every way out, the closing line and (with --json) the summary.

    The summary carries the exit code the command is about to end with.
    """
    from asimov_cli.motion.ending import describe_ending

    code = 0
    try:
        yield
    except BaseException as error:
        code = exit_code_for(error)
        if result.reason == "not started":
            result.reason = describe_ending(error)
        raise
    finally:
        if result.commands or result.final_sequence is not None:
            summarize()
        if as_json:
            write_line(json.dumps(summary_record(result, code), separators=(",", ":")))


def json_sink(as_json: bool) -> Callable[[Sent], None]:
    """Writes each sent command as NDJSON when `as_json`, else does nothing."""
    if not as_json:
        return lambda sent: None
    return lambda sent: write_line(json.dumps(command_record(sent), separators=(",", ":")))


def _velocity_text(vx: float, vy: float, vyaw: float) -> str:
    return f"vx {vx:+.2f} vy {vy:+.2f} vyaw {vyaw:+.2f}"


def walk_line(sent: Sent) -> Text:
    """The live status line of a walk."""
    velocity = sent.command.velocity
    left = "until Ctrl-C" if sent.remaining_s is None else f"{sent.remaining_s:4.1f} s left"
    age = "-" if sent.link_age_s is None else f"{sent.link_age_s * 1000:.0f} ms"
    line = Text("walking ", style="bold")
    line.append(_velocity_text(velocity.vx, velocity.vy, velocity.vyaw))
    line.append(f"  {left}  robot {sent.mode}  link {age}  seq {sent.command.sequence}")
    return line


def final_words(result: MotionResult, what: str) -> str:
    """How the final command went: its sequence, or why it could not be sent."""
    if result.final_sequence is not None:
        confirmed: dict[bool | None, str] = {
            True: ", applied by the robot",
            False: ", not confirmed by the robot",
        }
        return (
            f"{what} sent (seq {result.final_sequence}{confirmed.get(result.final_confirmed, '')})"
        )
    if result.final_skipped is not None:
        return f"no {what} sent: {result.final_skipped}"
    if result.final_error is not None:
        return f"{what} NOT delivered ({result.final_error})"
    return f"no {what} needed"


def walk_summary(velocity: pb.VelocityCommand, result: MotionResult) -> str:
    """The closing line of a walk on stderr."""
    speed = _velocity_text(velocity.vx, velocity.vy, velocity.vyaw)
    return (
        f"walk: {result.reason} after {result.elapsed_s:.1f} s at {speed} "
        f"({result.commands} commands); {final_words(result, 'zero velocity')}"
        f"{protocol_words(result)}"
    )


def protocol_words(result: MotionResult) -> str:
    """`; sdk protocol` (or cloud) for a closing line, once the session knew it."""
    return f"; {result.protocol} protocol" if result.protocol else ""
