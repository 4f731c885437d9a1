"""`asimov listen -o FILE.wav`: record the robot's microphone to a WAV file.

The file takes the rate and channel count of the first audio that arrives
(the robot publishes neither ahead); if a later chunk has others, the
recording stops there with an error (exit 1) and the file keeps everything
before it. It is written as the audio comes, its header patched after every
chunk, so it is a valid WAV at every moment. As `asimov record` does, Ctrl-C,
SIGTERM and `--duration` are the usual ways to end it: the chunks that arrived
before the signal are written and the command exits 0. The file is made when
the first audio arrives: no microphone (exit 3) leaves none.

Exit codes: 0 recorded, 1 the rate changed, the file could not be written or
the link failed, 2 bad input (checked before connecting), 3 no microphone or
no audio for `--timeout` seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.listen_view import Listened, describe_format
from asimov_cli.commands.media_common import MEDIA_TIMEOUT_S, Force, check_new_file, media_of
from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import user_errors
from asimov_cli.commands.signals import run_motion, signal_received
from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import AsimovError, AudioFormatChanged, NoMicrophone, UsageError

if TYPE_CHECKING:
    import asyncio

    from asimov_cli.config import ConnectionOptions
    from asimov_cli.media.frames import AudioChunk
    from asimov_cli.media.wav import WavWriter
    from asimov_cli.session.media import MediaLink

_TICK_S = 0.25  # how often a silent link is looked at (lost? stalled?)


def register(app: typer.Typer) -> None:
    """Add `listen` to the root app."""
    app.command("listen")(listen)


def listen(
    ctx: typer.Context,
    output: Annotated[
        Path,
        typer.Option("--output", "-o", metavar="FILE.wav", help="The WAV file to record to."),
    ],
    duration: Annotated[
        float | None,
        typer.Option(
            "--duration",
            min=0.001,
            max=86_400.0,
            metavar="S",
            help="Stop after S seconds of audio (default: until Ctrl-C).",
        ),
    ] = None,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout",
            min=0.001,
            max=86_400.0,
            metavar="S",
            help="Seconds to wait for the microphone, and the longest silence of the link "
            "before giving up.",
        ),
    ] = MEDIA_TIMEOUT_S,
    force: Force = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print what was recorded as one JSON object.")
    ] = False,
) -> None:
    """Record the robot's microphone to a WAV file until Ctrl-C (or --duration).

    The file has the microphone's own rate and channel count, and is a valid
    WAV at every moment: Ctrl-C, SIGTERM and --duration end it with all the
    audio heard until then (exit 0). A progress line (time, level in dBFS)
    shows on stderr when it is a terminal.
    """
    with user_errors():
        if output.suffix.lower() != ".wav":
            raise UsageError(
                f"{escape_control(str(output))}: `asimov listen` writes WAV: name a .wav file"
            )
        check_new_file(output, force=force)
    conn = connection_options(ctx, needs_state=False)
    run_motion(_listen(conn, output, duration, timeout, force, as_json))


Progress = Callable[["WavWriter", bytes], None]


async def record_microphone(
    media: MediaLink,
    path: Path,
    *,
    duration: float | None = None,
    timeout: float = MEDIA_TIMEOUT_S,
    overwrite: bool = False,
    progress: Progress | None = None,
    check_link: Callable[[], None] = lambda: None,
    source_ended: Callable[[], bool] = lambda: False,
    by_signal: Callable[[], bool] = lambda: signal_received() is not None,
) -> Listened:
    """Record the microphone to `path` until `duration` seconds of audio, or a signal.

    `progress(writer, pcm)` is called after each chunk is written;
    `check_link()` raises when the link is gone; `source_ended()` is True once
    a recording played as the robot is over (what it had is kept, "source");
    `by_signal()` says whether a cancellation is a signal that ends the
    recording. NoMicrophone (exit 3) when no
    track or no audio comes within `timeout`, or none for `timeout` later on.
    """
    import asyncio

    queue: asyncio.Queue[AudioChunk] = asyncio.Queue()
    subscription = await media.listen(queue.put_nowait, timeout=timeout)
    recorder = _Recorder(path, duration, overwrite, progress)
    try:
        try:
            while not recorder.done:
                chunk = await _next_chunk(queue, recorder, timeout, check_link, source_ended)
                if chunk is None:
                    recorder.ended_by = "source"
                    break
                recorder.write(chunk)
        except asyncio.CancelledError:
            if not by_signal() or recorder.writer is None:
                raise  # not a signal, or nothing recorded yet: no file, exit 130
            while not queue.empty() and not recorder.done:  # what came before the signal
                recorder.write(queue.get_nowait())
            recorder.ended_by = "signal"
            task = asyncio.current_task()
            if task is not None:
                task.uncancel()  # handled: the subscription closes, the file is complete
    finally:
        await subscription.close()
        recorder.close()
    return recorder.result()


async def _next_chunk(
    queue: asyncio.Queue[AudioChunk],
    recorder: _Recorder,
    timeout: float,
    check_link: Callable[[], None],
    source_ended: Callable[[], bool],
) -> AudioChunk | None:
    """The next chunk, None when the source ended; NoMicrophone after `timeout` s without one."""
    import asyncio

    loop = asyncio.get_running_loop()
    give_up = loop.time() + timeout
    while True:
        try:
            # asyncio.timeout, not wait_for: on 3.11 wait_for can swallow a Ctrl-C that
            # lands as a chunk arrives. A cancelled get leaves its chunk in the queue.
            async with asyncio.timeout(min(_TICK_S, max(give_up - loop.time(), 0.0))):
                return await queue.get()
        except TimeoutError:
            check_link()
            if source_ended() and queue.empty() and recorder.writer is not None:
                return None
            if loop.time() >= give_up:
                raise NoMicrophone(recorder.silent_for(timeout)) from None


class _Recorder:
    """The WAV being written: made at the first chunk, which fixes its rate and channels."""

    def __init__(
        self, path: Path, duration: float | None, overwrite: bool, progress: Progress | None
    ) -> None:
        self.path = path
        self.duration = duration
        self.overwrite = overwrite
        self.progress = progress
        self.writer: WavWriter | None = None
        self.track = ""
        self.done = False
        self.ended_by = "duration"

    def write(self, chunk: AudioChunk) -> None:
        writer = self.writer
        if writer is None:
            writer = self.writer = self._create(chunk)
            self.track = chunk.track
        elif (chunk.sample_rate, chunk.channels) != (writer.sample_rate, writer.channels):
            was = describe_format(writer.sample_rate, writer.channels)
            now = describe_format(chunk.sample_rate, chunk.channels)
            raise AudioFormatChanged(
                f"the microphone changed from {was} to {now} after {writer.duration_s:.1f} s: "
                f"stopped; {escape_control(str(self.path))} holds the audio before"
            )
        pcm = chunk.pcm
        if self.duration is not None:
            left = round(self.duration * writer.sample_rate) - writer.frames
            if chunk.samples_per_channel >= left:
                pcm = pcm[: left * 2 * writer.channels]
                self.done = True
        from asimov_cli.media.wav import WavError

        try:
            writer.append(pcm)
        except (OSError, WavError) as error:
            raise AsimovError(self._cannot_write(error)) from None
        if self.progress is not None:
            self.progress(writer, pcm)

    def _create(self, chunk: AudioChunk) -> WavWriter:
        from asimov_cli.media.wav import WavWriter

        try:
            return WavWriter.create(
                self.path, chunk.sample_rate, chunk.channels, overwrite=self.overwrite
            )
        except FileExistsError:
            shown = escape_control(str(self.path))
            raise UsageError(f"{shown} exists; pass --force to replace it") from None
        except OSError as error:
            raise AsimovError(self._cannot_write(error)) from None

    def _cannot_write(self, error: Exception) -> str:
        reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
        return f"cannot write {escape_control(str(self.path))}: {reason}"

    def silent_for(self, timeout: float) -> str:
        if self.writer is None:
            return f"the robot's microphone sent no audio within {timeout:g} s"
        return (
            f"the robot's microphone sent nothing for {timeout:g} s: stopped; "
            f"{escape_control(str(self.path))} holds the {self.writer.duration_s:.1f} s before"
        )

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()

    def result(self) -> Listened:
        writer = self.writer
        assert writer is not None  # only returned once a chunk was written
        from asimov_cli.media.wav import HEADER_BYTES

        return Listened(
            self.path,
            writer.sample_rate,
            writer.channels,
            writer.frames,
            HEADER_BYTES + writer.data_bytes,
            self.track,
            self.ended_by,
        )


async def _listen(
    conn: ConnectionOptions,
    output: Path,
    duration: float | None,
    timeout: float,
    force: bool,
    as_json: bool,
) -> None:
    import sys

    from asimov_cli.commands.listen_view import LevelLine, print_listened

    line = LevelLine(duration, enabled=sys.stderr.isatty())
    async with open_session(conn) as session:
        media = media_of(session.transport, NoMicrophone, "microphone")
        try:
            listened = await record_microphone(
                media,
                output,
                duration=duration,
                timeout=timeout,
                overwrite=force,
                progress=line.show,
                check_link=session.raise_if_lost,
                source_ended=lambda: session.source_ended,
            )
        finally:
            line.clear()
    print_listened(listened, as_json=as_json)
