"""Camera frames as PNG or JPEG files: the format by the name, atomic writes, default names.

A file is encoded in memory (Pillow), written to a temporary file beside the
target, flushed to disk, then moved into place in one step, so a reader (or
a crash) never sees half a picture. Without `overwrite` the move refuses an
existing file even if one appeared since it was checked.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os
import re
import secrets
from pathlib import Path

from asimov_cli.media.frames import VideoFrame

IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG"}
JPEG_QUALITY = 90
ROBOT_NAME_MAX = 48
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


class ImageFileError(ValueError):
    """A file name this program cannot write a picture to; one line."""


def image_format(path: Path) -> str:
    """ "PNG" or "JPEG", by the file's extension (any case); ImageFileError for the rest."""
    found = IMAGE_FORMATS.get(path.suffix.lower())
    if found is None:
        shown = f"{path.suffix!r}" if path.suffix else "no extension"
        raise ImageFileError(
            f"a photo is saved as PNG or JPEG: the file name must end in .png, .jpg or .jpeg "
            f"(it has {shown})"
        )
    return found


def encode_frame(frame: VideoFrame, image_format: str) -> bytes:
    """The frame as the bytes of a PNG or JPEG file."""
    from PIL import Image  # Pillow loads only when a picture is written

    picture = Image.frombuffer("RGB", (frame.width, frame.height), frame.rgb, "raw", "RGB", 0, 1)
    out = io.BytesIO()
    if image_format == "JPEG":
        picture.save(out, "JPEG", quality=JPEG_QUALITY)
    else:
        picture.save(out, "PNG")
    return out.getvalue()


def write_atomically(path: Path, data: bytes, *, overwrite: bool = False) -> None:
    """Put `data` at `path` in one step; FileExistsError if it exists and not `overwrite`.

    The new file gets the usual permissions (0666 less the umask).
    """
    temp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as file:
            file.write(data)
            file.flush()
            os.fsync(file.fileno())
        if overwrite:
            os.replace(temp, path)
        else:
            _move_unless_exists(temp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp)


def _move_unless_exists(temp: Path, path: Path) -> None:
    try:
        os.link(temp, path)  # fails if `path` exists, with no window for a race
    except FileExistsError:
        raise
    except OSError:
        # A filesystem without hard links (FAT, some network mounts): check, then move.
        if os.path.lexists(path):
            raise FileExistsError(path) from None
        os.replace(temp, path)


def save_frame(frame: VideoFrame, path: Path, *, overwrite: bool = False) -> int:
    """Write `frame` to `path` as its extension says; the file's size in bytes.

    ImageFileError for an extension that is neither PNG nor JPEG, FileExistsError
    for an existing file without `overwrite`, OSError when it cannot be written.
    """
    data = encode_frame(frame, image_format(path))
    write_atomically(path, data, overwrite=overwrite)
    return len(data)


def safe_robot_name(name: str | None) -> str:
    """`name` reduced to letters, digits, `.`, `_` and `-`, fit for a file name; else "robot".

    Runs of other characters become one `-`; leading dots and dashes go (no
    hidden file, nothing a shell reads as an option).
    """
    cleaned = _UNSAFE.sub("-", name or "").lstrip(".-")[:ROBOT_NAME_MAX].rstrip(".-")
    return cleaned or "robot"


def photo_file_name(robot: str | None, when: datetime.datetime, extension: str = ".png") -> str:
    """`<robot>-YYYYmmdd-HHMMSS.png`: the robot's safe name and the time a frame was taken."""
    return f"{safe_robot_name(robot)}-{when:%Y%m%d-%H%M%S}{extension}"


def unused_path(directory: Path, name: str) -> Path:
    """`directory/name`, or with `-2`, `-3`... before the extension when that exists."""
    candidate = directory / name
    stem, suffix = Path(name).stem, Path(name).suffix
    n = 1
    while os.path.lexists(candidate):
        n += 1
        candidate = directory / f"{stem}-{n}{suffix}"
    return candidate
