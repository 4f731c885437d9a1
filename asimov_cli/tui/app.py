"""`DashboardApp`: the live view of one robot, with keyboard teleop.

The command builds the back-end (an open RobotSession, a Teleop or none for
--view-only, a Board) and hands it to the app; the app never opens a link of
its own. A SessionFeed reads the session and posts messages; the handlers fold
them into the Board; a timer repaints the panels at REPAINT_HZ whatever the
telemetry rate. Keys are declared once in BINDINGS: the footer and the help
screen come from that list.

Leaving (ctrl+c or ctrl+q, SIGTERM, a link lost for good) goes through
`leave()`: teleop sends its zero if a velocity was held, waits until it is
delivered, and only then does the app exit, with `exit_code` and, for the
command to raise once the terminal is restored, `exit_error`.

Suspending (ctrl+z, which reaches the app as a key since the terminal is raw,
or SIGTSTP from `kill -TSTP`) goes through `suspend_safely()` the same way:
the zero first, every key latched, and only then Textual's own suspend, which
stops drawing and stops the process. Textual's driver installs its SIGTSTP
handler as the app starts, so the app takes it over once mounted; a handler
installed by the command before the app runs would be replaced.
"""

from __future__ import annotations

import asyncio
import signal
import time
from collections.abc import Callable
from typing import Any, ClassVar

from textual import events, on
from textual.app import App, ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Container, Vertical
from textual.events import AppBlur
from textual.widgets import Footer

from asimov_cli.motion.teleop import Teleop
from asimov_cli.session.errors import LinkError
from asimov_cli.session.session import RobotSession
from asimov_cli.tui.board import Board, TeleopView
from asimov_cli.tui.camera_feed import CameraFeed
from asimov_cli.tui.camera_state import CameraGraphics
from asimov_cli.tui.confirm import ConfirmScreen
from asimov_cli.tui.feed import EventArrived, LinkEnded, SessionFeed, TelemetryReady
from asimov_cli.tui.help import HelpScreen
from asimov_cli.tui.kitty import KeyReleased
from asimov_cli.tui.widgets import (
    AlertsPanel,
    DiagnosticsPanel,
    ImuPanel,
    JointsPanel,
    LinkPanel,
    ModePanel,
    TeleopPanel,
)
from asimov_cli.tui.widgets.camera import CameraPanel
from asimov_cli.tui.widgets.panel import BoardPanel
from asimov_cli.wire import codec

REPAINT_HZ = 10.0

COMMAND_ACTIONS = frozenset({"drive", "stop", "stand", "damp", "faster", "slower"})
"""Actions that send to the robot: disabled (and hidden) with --view-only."""
MAIN_SCREEN_ACTIONS = COMMAND_ACTIONS - {"stop"}
"""Disabled while a question or the help is on screen; space stops from anywhere."""


def _drive(key: str, description: str, show: bool = False) -> Binding:
    return Binding(key, f"drive('{key}')", description, show=show)


