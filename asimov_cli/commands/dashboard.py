"""`asimov dashboard`: the live terminal view of one robot, with keyboard teleop.

The verb opens the session, builds the back-end (Teleop, Board) and hands it
to the Textual app (asimov_cli/tui); what is shown and how keys drive lives there.
SIGTERM, SIGHUP and SIGINT leave the app as its quit key does (a zero first,
if a velocity was held), with the exit code 128 + the signal. SIGTSTP is the
app's own (tui/app.py): Textual's driver installs its handler as the app starts.
"""

from __future__ import annotations

import os
import signal
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.options import Camera, connection_options, saved_limits
from asimov_cli.commands.output import run_async, user_errors, warn
from asimov_cli.commands.soft_limit_options import MaxVx, MaxVy, MaxVyaw
from asimov_cli.config import ConnectionOptions
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.motion.walk import SoftLimits
    from asimov_cli.session.session import RobotSession
    from asimov_cli.tui.app import DashboardApp
    from asimov_cli.tui.camera_graphics import GraphicsChoice
    from asimov_cli.tui.camera_state import CameraGraphics
    from asimov_cli.tui.thresholds import TempThresholds

LEAVE_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def register(app: typer.Typer) -> None:
    """Add `dashboard` to the root app."""
    app.command("dashboard")(dashboard)


def dashboard(
    ctx: typer.Context,
    view_only: Annotated[
        bool,
        typer.Option("--view-only", help="Watch only: every key that would send is disabled."),
    ] = False,
    max_vx: MaxVx = None,
    max_vy: MaxVy = None,
    max_vyaw: MaxVyaw = None,
    camera: Camera = None,
    camera_panel: Annotated[
        bool | None,
        typer.Option(
            "--camera-panel/--no-camera-panel",
            help="Show the camera panel from the start, or not (default: shown when the "
            "dashboard drives, hidden with --view-only; c toggles it).",
        ),
    ] = None,
) -> None:
    """Live view of the robot (joints, mode, alerts, IMU, diagnostics, link) with keyboard teleop.

    Keys: w/s forward/back, a/d left/right, q/e turn (or the arrows), +/- speed,
    space STOP, t STAND, x DAMP (asks first), c camera, ? help, ctrl+c quit, ctrl+z
    suspend (a zero first; after `fg` nothing moves until a key is pressed
    anew). A held key re-sends its velocity at 10 Hz and stops within 0.3 s of
    its last repeat; nothing moves while telemetry is stale. Temperature
    thresholds come from dashboard.toml in the config directory. On --replay it
    is view-only and keeps the last state on screen when the recording ends.
    The camera panel draws with the terminal's graphics protocol (Kitty, Sixel)
    or half blocks: ASIMOV_CAMERA_GRAPHICS=auto|halfblock|kitty|sixel.
    Exit 0 on quit, 1 when the link is lost for good, 129/130/143 on a signal.
    """
    from asimov_cli.motion.walk import SoftLimits

    with user_errors():
        soft = SoftLimits.from_options(max_vx, max_vy, max_vyaw, saved=saved_limits(ctx))
        thresholds = _thresholds()
        graphics = _graphics_choice()
        if not (sys.stdin.isatty() and sys.stdout.isatty()):
            raise UsageError("the dashboard needs a terminal (stdin and stdout)")
    conn = connection_options(ctx)
    # A recording takes no commands: its dashboard is a view.
    view = _View(view_only or bool(conn.replay), camera, camera_panel, graphics)
    code = run_async(_dashboard(conn, soft, thresholds, view))
    if code:
        raise typer.Exit(code)


def _thresholds() -> TempThresholds:
    from asimov_cli.tui.thresholds import load_thresholds

    try:
        return load_thresholds(os.environ)
    except ValueError as error:
        raise UsageError(str(error)) from None


def _graphics_choice() -> GraphicsChoice:
    from asimov_cli.tui.camera_graphics import graphics_choice

    try:
        return graphics_choice(os.environ)
    except ValueError as error:
        raise UsageError(str(error)) from None


@dataclass(frozen=True)
class _View:
    """What the command line asked the dashboard to show."""

    view_only: bool
    camera: str | None
    camera_panel: bool | None
    graphics: GraphicsChoice


async def _dashboard(
    conn: ConnectionOptions, soft: SoftLimits, thresholds: TempThresholds, view: _View
) -> int:
    from asimov_cli.tui.camera_graphics import detect_graphics

    async with open_session(conn) as robot:
        name = f"{conn.target} · {robot.protocol} protocol"
        watch_only = robot.transport.watch_only
        if watch_only and not view.view_only:
            warn("an observe credential only watches: the dashboard is view-only")
        # Before the app runs: asking the terminal is impossible once Textual reads it.
        has_media = robot.transport.media is not None
        graphics = detect_graphics(view.graphics, terminal=True) if has_media else "halfblock"
        app = build_app(
            robot,
            soft,
            thresholds,
            view.view_only or watch_only,
            robot_name=name,
            camera=view.camera,
            camera_panel=view.camera_panel,
            camera_graphics=graphics,
        )
        await run_app(app)
    if app.exit_error is not None:
        raise app.exit_error  # shown as one line now that the terminal is restored
    return app.exit_code


def build_app(
    robot: RobotSession,
    soft: SoftLimits,
    thresholds: TempThresholds,
    view_only: bool,
    *,
    robot_name: str,
    camera: str | None = None,
    camera_panel: bool | None = None,
    camera_graphics: CameraGraphics = "halfblock",
) -> DashboardApp:
    """The dashboard for an open session (the bench builds it the same way)."""
    from asimov_cli.motion.teleop import Teleop
    from asimov_cli.tui.app import DashboardApp
    from asimov_cli.tui.board import Board
    from asimov_cli.tui.kitty import KittyDriver

    teleop = None if view_only else Teleop(robot, soft)
    board = Board(thresholds, stale_after=robot.stale_after, lost_after=robot.lost_after)
    return DashboardApp(
        robot,
        board,
        teleop,
        robot_name=robot_name,
        driver_class=KittyDriver,
        camera=camera,
        camera_panel=camera_panel,
        camera_graphics=camera_graphics,
    )


async def run_app(app: DashboardApp, *, headless: bool = False) -> None:
    """Run `app` until it exits; the leave signals make it leave as its quit key does."""
    import asyncio

    loop = asyncio.get_running_loop()
    leaving: set[asyncio.Future[None]] = set()

    def on_signal(signum: int) -> None:
        leaving.add(asyncio.ensure_future(app.leave(128 + signum)))

    for signum in LEAVE_SIGNALS:
        loop.add_signal_handler(signum, on_signal, signum)
    try:
        await app.run_async(headless=headless)
    finally:
        for signum in LEAVE_SIGNALS:
            loop.remove_signal_handler(signum)
