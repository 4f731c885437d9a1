"""`asimov status`: is the robot ready? READY, NOT READY or FAULTED, and why. Sends nothing.

It opens the session, samples the robot's state for `--sample` seconds (the
rate, the arming hold, sequence gaps) and reports on the latest frame: the
verdict, the problems (asimov_cli.model.readiness for the codes and rules)
and the numbers, as the vendor's `menlo status` does. `--json` prints the
vendor's keys (robot, mode, host, verdict, ready, problems, robot_mode,
armed, battery_percent, faults, alerts, error_flags, max_joint_temp_c,
state_rate_hz, state_age_s, fresh), then asimov's own: protocol, frames,
frames_lost and clock_offset_ms (asimov_cli.stats.status_window).

A robot that sends nothing in the window is NOT READY (`no_state`); a session
that cannot be made (no server, no robot, a refused token) or whose link is
lost is NOT READY (`not_connected`, its one-line reason), with the JSON
printed all the same.

`--watch` redraws about twice a second until `q` or Ctrl-C; with `--json` it
prints one object per refresh (JSON lines). Exit codes: 0 READY, 3 NOT READY,
5 FAULTED (of the last report, when `q` ends a watch); 2 bad input; Ctrl-C
130 (SIGTERM 143), as for every verb.
"""

from __future__ import annotations

import os
import urllib.parse
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import user_errors
from asimov_cli.commands.signals import run_motion
from asimov_cli.config import ConnectionOptions
from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    import asyncio
    from collections.abc import Callable

    from asimov_cli.model.temperature import TempThresholds
    from asimov_cli.session.session import RobotSession
    from asimov_cli.stats.status_window import StatusReport, StatusWindow

WATCH_REFRESH_S = 0.5
"""How often `--watch` reports."""


def register(app: typer.Typer) -> None:
    """Add `status` to the root app."""
    app.command("status")(status)


def status(
    ctx: typer.Context,
    watch: Annotated[
        bool, typer.Option("--watch", "-w", help="Refresh about twice a second until q or Ctrl-C.")
    ] = False,
    as_json: Annotated[
        bool,
        typer.Option("--json", help="One JSON object; one per refresh (JSON lines) with --watch."),
    ] = False,
    sample: Annotated[
        float,
        typer.Option(
            "--sample",
            min=0.1,
            max=60.0,
            metavar="S",
            help="Seconds of state to sample before reporting (the rate and arming need some).",
        ),
    ] = 1.0,
) -> None:
    """Say whether the robot is ready (READY, NOT READY or FAULTED) and why; sends nothing.

    Only no live state blocks (not connected, no state, state older than
    0.5 s); faults, alerts, not armed, a low battery, a hot joint and version
    skew are reported. Exit 0 READY, 3 NOT READY, 5 FAULTED.
    """
    with user_errors():
        thresholds = _thresholds()
    conn = connection_options(ctx)
    code = run_motion(_status(conn, thresholds, sample, watch, as_json))
    if code:
        raise typer.Exit(code)


def connection_fields(options: ConnectionOptions) -> tuple[str | None, str, str | None]:
    """(the saved robot's name, the lane, the host) for `robot`, `mode` and `host`.

    The lane is "sim", "replay", "udp", "hybrid" or "livekit"; the host is the
    robot's address on the UDP lanes, the manager's when signed in through one,
    else the server's from `--url` (host[:port], never credentials), None when
    there is none. The name is the saved robot's.
    """
    if options.sim:
        return None, "sim", None
    if options.replay:
        return None, "replay", None
    if options.mode in ("udp", "hybrid"):
        return options.saved_robot, options.mode, options.udp_host
    host = None
    address = options.manager or options.url
    if address:
        parts = urllib.parse.urlsplit(address)
        host = parts.hostname or None
        if host is not None and ":" in host:
            host = f"[{host}]"  # an IPv6 address, as a URL writes it
        try:
            port = parts.port
        except ValueError:
            port = None
        if host is not None and port is not None:
            host = f"{host}:{port}"
    return options.saved_robot, "livekit", host


def _thresholds() -> TempThresholds:
    from asimov_cli.tui.thresholds import load_thresholds

    try:
        return load_thresholds(os.environ)
    except ValueError as error:
        raise UsageError(str(error)) from None


