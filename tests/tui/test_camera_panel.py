"""The dashboard's camera panel on the in-process link, driven with Textual's Pilot.

Frames go in where the robot publishes them (`link.robot.media`); what the user
saw is the panel's caption and the picture's drawn frames; whether the camera
is still watched is what the robot's side of the link sees (`CameraOut.watched`).
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass

import pytest
from textual.pilot import Pilot

from asimov_cli.media.frames import VideoFrame
from asimov_cli.motion.teleop import Teleop
from asimov_cli.session.media import CameraOut
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.tui.app import DashboardApp
from asimov_cli.tui.board import Board
from asimov_cli.tui.camera_state import CameraGraphics
from asimov_cli.tui.help import HelpScreen
from asimov_cli.tui.widgets.camera import CameraPanel
from asimov_cli.wire.codec import now_us

BOUND_S = 10.0
SIZE = (120, 40)
W, H = 64, 48


def picture(shade: int) -> bytes:
    return bytes([shade, 255 - shade, 128]) * (W * H)


@dataclass
class Cam:
    app: DashboardApp
    pilot: Pilot[int]
    link: InProcessLink

    @property
    def panel(self) -> CameraPanel:
        return self.app.query_one(CameraPanel)

    @property
    def caption(self) -> str:
        return str(self.panel.caption.render())

    async def until(self, what: str, check: Callable[[], bool]) -> None:
        deadline = time.monotonic() + BOUND_S
        while not check():
            if time.monotonic() > deadline:
                raise AssertionError(f"not within {BOUND_S:g} s: {what} (caption {self.caption!r})")
            await self.pilot.pause(0.02)

    async def camera(self, name: str = "front") -> CameraOut:
        return await self.link.robot.media.open_camera(name, W, H)


@asynccontextmanager
async def dashboard(
    *, view_only: bool = False, camera: str | None = None, **app_options: object
) -> AsyncIterator[Cam]:
    link = InProcessLink()
    async with (
        SimRunner(SimRobot(SimConfig(camera_fps=0.0, mic_sample_rate=0)), link.robot),
        RobotSession(link.client) as session,
    ):
        teleop = None if view_only else Teleop(session)
        app = DashboardApp(session, Board(), teleop, camera=camera, **app_options)  # type: ignore[arg-type]
        if app.camera_feed is not None:
            app.camera_feed.timeout, app.camera_feed.retry_s = 0.2, 0.1
        async with app.run_test(size=SIZE) as pilot:
            yield Cam(app, pilot, link)


async def pushing(camera: CameraOut, frames: int, every_s: float = 0.02) -> None:
    for index in range(frames):
        camera.push(picture(index % 256), W, H)
        await asyncio.sleep(every_s)


async def test_it_shows_the_newest_frame_with_its_track_size_and_age() -> None:
    async with dashboard() as cam:
        assert cam.panel.display  # shown from the start when the dashboard drives
        await cam.until("waiting", lambda: "waiting for the camera" in cam.caption)
        front = await cam.camera()
        await cam.until("watched", lambda: front.watched)
        front.push(picture(0), W, H)
        await cam.until("the first frame", lambda: cam.panel.drawn > 0)
        assert "front  64x48  age " in cam.caption and cam.caption.endswith(" ms")
        repaints, drawn = cam.app.repaints, cam.panel.drawn
        await pushing(front, 50, every_s=0.005)  # 200 fps: faster than the screen repaints
        await cam.pilot.pause(0.2)
        # Never more than one frame a repaint: the ones in between were never drawn.
        assert cam.panel.drawn - drawn <= cam.app.repaints - repaints + 1
        assert cam.panel.drawn - drawn < 50


async def test_when_frames_stop_it_says_stale() -> None:
    async with dashboard() as cam:
        front = await cam.camera()
        await cam.until("watched", lambda: front.watched)
        await pushing(front, 3)
        await cam.until("a frame", lambda: "age" in cam.caption)
        assert not cam.panel.has_class("-stale")
        await cam.until("STALE", lambda: "STALE" in cam.caption)
        assert "no frame for 1." in cam.caption and cam.panel.has_class("-stale")
        front.push(picture(9), W, H)
        await cam.until("live again", lambda: "STALE" not in cam.caption)
        assert not cam.panel.has_class("-stale")


async def test_c_hides_it_and_unsubscribes_and_c_shows_it_again_without_the_old_frame() -> None:
    async with dashboard() as cam:
        front = await cam.camera()
        await cam.until("watched", lambda: front.watched)
        front.push(picture(1), W, H)
        await cam.until("a frame", lambda: cam.panel.drawn > 0)
        await cam.pilot.press("c")
        assert not cam.panel.display
        await cam.until("unsubscribed", lambda: not front.watched)
        assert cam.app.board.camera.frame is None  # nothing kept for later
        await cam.pilot.press("c")
        assert cam.panel.display
        await cam.until("waiting again", lambda: "waiting for the camera" in cam.caption)
        await cam.until("watched again", lambda: front.watched)
        front.push(picture(2), W, H)
        await cam.until("a new frame", lambda: "age" in cam.caption)


async def test_view_only_starts_without_it_and_camera_panel_asks_for_it() -> None:
    async with dashboard(view_only=True) as cam:
        front = await cam.camera()
        await cam.pilot.pause(0.3)
        assert not cam.panel.display and not front.watched  # not even subscribed
        await cam.pilot.press("c")  # not a command key: it works in view-only
        await cam.until("watched", lambda: front.watched)
    async with dashboard(view_only=True, camera_panel=True) as cam:
        assert cam.panel.display
        front = await cam.camera()
        await cam.until("watched", lambda: front.watched)
    async with dashboard(camera_panel=False) as cam:
        assert not cam.panel.display


async def test_no_camera_is_said_and_tried_again_quietly_until_one_comes() -> None:
    async with dashboard() as cam:
        await cam.until("no camera", lambda: "published no camera" in cam.caption)
        tries = cam.app.camera_feed.tries if cam.app.camera_feed else 0
        await cam.until(
            "tried again",
            lambda: cam.app.camera_feed is not None and cam.app.camera_feed.tries > tries,
        )
        front = await cam.camera()
        await cam.until("watched", lambda: front.watched)
        front.push(picture(3), W, H)
        await cam.until("a frame", lambda: "front  64x48" in cam.caption)


async def test_camera_names_the_track_and_a_wrong_name_lists_the_robots() -> None:
    async with dashboard(camera="rear") as cam:
        front = await cam.camera("front")
        await cam.until("the names", lambda: "no camera named 'rear'" in cam.caption)
        assert "front" in cam.caption and not front.watched
        rear = await cam.camera("rear")
        await cam.until("rear watched", lambda: rear.watched)
        rear.push(picture(4), W, H)
        await cam.until("rear's frame", lambda: "rear  64x48" in cam.caption)


async def test_a_link_without_media_says_so() -> None:
    app = DashboardApp(None, Board(), None, camera_panel=True)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.pause()
        assert str(app.query_one(CameraPanel).caption.render()) == "no camera on this link"


async def test_the_help_screen_lists_c() -> None:
    app = DashboardApp(None, Board(), None)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("question_mark")
        assert isinstance(app.screen, HelpScreen)
        keys = [b for b in app.screen.bindings if b.key == "c"]
        assert keys and "camera" in keys[0].description


@pytest.mark.parametrize("graphics", ["kitty", "sixel"])
async def test_a_graphics_protocol_gets_the_frame_as_an_image(graphics: CameraGraphics) -> None:
    board = Board()
    app = DashboardApp(None, board, None, camera_panel=True, camera_graphics=graphics)
    async with app.run_test(size=SIZE) as pilot:
        board.camera.offer(VideoFrame(W, H, picture(7), now_us(), "front", 1), time.monotonic())
        app.repaint()
        await pilot.pause()
        panel = app.query_one(CameraPanel)
        assert panel.drawn == 1 and "front  64x48" in str(panel.caption.render())
        image = panel.picture.query_one("#camera-image")
        assert image.image.size == (W, H)  # type: ignore[attr-defined]
