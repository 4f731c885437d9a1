"""The whole dashboard on the in-process simulator, driven with Textual's Pilot.

Keys go in as a user types them (a held key is a press, then repeats every
33 ms after a 0.5 s delay, as a terminal sends them); what crossed the wire is
what the simulated robot received (`robot.commands`); what the user saw is
the panels' text. Time bounds are generous: nothing here is a latency claim
(bench/teleop_timing.py measures those).
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass

import pytest
from rich.text import Text
from textual import events
from textual.pilot import Pilot

from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.teleop import Teleop
from asimov_cli.session.notices import STOP_TOPIC, stop_notice
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.tui.app import DashboardApp
from asimov_cli.tui.board import Board
from asimov_cli.tui.confirm import ConfirmScreen
from asimov_cli.tui.help import HelpScreen
from asimov_cli.tui.kitty import KeyReleased
from asimov_cli.tui.widgets import AlertsPanel, JointsPanel, LinkPanel, TeleopPanel
from asimov_cli.tui.widgets.panel import BoardPanel
from asimov_cli.wire import edge_cloud_pb2 as pb

BOUND_S = 10.0
SIZE = (120, 40)


@dataclass
class Dash:
    app: DashboardApp
    pilot: Pilot[int]
    robot: SimRobot
    runner: SimRunner
    session: RobotSession

    def text(self, panel: type[BoardPanel]) -> Text:
        content = self.app.query_one(panel).content
        assert isinstance(content, Text)
        return content

    async def until(self, what: str, check: object, timeout: float = BOUND_S) -> None:
        deadline = time.monotonic() + timeout
        while not check():  # type: ignore[operator]
            if time.monotonic() > deadline:
                raise AssertionError(f"not within {timeout:g} s: {what}")
            await self.pilot.pause(0.02)

    async def hold(self, key: str, seconds: float) -> None:
        """Hold `key` as a terminal sends it: one press, a 0.5 s delay, repeats every 33 ms.

        The keys come from a thread of their own, as from a terminal (the
        driver's input thread), whatever the app and the test are doing; not
        with `pilot.press`, which waits until the app is idle after each key.
        """
        app = self.app
        char = key if len(key) == 1 else None

        def terminal() -> None:
            app.call_from_thread(app.post_message, events.Key(key, char))
            time.sleep(0.5)
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                app.call_from_thread(app.post_message, events.Key(key, char))
                time.sleep(0.033)

        await asyncio.to_thread(terminal)


@asynccontextmanager
async def dashboard(*, view_only: bool = False, **settings: object) -> AsyncIterator[Dash]:
    link = InProcessLink()
    robot = SimRobot(SimConfig(**settings))  # type: ignore[arg-type]
    async with SimRunner(robot, link.robot) as runner, RobotSession(link.client) as session:
        teleop = None if view_only else Teleop(session)
        app = DashboardApp(session, Board(), teleop)
        async with app.run_test(size=SIZE) as pilot:
            dash = Dash(app, pilot, robot, runner, session)
            await dash.until("fresh telemetry", lambda: app.board.latest is not None)
            yield dash


def kinds(commands: list[ReceivedCommand]) -> list[str]:
    """Each command as `v+0.20+0.00+0.00`, `zero` or `mode:MODE_DAMP`."""
    out = []
    for received in commands:
        command = received.command
        if received.kind == "velocity":
            v = command.velocity
            out.append("zero" if (v.vx, v.vy, v.vyaw) == (0, 0, 0) else f"v{v.vx:+.2f}")
        elif received.kind == "mode":
            out.append("mode:" + pb.Mode.Name(command.mode.mode))
        else:
            out.append(received.kind)
    return out


async def test_a_held_key_drives_and_letting_go_sends_one_zero_then_nothing() -> None:
    async with dashboard() as dash:
        await dash.hold("w", 1.0)
        await dash.until("the deadman zero", lambda: kinds(dash.robot.commands)[-1:] == ["zero"])
        sent = kinds(dash.robot.commands)
        await dash.pilot.pause(0.5)
        assert kinds(dash.robot.commands) == sent  # after the one zero: nothing
    assert set(sent[:-1]) == {"v+0.20"} and len(sent) >= 8
    assert sent.count("zero") == 1


async def test_space_stops_at_once_ahead_of_the_held_key() -> None:
    async with dashboard() as dash:
        hold = asyncio.create_task(dash.hold("s", 1.5))
        await dash.until("driving", lambda: "v-0.20" in kinds(dash.robot.commands))
        stopped = len(dash.robot.commands)
        await dash.pilot.press("space")
        await dash.until("the zero", lambda: kinds(dash.robot.commands)[-1:] == ["zero"], 1.0)
        await dash.until(
            "shown", lambda: "STOPPED (space): zero sent" in dash.text(TeleopPanel).plain, 1.0
        )
        await hold  # still held after the stop: repeats keep coming, and move nothing
        # Maybe one velocity already on its way, then the zero, then nothing.
        assert kinds(dash.robot.commands)[stopped:] in (["zero"], ["v-0.20", "zero"])


async def test_a_kitty_release_sends_the_zero_without_waiting_for_the_deadman() -> None:
    async with dashboard() as dash:
        await dash.pilot.press("q")
        await dash.until("turning", lambda: "v+0.00" in kinds(dash.robot.commands))
        dash.app.post_message(KeyReleased("q"))
        await dash.until("the zero", lambda: kinds(dash.robot.commands)[-1:] == ["zero"], 0.25)
        await dash.until(
            "shown", lambda: "kitty release events" in dash.text(TeleopPanel).plain, 1.0
        )


async def test_damp_without_confirmation_sends_nothing() -> None:
    async with dashboard() as dash:
        await dash.pilot.press("x")
        assert isinstance(dash.app.screen, ConfirmScreen)
        await dash.pilot.press("w")  # drive keys do nothing under the question
        await dash.pilot.press("n")
        await dash.pilot.press("x")
        await dash.pilot.press("escape")
        await dash.pilot.pause(0.3)
        assert dash.robot.commands == []
        await dash.pilot.press("x")
        await dash.pilot.press("y")
        await dash.until("DAMP", lambda: kinds(dash.robot.commands) == ["mode:MODE_DAMP"])
        await dash.until("reported", lambda: dash.robot.mode is RobotMode.DAMP)


async def test_stand_while_driving_sends_the_zero_first() -> None:
    async with dashboard() as dash:
        await dash.pilot.press("w")
        await dash.until("driving", lambda: "v+0.20" in kinds(dash.robot.commands))
        await dash.pilot.press("t")
        await dash.until("STAND", lambda: "mode:MODE_STAND" in kinds(dash.robot.commands))
        sent = kinds(dash.robot.commands)
    assert sent[-2:] == ["zero", "mode:MODE_STAND"]


async def test_an_overheating_motor_turns_red_and_raises_the_alert() -> None:
    async with dashboard(hot_joint=9, hot_joint_c=85.0) as dash:
        await dash.until("the alert", lambda: "MOTOR_OVERTEMP" in dash.text(AlertsPanel).plain)
        joints = dash.text(JointsPanel)
        row = next(line for line in joints.plain.splitlines() if "R_Knee" in line)
        temp = row.split()[4]
        start = joints.plain.index(temp, joints.plain.index("R_Knee"))
        styles = " ".join(str(s.style) for s in joints.spans if s.start <= start < s.end)
        assert "red" in styles, styles
        assert "R_Knee" in dash.text(AlertsPanel).plain


async def test_stale_then_lost_telemetry_is_shown_and_stops_motion() -> None:
    async with dashboard() as dash:
        hold = asyncio.create_task(dash.hold("a", 3.5))
        await dash.until("driving", lambda: "v+0.00" in kinds(dash.robot.commands))
        dash.runner.pause_telemetry()
        await dash.until("STALE", lambda: "STALE" in dash.text(LinkPanel).plain, 2.0)
        await dash.until("the zero", lambda: kinds(dash.robot.commands)[-1:] == ["zero"], 1.0)
        stopped = len(dash.robot.commands)
        await dash.until("LINK LOST", lambda: "LINK LOST" in dash.text(LinkPanel).plain, 4.0)
        dash.runner.resume_telemetry()
        await dash.until("FRESH", lambda: "FRESH" in dash.text(LinkPanel).plain)
        await hold  # held across the loss: it must not move the robot again
        assert len(dash.robot.commands) == stopped


async def test_a_stop_from_another_terminal_stops_and_says_who() -> None:
    async with dashboard() as dash:
        hold = asyncio.create_task(dash.hold("d", 1.0))
        await dash.until("driving", lambda: "v+0.00" in kinds(dash.robot.commands))
        dash.session.on_notice(STOP_TOPIC, stop_notice(1, 1), "asimov-carol@lab")
        await dash.until("the zero", lambda: kinds(dash.robot.commands)[-1:] == ["zero"], 1.0)
        stopped = len(dash.robot.commands)
        await hold
        await dash.until("shown", lambda: "asimov-carol@lab" in dash.text(TeleopPanel).plain)
        assert len(dash.robot.commands) == stopped


async def test_view_only_sends_nothing_whatever_is_pressed() -> None:
    async with dashboard(view_only=True) as dash:
        for key in ("w", "space", "t", "x", "y", "plus", "up"):
            await dash.pilot.press(key)
        await dash.pilot.pause(0.3)
        assert dash.robot.commands == []
        assert "VIEW ONLY" in dash.text(TeleopPanel).plain


@pytest.mark.parametrize("key", ["ctrl+c", "ctrl+q"])
async def test_quitting_while_driving_sends_a_zero_and_exits_0(key: str) -> None:
    async with dashboard() as dash:
        await dash.pilot.press("w")
        await dash.until("driving", lambda: "v+0.20" in kinds(dash.robot.commands))
        await dash.pilot.press(key)
        await dash.until("exit", lambda: dash.app.return_code is not None)
        assert dash.app.return_code == 0
        assert kinds(dash.robot.commands)[-1] == "zero"


async def test_the_help_screen_lists_every_key() -> None:
    async with dashboard() as dash:
        await dash.pilot.press("question_mark")
        screen = dash.app.screen
        assert isinstance(screen, HelpScreen)
        shown = " ".join(
            str(widget.content)
            for widget in screen.query("Static")  # type: ignore[attr-defined]
        )
        for binding in dash.app.BINDINGS:
            assert binding.description in shown  # type: ignore[union-attr]
        await dash.pilot.press("escape")
        assert not isinstance(dash.app.screen, HelpScreen)


async def test_ctrl_z_sends_the_zero_and_latches_the_held_key() -> None:
    # Headless there is no driver to stop the process: what runs before it does is all here.
    async with dashboard() as dash:
        hold = asyncio.create_task(dash.hold("w", 1.5))
        await dash.until("driving", lambda: "v+0.20" in kinds(dash.robot.commands))
        stopped = len(dash.robot.commands)
        await dash.pilot.press("ctrl+z")
        await dash.until("the zero", lambda: kinds(dash.robot.commands)[-1:] == ["zero"], 1.0)
        await dash.until("shown", lambda: "SUSPENDED" in dash.text(TeleopPanel).plain, 1.0)
        await hold  # repeats kept coming after the suspend, and moved nothing
        assert kinds(dash.robot.commands)[stopped:] in (["zero"], ["v+0.20", "zero"])
        assert dash.app.return_code is None  # still running


async def test_ctrl_z_with_nothing_moving_sends_nothing() -> None:
    async with dashboard() as dash:
        await dash.pilot.press("ctrl+z")
        await dash.until("shown", lambda: "SUSPENDED" in dash.text(TeleopPanel).plain, 1.0)
        await dash.pilot.pause(0.3)
        assert dash.robot.commands == []  # a zero would make the standing robot walk


async def test_a_crash_while_driving_still_sends_the_zero() -> None:
    def broken(frame: object) -> None:
        raise RuntimeError("a bug in a panel")

    with pytest.raises(RuntimeError, match="a bug in a panel"):
        async with dashboard() as dash:
            dash.app.post_message(KeyReleased("w"))  # releases are real: w is held until one
            await dash.pilot.press("w")
            await dash.until("driving", lambda: "v+0.20" in kinds(dash.robot.commands))
            dash.app.board.add_telemetry = broken  # type: ignore[method-assign]
            await dash.until("the crash", lambda: dash.app.return_code is not None)
    assert kinds(dash.robot.commands)[-1] == "zero"
