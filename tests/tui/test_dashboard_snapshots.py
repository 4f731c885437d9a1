"""Snapshots of the whole dashboard on a deterministic simulated robot (pytest-textual-snapshot).

No clocks run here: a seeded SimRobot is stepped by hand at 10 Hz on a fixed
clock, every frame and event it makes is folded into a Board, and the app is
shown at a fixed "now" with no session. Update the snapshots, after a change
you meant, with `pytest tests/tui/test_dashboard_snapshots.py --snapshot-update`
and look at the SVGs it writes (`tests/tui/__snapshots__/`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from textual.pilot import Pilot

from asimov_cli.media.frames import VideoFrame
from asimov_cli.model.state import EventFrame, TelemetryFrame
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.tui.app import DashboardApp
from asimov_cli.tui.board import Board, TeleopView
from asimov_cli.wire import edge_cloud_pb2 as pb

SIZE = (120, 40)
START_US = 1_800_000_000_000_000  # the fixed wall clock the scene starts at
STEP_S = 0.1

SnapCompare = Callable[..., bool]


def scene(config: SimConfig, seconds: float, *, silence_s: float = 0.0) -> tuple[Board, float]:
    """A Board fed `seconds` of a seeded robot at 10 Hz; the "now" to show it at."""
    clock = {"us": START_US}
    robot = SimRobot(config, clock_us=lambda: clock["us"])
    board = Board()
    steps = round(seconds / STEP_S)
    for step in range(steps):
        robot.step(STEP_S)
        clock["us"] = START_US + round((step + 1) * STEP_S * 1e6)
        mono = (step + 1) * STEP_S
        board.add_telemetry(TelemetryFrame(robot.make_telemetry(), clock["us"], mono))
        for event in robot.pop_events():
            board.add_event(EventFrame(event, clock["us"]), at_mono=mono)
    return board, steps * STEP_S + 0.05 + silence_s


def app_for(board: Board, now: float) -> DashboardApp:
    return DashboardApp(None, board, None, robot_name="sim (snapshot)", clock=lambda: now)


def driving(view: TeleopView) -> Callable[[Pilot[Any]], Any]:
    async def run_before(pilot: Pilot[Any]) -> None:
        app = pilot.app
        assert isinstance(app, DashboardApp)
        app.board.teleop = view
        app.repaint()
        await pilot.pause()

    return run_before


def test_a_healthy_standing_robot(snap_compare: SnapCompare) -> None:
    board, now = scene(SimConfig(seed=3), 8.0)
    assert snap_compare(app_for(board, now), terminal_size=SIZE)


def test_a_hot_motor_with_its_alerts_while_driving(snap_compare: SnapCompare) -> None:
    board, now = scene(SimConfig(seed=5, hot_joint=9, hot_joint_c=84.0, time_scale=1.0), 12.0)
    view = TeleopView(
        held=(0.2, 0.0, 0.0),
        last_sent="v +0.20 +0.00 +0.00 seq 4200",
        banner="no motion: the robot is in DAMP (press t to stand)",
        banner_level="warning",
    )
    assert snap_compare(app_for(board, now), terminal_size=SIZE, run_before=driving(view))


def test_a_silent_link_is_shown_as_lost(snap_compare: SnapCompare) -> None:
    board, now = scene(SimConfig(seed=9, error_every_s=2.0), 6.0, silence_s=2.5)
    assert snap_compare(app_for(board, now), terminal_size=SIZE)


def colour_bars(width: int = 320, height: int = 240) -> VideoFrame:
    """Eight vertical bars above a grey ramp: a fixed frame of a camera's usual size."""
    bars = [(255, 255, 255), (255, 255, 0), (0, 255, 255), (0, 255, 0)]
    bars += [(255, 0, 255), (255, 0, 0), (0, 0, 255), (0, 0, 0)]
    pixels = np.zeros((height, width, 3), np.uint8)
    for index, colour in enumerate(bars):
        pixels[: height * 3 // 4, index * width // 8 : (index + 1) * width // 8] = colour
    pixels[height * 3 // 4 :] = np.linspace(0, 255, width, dtype=np.uint8)[None, :, None]
    return VideoFrame(width, height, pixels.tobytes(), START_US, "camera", 42)


def test_the_camera_panel_in_half_blocks(snap_compare: SnapCompare) -> None:
    board, now = scene(SimConfig(seed=3), 8.0)
    board.camera.offer(colour_bars(), now - 0.042)  # shown 42 ms old
    app = DashboardApp(
        None,
        board,
        None,
        robot_name="sim (snapshot)",
        clock=lambda: now,
        camera_panel=True,
        camera_graphics="halfblock",
    )
    assert snap_compare(app, terminal_size=SIZE)


def test_the_scene_is_deterministic() -> None:
    """The snapshots above are only meaningful if the same scene is the same bytes."""
    first, _ = scene(SimConfig(seed=5, hot_joint=9, hot_joint_c=84.0), 3.0)
    second, _ = scene(SimConfig(seed=5, hot_joint=9, hot_joint_c=84.0), 3.0)
    assert first.latest is not None and second.latest is not None
    assert first.latest.message.SerializeToString() == second.latest.message.SerializeToString()
    assert isinstance(first.latest.message, pb.EdgeTelemetry)
