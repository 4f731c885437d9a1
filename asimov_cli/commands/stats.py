"""`asimov stats`: the telemetry link measured over a window, like `ros2 topic hz/bw/delay`.

The measurement is asimov_cli.stats.link_window.LinkWindow; this verb opens
the session, feeds it the frames of one window and prints its summary: a
block for people (redrawn about once a second on a terminal), or one JSON
object with `--json`.

The window starts at the first frame. Live, it ends `--duration` seconds
later on this machine's monotonic clock; on a replay (`--replay`), after
`--duration` seconds of the recording's own time, or at the end of the
recording, whichever comes first. Ctrl-C or SIGTERM print what was measured
so far and exit 130 or 143.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.options import connection_options
from asimov_cli.commands.signals import run_motion

if TYPE_CHECKING:
    from asimov_cli.commands.stats_view import StatsView
    from asimov_cli.config import ConnectionOptions
    from asimov_cli.session.session import RobotSession

REFRESH_S = 1.0
"""How often the terminal view is redrawn during the window."""


def register(app: typer.Typer) -> None:
    """Add `stats` to the root app."""
    app.command("stats")(stats)


def stats(
    ctx: typer.Context,
    duration: Annotated[
        float,
        typer.Option(
            "--duration",
            "-d",
            min=0.1,
            max=86_400.0,
            metavar="S",
            help="Seconds to measure, from the first frame (of recorded time on a replay).",
        ),
    ] = 10.0,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout",
            min=0.001,
            max=86_400.0,
            metavar="S",
            help="Seconds to wait for the first frame (exit 3 when none arrives).",
        ),
    ] = 10.0,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object on stdout.")] = False,
) -> None:
    """Measure the telemetry link over --duration seconds: rate, loss, bandwidth, ages.

    Rate (mean, min/max interval and jitter), loss and reordering from the
    sequence numbers, bytes per second, fw_age_ms percentiles, the robot's
    timing of the commands it applied (applied_cmd) and the link's health
    transitions (stale after 0.5 s without a frame, lost after 2 s). Live on a
    terminal the view is redrawn once a second. On a replay the window is
    recorded time, and ends early with the recording. Ctrl-C prints what was
    measured so far.
    """
    options = connection_options(ctx)
    from asimov_cli.commands.stats_view import StatsView

    run_motion(_stats(options, duration, timeout, StatsView(as_json)))


async def _stats(
    options: ConnectionOptions, duration: float, timeout: float, view: StatsView
) -> None:
    from asimov_cli.commands.connection import open_session

    async with open_session(options) as session:
        with view:
            await measure(session, duration, timeout, view)


async def measure(
    session: RobotSession, duration_s: float, first_timeout_s: float, view: StatsView
) -> dict[str, object]:
    """Measure one window of `session`'s telemetry, show it on `view` and return its summary.

    NotReached when no frame arrives within `first_timeout_s`; LinkError when
    the stream ends and the source did not (a closed link); the link's own
    errors as they come. On cancellation (a signal) the summary so far is
    shown, then the cancellation goes on.
    """
    import asyncio

    from asimov_cli.commands.follow import TimedReads, Undecodable
    from asimov_cli.session.errors import LinkError, NotReached
    from asimov_cli.stats.link_window import LinkWindow
    from asimov_cli.wire.codec import now_us

    recorded = session.transport.is_recording
    window = LinkWindow()
    loop = asyncio.get_running_loop()
    started = loop.time()
    deadline: float | None = None  # live: loop time at which the window ends
    end_us: int | None = None  # replay: the end of the window, once a frame went past it
    seen = session.interruption_count
    bad_before = session.telemetry_stats.bad
    next_refresh = started + REFRESH_S

    def summary() -> dict[str, object]:
        end = end_us if recorded else now_us()
        undecodable = session.telemetry_stats.bad - bad_before
        source = "recording" if recorded else "live"
        return {
            **window.summary(end, source=source, undecodable=undecodable),
            "protocol": str(session.protocol),
        }

    def note_interruptions() -> None:
        nonlocal seen
        for _ in range(session.interruption_count - seen):  # only the latest reason is kept
            at_us = (window.last_received_us or 0) if recorded else now_us()
            window.note_interruption(session.last_interruption, at_us)
        seen = session.interruption_count

    try:
        async with TimedReads(session.telemetry()) as frames:
            while True:
                now = loop.time()
                if not window.started:
                    wait_s = started + first_timeout_s - now
                    if wait_s <= 0:
                        detail = Undecodable(session.telemetry_stats, "telemetry").detail()
                        raise NotReached(f"no telemetry within {first_timeout_s:g} s{detail}")
                else:
                    # Nothing to redraw (--json, not a terminal): wake for frames and the
                    # end only. A refresh time left in the past would make this a busy loop.
                    wait_s = next_refresh - now if view.refreshes else REFRESH_S
                    if deadline is not None:
                        wait_s = min(wait_s, deadline - now)
                frame = await frames.within(wait_s)
                note_interruptions()
                if frames.ended:
                    if session.source_ended and not window.started:
                        raise NotReached("the recording holds no telemetry")
                    if session.source_ended:
                        break  # the recording is over: so is the window
                    raise LinkError("the link closed while measuring telemetry")
                if frame is not None:
                    if recorded and window.offset_s(frame.received_us) > duration_s:
                        last = window.last_received_us or frame.received_us
                        end_us = last + round((duration_s - window.elapsed_s) * 1e6)
                        break
                    if not window.started:  # the window starts here
                        bad_before = session.telemetry_stats.bad
                        if not recorded:
                            deadline = loop.time() + duration_s
                    window.add(frame)
                now = loop.time()
                if deadline is not None and now >= deadline:
                    break
                if view.refreshes and window.started and now >= next_refresh:
                    next_refresh = now + REFRESH_S
                    view.update(summary())
    except asyncio.CancelledError:
        view.final(summary())
        raise
    result = summary()
    view.final(result)
    return result
