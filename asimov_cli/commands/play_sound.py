"""`asimov play-sound FILE.wav`: play a WAV file on the robot's speaker.

The sound goes out as an audio track of this client's at the file's own
rate and channel count; the command ends once it has played out (`drain`).
Only integer PCM plays: 16-bit as it is, 8, 24 and 32-bit converted to
16-bit; anything else (floating point, A-law, µ-law, ADPCM, MP3...), an empty
file or a truncated one is refused before connecting (exit 2), as is a
recording (`--replay`) as the robot. Sound moves nothing, so nothing is asked
first; the samples are played at their own volume.

Ctrl-C (SIGTERM, SIGHUP) silences the speaker at once, dropping what was
queued, then unpublishes the track (exit 130). An observe credential is
refused (exit 3) before anything is published.

Exit codes: 0 played, 1 the link failed, 2 bad input, 3 an observe
credential, or a link with no speaker, 130 Ctrl-C.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.media_common import media_of
from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import user_errors
from asimov_cli.commands.signals import run_motion, signal_received
from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import NotReached, ObserveOnly, UsageError

if TYPE_CHECKING:
    from asimov_cli.config import ConnectionOptions
    from asimov_cli.media.wav import WavInfo
    from asimov_cli.session.media import MediaLink
    from asimov_cli.session.transport import Transport

BLOCK_S = 0.02  # the speaker is fed 20 ms at a time

log = logging.getLogger(__name__)


def register(app: typer.Typer) -> None:
    """Add `play-sound` to the root app."""
    app.command("play-sound")(play_sound)


def play_sound(
    ctx: typer.Context,
    file: Annotated[
        Path,
        typer.Argument(metavar="FILE.wav", help="A PCM WAV file (8, 16, 24 or 32-bit)."),
    ],
    as_json: Annotated[
        bool, typer.Option("--json", help="Print what was played as one JSON object.")
    ] = False,
) -> None:
    """Play a PCM WAV file on the robot's speaker, at the file's own rate and channels.

    It ends when the sound has played; Ctrl-C silences it at once. A progress
    bar shows on stderr when it is a terminal. Needs a control credential: an
    observe one is refused (exit 3) with nothing published.
    """
    with user_errors():
        info = checked_wav(file)
    conn = connection_options(ctx, sends_commands=True, needs_state=False)
    run_motion(_play_sound(conn, file, info, as_json))


def checked_wav(path: Path) -> WavInfo:
    """The WAV's header, checked; UsageError (one line) if it is not a WAV this plays."""
    from asimov_cli.media.wav import WavError, read_wav_info

    shown = escape_control(str(path))
    try:
        return read_wav_info(path)
    except WavError as error:
        raise UsageError(f"{shown} {error}") from None
    except OSError as error:
        raise UsageError(f"cannot read {shown}: {error.strerror or error}") from None


def may_publish(transport: Transport) -> bool:
    """False for a link whose credential only watches (a hybrid link: its room's)."""
    if transport.watch_only:
        return False
    # Hybrid drives over UDP (never watch-only) but its media are the room's credential's.
    return not getattr(transport, "room_watch_only", False)


async def play_file(
    media: MediaLink,
    path: Path,
    info: WavInfo,
    *,
    progress: Callable[[float], None] | None = None,
) -> float:
    """Play the file on the speaker until it has played out; the seconds handed over.

    Whatever ends it early (a signal's cancellation, a link error) silences the
    speaker at once, before its track is closed.
    """
    from asimov_cli.media.wav import WavError, pcm16_blocks

    speaker = await media.open_speaker(info.sample_rate, info.channels)
    log.info("speaker track published: %d Hz, %d channels", info.sample_rate, info.channels)
    frames = 0
    try:
        block = max(1, round(info.sample_rate * BLOCK_S))
        try:
            for pcm in pcm16_blocks(path, info, block):
                await speaker.play(pcm)
                frames += len(pcm) // (2 * info.channels)
                if progress is not None:
                    progress(frames / info.sample_rate)
        except (WavError, OSError) as error:  # the file changed under us
            reason = error.strerror if isinstance(error, OSError) else str(error)
            raise UsageError(f"{escape_control(str(path))} {reason}") from None
        await speaker.drain()
    except BaseException:
        speaker.silence()
        raise
    finally:
        await speaker.close()
    return frames / info.sample_rate


async def _play_sound(conn: ConnectionOptions, path: Path, info: WavInfo, as_json: bool) -> None:
    import asyncio

    from asimov_cli.commands.play_sound_view import Played, PlayProgress, print_played

    played_s = 0.0

    def note(seconds: float) -> None:
        nonlocal played_s
        played_s = seconds
        bar.update(seconds)

    bar = PlayProgress(info.duration_s)
    async with open_session(conn) as session:
        transport = session.transport
        media = media_of(transport, NotReached, "speaker")
        if not may_publish(transport):
            raise ObserveOnly(
                f"the credential for {conn.target} has the observe role: it may not use the "
                "speaker; nothing was played (a control credential can)"
            )
        try:
            with bar:
                played_s = await play_file(media, path, info, progress=note)
        except asyncio.CancelledError:
            if signal_received() is not None:
                print_played(Played(path, info, played_s, "signal"), as_json=as_json)
            raise
    print_played(Played(path, info, played_s, "end"), as_json=as_json)
