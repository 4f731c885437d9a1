"""What the camera, microphone and speaker verbs (photo, listen, play-sound) share.

The output file's checks (made before connecting, so a bad name costs no
join), `--force`, the robot's name for a default file name, and the
session's media link with the error each verb gives when the link has none.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.config import ConnectionOptions
    from asimov_cli.session.errors import NotReached
    from asimov_cli.session.media import MediaLink
    from asimov_cli.session.transport import Transport

Force = Annotated[
    bool,
    typer.Option("--force", "-f", help="Replace the file if it exists (default: refuse)."),
]
MEDIA_TIMEOUT_S = 5.0


def check_new_file(path: Path, *, force: bool) -> None:
    """UsageError unless `path` can be a new file: its folder exists, it does not (or `force`)."""
    from asimov_cli.model.text import escape_control

    shown = escape_control(str(path))
    if path.is_dir():
        raise UsageError(f"{shown} is a folder; name a file")
    if os.path.lexists(path) and not force:
        raise UsageError(f"{shown} exists; pass --force to replace it")
    folder = path.parent
    if not folder.is_dir():
        missing = escape_control(str(folder))
        raise UsageError(f"cannot write {shown}: the folder {missing} is missing")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"cannot write {shown}: the folder is not writable")


def robot_name(options: ConnectionOptions, transport: Transport) -> str | None:
    """What to call the robot in a file name: its saved name, else who the link says it is.

    Untrusted (a participant identity comes from the room): the caller makes it safe.
    """
    if options.saved_robot:
        return options.saved_robot
    about = transport.metadata()
    for key in ("robot_identity", "room_robot_identity", "room", "room_room", "host"):
        if about.get(key):
            return about[key]
    return None


def media_of(transport: Transport, missing: type[NotReached], what: str) -> MediaLink:
    """The link's camera, microphone and speaker; `missing` (exit 3) when it carries none."""
    media = transport.media
    if media is None:
        if transport.is_recording:
            raise missing(f"{transport.description} holds no {what}")
        raise missing(
            f"{transport.description} carries no {what}: the robot's media come over its "
            "LiveKit room (livekit or hybrid mode, not UDP alone)"
        )
    return media
