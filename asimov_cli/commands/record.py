"""`asimov record FILE.mcap`: record the robot's telemetry and system events to an MCAP file.

The recorder is the one every verb gets with the global `--record`
(asimov_cli/recording/writer.py); this verb only keeps the session open until
`--duration` is over, Ctrl-C or SIGTERM (each finishes a valid, indexed file
and exits 0), or the link is lost (the file is finished too; exit 1).
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.options import Camera, connection_options
from asimov_cli.commands.output import stderr_console, user_errors, write_line
from asimov_cli.commands.signals import run_motion, signal_received
from asimov_cli.config import ConnectionOptions
from asimov_cli.model.text import escape_control
from asimov_cli.recording.format import CAMERA_TOPIC, MICROPHONE_TOPIC
from asimov_cli.session.errors import UsageError
from asimov_cli.wire.protocols import WireProtocol

if TYPE_CHECKING:
    from asimov_cli.recording.writer import Recorder


def register(app: typer.Typer) -> None:
    """Add `record` to the root app."""
    app.command("record")(record)


def record(
    ctx: typer.Context,
    file: Annotated[
        Path,
        typer.Argument(metavar="FILE.mcap", help="The new recording (an existing file is kept)."),
    ],
    duration: Annotated[
        float | None,
        typer.Option(
            "--duration",
            min=0.001,
            metavar="S",
            help="Stop after S seconds (default: until Ctrl-C).",
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print what was recorded as one JSON object.")
    ] = False,
    camera: Camera = None,
    camera_fps: Annotated[
        float | None,
        typer.Option(
            "--record-camera-fps",
            metavar="N",
            help="The robot's camera at most N frames a second, as JPEGs (0: none). Default: 5.",
        ),
    ] = None,
    no_audio: Annotated[
        bool, typer.Option("--no-record-audio", help="Leave the robot's microphone out.")
    ] = False,
) -> None:
    """Record the robot's telemetry and system events to an MCAP file until Ctrl-C.

    The robot's camera (JPEGs, 5 a second) and microphone go in too, when its
    link carries them. The file opens in Foxglove and the `mcap` CLI, and plays back with
    `asimov --replay FILE.mcap tail telemetry` (or stats, alerts, diag, dashboard).
    Ctrl-C, SIGTERM and --duration end it with a complete file (exit 0).
    """
    options = connection_options(ctx, camera=camera)
    with user_errors():
        if options.record:
            raise UsageError("`asimov record FILE` already records: leave out --record")
        if options.replay:
            raise UsageError("--replay plays a recording; `asimov record` records a robot")
    recording = dataclasses.replace(
        options,
        record=str(file),
        record_camera_fps=options.record_camera_fps if camera_fps is None else camera_fps,
        record_audio=options.record_audio and not no_audio,
    )
    run_motion(_record(recording, duration, as_json))


async def _record(options: ConnectionOptions, duration: float | None, as_json: bool) -> None:
    import asyncio

    loop = asyncio.get_running_loop()
    progress = _Progress(sys.stderr.isatty())
    ended = "duration"
    async with open_session(options) as session:
        recorder: Recorder = session.taps[0]  # type: ignore[assignment]
        started = loop.time()
        try:
            while duration is None or loop.time() - started < duration:
                left = 1.0 if duration is None else duration - (loop.time() - started)
                await session.wait_for_alarm(min(1.0, left))
                session.raise_if_lost()
                if session.fault is not None:
                    raise session.fault
                progress.show(recorder, loop.time() - started)
        except asyncio.CancelledError:
            signum = signal_received()
            if signum is None:
                raise
            ended = "signal"  # Ctrl-C or SIGTERM: the usual way to end a recording
            task = asyncio.current_task()
            if task is not None:
                task.uncancel()  # handled: the session closes and the file is finished as usual
        finally:
            progress.clear()
        elapsed = loop.time() - started
    _summary(recorder, elapsed, ended, as_json)


class _Progress:
    """One line on a terminal's stderr, rewritten every second."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.shown = False

    def show(self, recorder: Recorder, elapsed: float) -> None:
        if self.enabled:
            sys.stderr.write(f"\r\x1b[Krecording {_counts(recorder)} ({elapsed:.0f} s)")
            sys.stderr.flush()
            self.shown = True

    def clear(self) -> None:
        if self.shown:
            sys.stderr.write("\r\x1b[K")
            sys.stderr.flush()


def _counts(recorder: Recorder) -> str:
    # The SDK protocol's frames are RobotState, and it has no system events.
    sdk = recorder.protocol is WireProtocol.SDK
    flows = (
        f"{recorder.frames} state frames"
        if sdk
        else f"{recorder.frames} telemetry frames, {recorder.counts['events']} events"
    )
    media = ""
    if recorder.counts[CAMERA_TOPIC]:
        media += f", {recorder.counts[CAMERA_TOPIC]} camera frames"
    if recorder.counts[MICROPHONE_TOPIC]:
        media += f", {recorder.seconds[MICROPHONE_TOPIC]:.1f} s of audio"
    path = escape_control(str(recorder.path))
    return f"{flows}{media}, {recorder.size / 1024:.1f} KiB to {path}"


def _summary(recorder: Recorder, elapsed: float, ended: str, as_json: bool) -> None:
    if as_json:
        write_line(
            json.dumps(
                {
                    "file": str(recorder.path),
                    "protocol": str(recorder.protocol),
                    "telemetry": recorder.frames,
                    "events": recorder.counts["events"],
                    "commands": recorder.counts["commands"],
                    "camera_frames": recorder.counts[CAMERA_TOPIC],
                    "audio_s": round(recorder.seconds[MICROPHONE_TOPIC], 3),
                    "bytes": recorder.size,
                    "duration_s": round(elapsed, 3),
                    "ended_by": ended,
                }
            )
        )
        return
    stderr_console().print(f"recorded {_counts(recorder)} in {elapsed:.1f} s", markup=False)