class DashboardApp(App[int]):
    """The dashboard: joints, mode, alerts, camera, IMU, diagnostics, link health and teleop.

    The camera panel (`c` toggles it) is shown from the start when `camera_panel`
    says so, by default when the dashboard drives (not with --view-only);
    `camera` names the video track (None: the robot's first); `camera_graphics`
    how the picture is drawn (the command chose it before the app ran).
    """

    CSS_PATH = "dashboard.tcss"
    TITLE = "asimov dashboard"
    ENABLE_COMMAND_PALETTE = False

    BINDINGS: ClassVar[list[BindingType]] = [
        _drive("w", "forward (vx +)", show=True),
        _drive("s", "back (vx -)"),
        _drive("a", "left (vy +)"),
        _drive("d", "right (vy -)"),
        _drive("q", "turn left (vyaw +)"),
        _drive("e", "turn right (vyaw -)"),
        _drive("up", "forward, as w"),
        _drive("down", "back, as s"),
        _drive("left", "left, as a"),
        _drive("right", "right, as d"),
        Binding("space", "stop", "STOP (zero now)", priority=True),
        Binding("plus,equals_sign", "faster", "speed +", key_display="+"),
        Binding("minus", "slower", "speed -", key_display="-"),
        Binding("t", "stand", "STAND"),
        Binding("x", "damp", "DAMP (asks first)"),
        # Not in the footer (the panel's title names its key, the help lists it): a
        # dashboard without the panel looks as it did.
        Binding("c", "toggle_camera", "camera panel (show / hide)", show=False),
        Binding("question_mark,f1", "help", "help", key_display="?"),
        Binding("ctrl+c,ctrl+q", "leave", "quit", priority=True, key_display="^c"),
        Binding(
            "ctrl+z",
            "suspend_process",
            "suspend (a zero first)",
            show=False,
            priority=True,
            key_display="^z",
        ),
    ]

    def __init__(
        self,
        session: RobotSession | None,
        board: Board,
        teleop: Teleop | None,
        *,
        robot_name: str = "robot",
        clock: Callable[[], float] = time.monotonic,
        repaint_hz: float = REPAINT_HZ,
        driver_class: type | None = None,
        camera: str | None = None,
        camera_panel: bool | None = None,
        camera_graphics: CameraGraphics = "halfblock",
    ) -> None:
        super().__init__(driver_class=driver_class)
        self.session = session
        self.board = board
        self.teleop = teleop
        self.clock = clock
        self.repaint_hz = repaint_hz
        self.sub_title = robot_name
        self.feed = SessionFeed(session, self.post_message) if session is not None else None
        self.exit_code = 0
        self.exit_error: BaseException | None = None
        self.repaints = 0
        self._leaving = False
        self._suspending = False
        self._textual_suspend: Callable[[int, Any], object] | None = None
        self._key_times: dict[str, float] = {}
        self._panels: list[BoardPanel] = []
        self.camera_panel: CameraPanel | None = None  # once mounted
        if teleop is not None:
            teleop.on_change = self._teleop_changed
        self.camera_shown = camera_panel if camera_panel is not None else teleop is not None
        self.camera_graphics = camera_graphics
        media = session.transport.media if session is not None else None
        board.camera.has_media = media is not None
        self.camera_feed = (
            CameraFeed(media, board.camera, camera=camera, clock=clock) if media else None
        )

    # ------------------------------------------------------------ layout
    def compose(self) -> ComposeResult:
        with Container(id="panels"):
            yield JointsPanel(id="joints")
            with Vertical(id="side"):
                # First: the robot's view beside its joints, on an 80x24 screen too.
                camera = CameraPanel(self.camera_graphics)
                camera.display = self.camera_shown
                yield camera
                yield ModePanel(id="mode")
                yield LinkPanel(id="link")
                yield TeleopPanel(id="teleop")
                yield AlertsPanel(id="alerts")
                yield ImuPanel(id="imu")
                yield DiagnosticsPanel(id="diagnostics")
        yield Footer()

    def on_mount(self) -> None:
        self._panels = [
            self.query_one(kind)
            for kind in (
                JointsPanel,
                ModePanel,
                LinkPanel,
                TeleopPanel,
                AlertsPanel,
                ImuPanel,
                DiagnosticsPanel,
            )
        ]
        self.camera_panel = self.query_one(CameraPanel)
        self._teleop_changed()
        self.repaint()
        self.set_interval(1.0 / self.repaint_hz, self.repaint)
        if self.feed is not None:
            self.run_worker(self.feed.telemetry(), name="telemetry", group="feed")
            self.run_worker(self.feed.events(), name="events", group="feed")
        if self.teleop is not None:
            self.run_worker(self.teleop.run(), name="teleop", group="teleop")
        if self.camera_shown and self.camera_feed is not None:
            self.camera_feed.start()
        self._take_over_suspend()

    def repaint(self) -> None:
        """Draw every panel from the board (the timer calls this at `repaint_hz`)."""
        now = self.clock()
        self.repaints += 1
        for panel in self._panels:
            if panel.is_attached:  # not while the app is being torn down
                panel.show(self.board, now)
        camera = self.camera_panel
        if camera is not None and camera.display and camera.is_attached:
            camera.show(self.board, now)

    def action_toggle_camera(self) -> None:
        """c: show or hide the camera; hidden, it is unsubscribed (no frame received)."""
        self.camera_shown = not self.camera_shown
        panel = self.camera_panel
        if panel is not None:
            panel.display = self.camera_shown
        if self.camera_feed is not None:
            if self.camera_shown:
                self.camera_feed.start()
            else:
                self.camera_feed.stop()  # returns at once: keys are never held up by the link
        self.repaint()

    # ---------------------------------------------------- session messages
    def on_telemetry_ready(self, message: TelemetryReady) -> None:
        if self.feed is not None:
            for frame in self.feed.take():
                self.board.add_telemetry(frame)

    def on_event_arrived(self, message: EventArrived) -> None:
        self.board.add_event(message.event)

    async def on_link_ended(self, message: LinkEnded) -> None:
        if message.error is None and self.session is not None and self.session.source_ended:
            # A replay is over: keep its last state on screen until the user leaves.
            self.notify("The recording ended. ctrl+c to leave.", timeout=3600)
            return
        error = message.error or LinkError("the session to the robot closed")
        code = getattr(error, "exit_code", 1)
        await self.leave(code if isinstance(code, int) else 1, error)

    # ----------------------------------------------------------- teleop
    def _teleop_changed(self) -> None:
        teleop = self.teleop
        if teleop is None:
            self.board.teleop = TeleopView(enabled=False)
            return
        status = teleop.status
        self.board.teleop = TeleopView(
            enabled=True,
            speed_scale=teleop.scale,
            limits=(teleop.limits.vx, teleop.limits.vy, teleop.limits.vyaw),
            held=status.held,
            release_mode=("kitty release events" if teleop.keys.real_releases else "key repeat"),
            last_sent=status.last_sent,
            banner=status.banner,
            banner_level=status.banner_level,
        )

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """Command keys do nothing (and are hidden) with --view-only, or under a question."""
        if action in COMMAND_ACTIONS and self.teleop is None:
            return False
        return not (action in MAIN_SCREEN_ACTIONS and len(self.screen_stack) > 1)

    async def on_event(self, event: events.Event) -> None:
        if isinstance(event, events.Key) and not event.is_forwarded:
            # When the key arrived (the driver's input thread stamps it), not when
            # the app got to it: a busy event loop must not make a held key's
            # repeats look far apart (let go, then pressed again).
            self._key_times[event.key] = event.time
        await super().on_event(event)

    def action_drive(self, key: str) -> None:
        """A drive key was pressed (or repeated)."""
        if self.teleop is not None:
            self.teleop.press(key, at=self._key_times.get(key))

    @on(KeyReleased)
    def _key_released(self, event: KeyReleased) -> None:
        if self.teleop is not None:
            self.teleop.release(event.key)

    def on_app_blur(self, event: AppBlur) -> None:
        # No key-up reaches an app without focus: let every key go.
        if self.teleop is not None:
            self.teleop.release_all()

    def action_stop(self) -> None:
        """Space: a zero now, and every key dropped until it is let go."""
        if self.teleop is not None:
            self.teleop.stop_now()  # its on_change updates the board
            self.repaint()

    def action_faster(self) -> None:
        if self.teleop is not None:
            self.teleop.faster()

    def action_slower(self) -> None:
        if self.teleop is not None:
            self.teleop.slower()

    async def action_stand(self) -> None:
        """STAND, sent once (a held velocity is ended with a zero first)."""
        await self._send_mode("STAND")

    async def action_damp(self) -> None:
        """DAMP after a confirmation: every joint goes limp and a standing robot falls."""
        if self.teleop is None:
            return
        latest = self.board.latest
        if latest is not None and latest.mode.limp:
            await self._send_mode("DAMP")
            return
        mode = str(latest.mode) if latest is not None else "an unknown mode"
        question = (
            f"The robot is in {mode}. DAMP makes every joint limp: a standing robot "
            "collapses. Send DAMP?"
        )

        async def answered(yes: bool | None) -> None:
            if yes:
                await self._send_mode("DAMP")
            elif self.teleop is not None:
                self.teleop.status.say("DAMP not sent")
                self._teleop_changed()

        self.push_screen(ConfirmScreen(question), answered)

    async def _send_mode(self, mode: codec.ModeName) -> None:
        teleop, session = self.teleop, self.session
        if teleop is None or session is None:
            return
        await teleop.halt()
        if mode == "STAND":
            await teleop.settle()  # a zero retried after STAND would make it walk
        try:
            command = await (teleop.damp() if mode == "DAMP" else session.send(codec.mode(mode)))
        except Exception as error:  # shown, never a crash: the app stays up
            teleop.status.say(f"{mode} not sent: {error}", "error")
        else:
            self.board.note_mode_command(mode, command.sequence, self.clock())
            teleop.status.say(f"{mode} sent (seq {command.sequence})")
        self._teleop_changed()

    def action_help(self) -> None:
        """The help screen: every key, from BINDINGS."""
        self.push_screen(HelpScreen(self.BINDINGS, view_only=self.teleop is None))

    # ---------------------------------------------------------- suspending
    def _take_over_suspend(self) -> None:
        """SIGTSTP goes through `suspend_safely`, not straight to the driver's handler."""
        handler = signal.getsignal(signal.SIGTSTP)
        if self.is_headless or not callable(handler):
            return  # no driver that suspends (tests, a web driver): nothing to take over
        self._textual_suspend = handler
        asyncio.get_running_loop().add_signal_handler(
            signal.SIGTSTP, lambda: self.call_next(self.suspend_safely)
        )

    def _give_back_suspend(self) -> None:
        if self._textual_suspend is not None:
            self._textual_suspend = None
            asyncio.get_running_loop().remove_signal_handler(signal.SIGTSTP)

    def action_suspend_process(self) -> None:
        """ctrl+z (and Textual's own suspend action): the zero first, then suspend."""
        self.call_next(self.suspend_safely)

    async def suspend_safely(self) -> None:
        """Suspend the process as Textual does, once teleop's zero is delivered and keys latched.

        Returns after `fg` (SIGCONT), with the keys still latched: nothing moves
        until a key is pressed anew. Without a driver that suspends, teleop
        still stops (the zero, the latch) and the app goes on.
        """
        if self._suspending or self._leaving:
            return
        self._suspending = True
        try:
            if self.teleop is not None:
                await self.teleop.suspend()
                self.repaint()
            suspend = self._textual_suspend
            if suspend is not None and not self._leaving:
                suspend(signal.SIGTSTP, None)  # stops drawing, then the process, until SIGCONT
        finally:
            self._suspending = False

    # ------------------------------------------------------------ leaving
    async def action_leave(self) -> None:
        """Quit: exit 0, after the zero if a velocity was held."""
        await self.leave(0)

    async def action_quit(self) -> None:
        """Textual's own quit (its ctrl+q binding) leaves as the quit key does."""
        await self.leave(0)

    def action_help_quit(self) -> None:
        """Textual's ctrl+c handler: here ctrl+c quits, as in every other asimov command."""
        self.call_next(self.leave, 0)

    async def on_unmount(self) -> None:
        # Textual unmounts the app before its driver stops drawing, on every way
        # out: after leave() this finds nothing held, after a crash it sends the zero.
        if self.teleop is not None:
            await self.teleop.close()
        if self.camera_feed is not None:
            await self.camera_feed.aclose()
        self._give_back_suspend()

    async def leave(self, code: int, error: BaseException | None = None) -> None:
        """Stop teleop (a zero if a velocity was held, delivered), then exit with `code`."""
        if self._leaving:
            return
        self._leaving = True
        self.exit_code, self.exit_error = code, error
        self.workers.cancel_group(self, "teleop")
        if self.teleop is not None:
            await self.teleop.close()
        self.workers.cancel_group(self, "feed")
        if self.camera_feed is not None:
            self.camera_feed.stop()
        self.exit(code)
