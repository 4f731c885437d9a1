"""`asimov photo`: save the camera's next frame as a PNG or JPEG file.

The frame is the first to arrive after the subscription began: the link keeps
no earlier one, so a photo is never older than the wait for it. The file is
written whole beside its target and moved into place (a reader never sees half
a picture); an existing file is refused unless `--force`, and a default name
that is taken gets `-2`, `-3`... (two photos in one second).

Exit codes: 0 saved, 1 the file could not be written or the link failed,
2 bad input (checked before connecting), 3 no camera or no frame within
`--timeout`, 130 Ctrl-C.
"""

from __future__ import annotations

import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.media_common import (
    MEDIA_TIMEOUT_S,
    Force,
    check_new_file,
    media_of,
    robot_name,
)
from asimov_cli.commands.options import Camera, connection_options
from asimov_cli.commands.output import user_errors
from asimov_cli.commands.signals import run_motion
from asimov_cli.session.errors import AsimovError, NoCamera, UsageError

if TYPE_CHECKING:
    from asimov_cli.config import ConnectionOptions
    from asimov_cli.media.frames import VideoFrame
    from asimov_cli.session.media import MediaLink


def register(app: typer.Typer) -> None:
    """Add `photo` to the root app."""
    app.command("photo")(photo)


def photo(
    ctx: typer.Context,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            metavar="FILE",
            help="Where to save it: .png or .jpg/.jpeg decides the format "
            "(default: <robot>-YYYYmmdd-HHMMSS.png here).",
        ),
    ] = None,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout",
            min=0.001,
            max=86_400.0,
            metavar="S",
            help="Seconds to wait for the camera and its next frame.",
        ),
    ] = MEDIA_TIMEOUT_S,
    camera: Camera = None,
    force: Force = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print what was saved as one JSON object.")
    ] = False,
) -> None:
    """Save the camera's next frame (never an earlier one) as a PNG or JPEG file.

    It prints the file's path, the picture's size (pixels and bytes), how old
    the frame was when it was taken, and the camera's track name. Works on a
    recording too (`--replay FILE.mcap` with a camera in it).
    """
    with user_errors():
        if output is not None:
            from asimov_cli.media.image_files import ImageFileError, image_format

            try:
                image_format(output)
            except ImageFileError as error:
                raise UsageError(str(error)) from None
            check_new_file(output, force=force)
    conn = connection_options(ctx, needs_state=False)
    run_motion(_photo(conn, output, timeout, camera, force, as_json))


async def next_frame(media: MediaLink, *, camera: str | None, timeout: float) -> VideoFrame:
    """The first frame of `camera` (None: the robot's first) to arrive from now on.

    One deadline, `timeout` seconds, covers both the track's publication and
    the frame: NoCamera (exit 3) when either is late; UsageError when the robot
    has cameras and none is named `camera`.
    """
    import asyncio

    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    arrived: asyncio.Future[VideoFrame] = loop.create_future()

    def on_frame(frame: VideoFrame) -> None:
        if not arrived.done():
            arrived.set_result(frame)

    subscription = await media.watch_camera(on_frame, camera=camera, timeout=timeout)
    try:
        try:
            async with asyncio.timeout_at(deadline):  # not wait_for: it can swallow a Ctrl-C
                return await arrived
        except TimeoutError:
            named = f"camera {camera!r}" if camera is not None else "the robot's camera"
            raise NoCamera(f"{named} sent no frame within {timeout:g} s") from None
    finally:
        await subscription.close()


async def _photo(
    conn: ConnectionOptions,
    output: Path | None,
    timeout: float,
    camera: str | None,
    force: bool,
    as_json: bool,
) -> None:
    from asimov_cli.commands.photo_view import PhotoTaken, print_photo
    from asimov_cli.wire.codec import now_us

    async with open_session(conn) as session:
        media = media_of(session.transport, NoCamera, "camera")
        frame = await next_frame(media, camera=camera, timeout=timeout)
        # A recorded frame's time is when it was recorded: its age would be the recording's.
        recorded = session.transport.is_recording
        age_ms = None if recorded else (now_us() - frame.received_us) / 1000
        robot = robot_name(conn, session.transport)
        path, size = await _save(frame, output, robot, force)
    print_photo(PhotoTaken(path, size, frame, age_ms, robot), as_json=as_json)


async def _save(
    frame: VideoFrame, output: Path | None, robot: str | None, force: bool
) -> tuple[Path, int]:
    """Write the frame (off the event loop: encoding a large one takes a while)."""
    import asyncio

    from asimov_cli.media.image_files import photo_file_name, save_frame, unused_path
    from asimov_cli.model.text import escape_control

    if output is None:
        taken = datetime.datetime.fromtimestamp(frame.received_us / 1e6)
        path = unused_path(Path(), photo_file_name(robot, taken))
    else:
        path = output
    try:
        size = await asyncio.to_thread(save_frame, frame, path, overwrite=force)
    except FileExistsError:
        shown = escape_control(str(path))
        raise UsageError(f"{shown} exists; pass --force to replace it") from None
    except OSError as error:
        reason = error.strerror or str(error)
        raise AsimovError(f"cannot write {escape_control(str(path))}: {reason}") from None
    return path, size
