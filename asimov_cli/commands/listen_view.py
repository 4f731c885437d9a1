"""What `asimov listen` shows: a progress line on stderr while it records, then the result.

The progress line (a terminal only) is rewritten at most 10 times a second:
`00:03.2 / 00:10.0  -31 dBFS` (without `--duration`: `00:03.2  -31 dBFS`),
the level being the RMS of the audio since the line was last drawn. The
result is one line on stdout, or one JSON object with the keys file,
sample_rate, channels, frames, duration_s, bytes, track and ended_by
("duration", "signal", or "source": the recording played as the robot ended).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from asimov_cli.commands.output import write_line
from asimov_cli.model.text import escape_control

if TYPE_CHECKING:
    from asimov_cli.media.wav import WavWriter

REFRESH_S = 0.1


@dataclasses.dataclass(frozen=True)
class Listened:
    """A recording made: its file, format, length, how it ended ("duration", "signal", "source")."""

    path: Path
    sample_rate: int
    channels: int
    frames: int
    size: int
    track: str
    ended_by: str

    @property
    def duration_s(self) -> float:
        return self.frames / self.sample_rate


def describe_format(sample_rate: int, channels: int) -> str:
    """`16000 Hz mono`, `48000 Hz stereo`, `44100 Hz 4 channels`."""
    layout = {1: "mono", 2: "stereo"}.get(channels, f"{channels} channels")
    return f"{sample_rate} Hz {layout}"


def clock(seconds: float) -> str:
    """`mm:ss.d`, tenths rounded down (`03:07.4`)."""
    tenths = int(seconds * 10)
    minutes, rest = divmod(tenths, 600)
    return f"{minutes:02d}:{rest // 10:02d}.{rest % 10}"


def level_text(dbfs: float) -> str:
    """`-31 dBFS`, or `-inf dBFS` for digital silence."""
    return "-inf dBFS" if math.isinf(dbfs) else f"{dbfs:.0f} dBFS"


def progress_text(elapsed_s: float, duration_s: float | None, dbfs: float) -> str:
    """The progress line's text."""
    head = clock(elapsed_s) if duration_s is None else f"{clock(elapsed_s)} / {clock(duration_s)}"
    return f"{head}  {level_text(dbfs):>9}"


class LevelLine:
    """The progress line on stderr, drawn only when `enabled` (stderr is a terminal)."""

    def __init__(self, duration_s: float | None, *, enabled: bool) -> None:
        self.duration_s = duration_s
        self.enabled = enabled
        self._pending = bytearray()
        self._drawn_at = -math.inf
        self._shown = False

    def show(self, writer: WavWriter, pcm: bytes) -> None:
        """Note one chunk written; redraw if the last drawing is 0.1 s old."""
        if not self.enabled:
            return
        self._pending += pcm
        now = time.monotonic()
        if now - self._drawn_at < REFRESH_S:
            return
        from asimov_cli.media.levels import level_dbfs

        text = progress_text(writer.duration_s, self.duration_s, level_dbfs(bytes(self._pending)))
        self._pending.clear()
        self._drawn_at = now
        sys.stderr.write(f"\r\x1b[K{text}")
        sys.stderr.flush()
        self._shown = True

    def clear(self) -> None:
        """Erase the line (before the result is printed)."""
        if self._shown:
            sys.stderr.write("\r\x1b[K")
            sys.stderr.flush()
            self._shown = False


def listened_record(listened: Listened) -> dict[str, object]:
    """The `--json` object."""
    return {
        "file": str(listened.path),
        "sample_rate": listened.sample_rate,
        "channels": listened.channels,
        "frames": listened.frames,
        "duration_s": round(listened.duration_s, 3),
        "bytes": listened.size,
        "track": listened.track,
        "ended_by": listened.ended_by,
    }


def listened_line(listened: Listened) -> str:
    """`recorded 10.0 s of 16000 Hz mono to FILE (320,044 bytes; microphone "NAME")`."""
    how = describe_format(listened.sample_rate, listened.channels)
    return (
        f"recorded {listened.duration_s:.1f} s of {how} to {escape_control(str(listened.path))} "
        f'({listened.size:,} bytes; microphone "{escape_control(listened.track)}")'
    )


def print_listened(listened: Listened, *, as_json: bool) -> None:
    """The result on stdout."""
    if as_json:
        write_line(json.dumps(listened_record(listened), separators=(",", ":")))
    else:
        write_line(listened_line(listened))