async def _status(
    conn: ConnectionOptions,
    thresholds: TempThresholds,
    sample_s: float,
    watch: bool,
    as_json: bool,
) -> int:
    import asyncio
    import contextlib
    import time

    from asimov_cli.commands.connection import open_session
    from asimov_cli.session.errors import LinkError
    from asimov_cli.stats.status_window import StatusWindow

    show = _Output(connection_fields(conn), as_json)
    window = StatusWindow(rate_window_s=sample_s)
    async with contextlib.AsyncExitStack() as stack:
        try:
            robot = await stack.enter_async_context(open_session(conn))
        except LinkError as error:  # no server, no robot, a refused token: one line says why
            now = time.monotonic()
            report = window.report(None, now=now, thresholds=thresholds, link_error=str(error))
            show.once(report)
            return report.verdict.exit_code
        feeding = asyncio.create_task(_feed(robot, window))
        try:
            if not watch:
                await asyncio.wait({feeding}, timeout=sample_s)
                report = _report(robot, window, feeding, thresholds, conn)
                show.once(report)
                return report.verdict.exit_code
            return await show.watch(lambda: _report(robot, window, feeding, thresholds, conn))
        finally:
            feeding.cancel()
            await asyncio.gather(feeding, return_exceptions=True)


async def _feed(robot: RobotSession, window: StatusWindow) -> None:
    """Every frame into the window, the latest first; ends with the link's error when it is lost."""
    if robot.latest is not None:
        window.add(robot.latest)
    async for frame in robot.telemetry():
        window.add(frame)


def _report(
    robot: RobotSession,
    window: StatusWindow,
    feeding: asyncio.Task[None],
    thresholds: TempThresholds,
    conn: ConnectionOptions,
) -> StatusReport:
    import time

    from asimov_cli.session.errors import LinkError

    link_error = None
    if feeding.done() and not feeding.cancelled():
        error = feeding.exception()
        if isinstance(error, LinkError):
            link_error = f"the link was lost: {error}"
        elif error is not None:
            raise error
    return window.report(
        robot.latest,
        now=time.monotonic(),
        thresholds=thresholds,
        link_error=link_error,
        allow_version_skew=conn.allow_version_skew,
        protocol=str(robot.protocol),
    )


class _Output:
    """Prints reports: JSON lines, or the Rich view (redrawn in place with --watch)."""

    def __init__(self, where: tuple[str | None, str, str | None], as_json: bool) -> None:
        self.where = where
        self.as_json = as_json

    def json_of(self, report: StatusReport) -> dict[str, object]:
        robot, lane, host = self.where
        return {"robot": robot, "mode": lane, "host": host, **report.as_json()}

    def once(self, report: StatusReport) -> None:
        if self.as_json:
            import json

            from asimov_cli.commands.output import write_line

            write_line(json.dumps(self.json_of(report), separators=(",", ":")))
        else:
            from asimov_cli.commands.output import stdout_console
            from asimov_cli.commands.status_view import render_status

            stdout_console().print(render_status(report, self.where))

    async def watch(self, report_now: Callable[[], StatusReport]) -> int:
        """Report every WATCH_REFRESH_S until `q`; the last verdict's exit code."""
        import asyncio

        from asimov_cli.commands.keypress import quit_key

        quit = asyncio.Event()
        with quit_key(quit.set):
            if self.as_json:
                while True:
                    report = report_now()
                    self.once(report)
                    if await _quit_within(quit, WATCH_REFRESH_S):
                        return report.verdict.exit_code
            from rich.live import Live

            from asimov_cli.commands.output import stdout_console
            from asimov_cli.commands.status_view import render_status

            report = report_now()
            view = render_status(report, self.where, watching=True)
            with Live(view, console=stdout_console(), auto_refresh=False) as live:
                while not await _quit_within(quit, WATCH_REFRESH_S):
                    report = report_now()
                    live.update(render_status(report, self.where, watching=True), refresh=True)
            return report.verdict.exit_code


async def _quit_within(quit: asyncio.Event, seconds: float) -> bool:

    try:
        await wait_for(quit.wait(), seconds)
    except TimeoutError:
        return False
    return True
