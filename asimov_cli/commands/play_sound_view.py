"""What `asimov play-sound` shows: a progress bar on stderr while it plays, then the result.

The bar (Rich, a terminal only, gone when it ends) counts the seconds handed
to the speaker. The result is one line on stdout, or one JSON object with the
keys file, sample_rate, channels, bits, duration_s, played_s and ended_by
("end", or "signal" when Ctrl-C silenced it: then it is printed before the
exit code 130).
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from asimov_cli.commands.listen_view import describe_format
from asimov_cli.commands.output import stderr_console, write_line
from asimov_cli.model.text import escape_control

if TYPE_CHECKING:
    from rich.progress import Progress, TaskID

    from asimov_cli.media.wav import WavInfo


@dataclasses.dataclass(frozen=True)
class Played:
    """A sound played: the file, its format, how much of it went out, how it ended."""

    path: Path
    info: WavInfo
    played_s: float
    ended_by: str


class PlayProgress:
    """A context manager around the playing: a Rich bar of `total_s` seconds on a terminal."""

    def __init__(self, total_s: float, *, enabled: bool | None = None) -> None:
        self.total_s = total_s
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._progress: Progress | None = None
        self._task: TaskID | None = None

    def __enter__(self) -> PlayProgress:
        if self.enabled:
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self._progress = Progress(
                TextColumn("playing"),
                BarColumn(),
                TextColumn("{task.completed:.1f} / {task.total:.1f} s"),
                TimeRemainingColumn(),
                console=stderr_console(),
                transient=True,
            )
            self._progress.start()
            self._task = self._progress.add_task("play", total=self.total_s)
        return self

    def update(self, seconds: float) -> None:
        """The speaker has been handed `seconds` of the sound."""
        if self._progress is not None and self._task is not None:
            self._progress.update(self._task, completed=seconds)

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None


def played_record(played: Played) -> dict[str, object]:
    """The `--json` object."""
    info = played.info
    return {
        "file": str(played.path),
        "sample_rate": info.sample_rate,
        "channels": info.channels,
        "bits": info.bits,
        "duration_s": round(info.duration_s, 3),
        "played_s": round(played.played_s, 3),
        "ended_by": played.ended_by,
    }


def played_line(played: Played) -> str:
    """`played FILE (2.0 s, 16000 Hz mono) on the robot's speaker`, or where it was silenced."""
    info = played.info
    what = f"{info.duration_s:.1f} s, {describe_format(info.sample_rate, info.channels)}"
    shown = escape_control(str(played.path))
    if played.ended_by == "signal":
        return f"silenced {shown} ({what}) after {played.played_s:.1f} s"
    return f"played {shown} ({what}) on the robot's speaker"


def print_played(played: Played, *, as_json: bool) -> None:
    """The result on stdout."""
    if as_json:
        write_line(json.dumps(played_record(played), separators=(",", ":")))
    else:
        write_line(played_line(played))
