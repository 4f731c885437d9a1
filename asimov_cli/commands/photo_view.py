"""How `asimov photo` reports the file it saved: one line, or one JSON object.

JSON keys: file, format, width, height, bytes, age_ms, camera, sequence,
received_us, robot. A frame from a recording (`--replay`) has no age
(`age_ms` null): its line says when it was recorded instead. The camera's and
robot's names come from the link and are escaped in the human line.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
from pathlib import Path

from asimov_cli.commands.output import write_line
from asimov_cli.media.frames import VideoFrame
from asimov_cli.model.text import escape_control


@dataclasses.dataclass(frozen=True)
class PhotoTaken:
    """A frame saved: where, its bytes, and how old it was when taken (None: a recorded one)."""

    path: Path
    size: int
    frame: VideoFrame
    age_ms: float | None
    robot: str | None


def photo_record(taken: PhotoTaken) -> dict[str, object]:
    """The `--json` object."""
    from asimov_cli.media.image_files import image_format

    frame = taken.frame
    return {
        "file": str(taken.path),
        "format": image_format(taken.path),
        "width": frame.width,
        "height": frame.height,
        "bytes": taken.size,
        "age_ms": None if taken.age_ms is None else round(taken.age_ms, 1),
        "camera": frame.track,
        "sequence": frame.sequence,
        "received_us": frame.received_us,
        "robot": taken.robot,
    }


def photo_line(taken: PhotoTaken) -> str:
    """`saved FILE: WxH, N bytes; the frame was T ms old (camera "NAME")`."""
    frame = taken.frame
    if taken.age_ms is None:
        when = datetime.datetime.fromtimestamp(frame.received_us / 1e6)
        age = f"the frame was recorded at {when:%Y-%m-%d %H:%M:%S}"
    else:
        age = f"the frame was {taken.age_ms:.0f} ms old"
    return (
        f"saved {escape_control(str(taken.path))}: {frame.width}x{frame.height}, "
        f'{taken.size:,} bytes; {age} (camera "{escape_control(frame.track)}")'
    )


def print_photo(taken: PhotoTaken, *, as_json: bool) -> None:
    """The result on stdout."""
    if as_json:
        write_line(json.dumps(photo_record(taken), separators=(",", ":")))
    else:
        write_line(photo_line(taken))
