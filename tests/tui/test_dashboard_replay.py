"""The dashboard on a replayed recording: it shows it, sends nothing, and stays at its end."""

from __future__ import annotations

import math
import time
from pathlib import Path

from asimov_cli.recording.writer import Recorder
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.transports.replay import ReplayTransport
from asimov_cli.tui.app import DashboardApp
from asimov_cli.tui.board import Board
from asimov_cli.tui.widgets import JointsPanel, TeleopPanel

BOUND_S = 10.0
T0_US = 1_700_000_000_000_000


def sim_recording(path: Path, frames: int) -> None:
    """`frames` frames of a standing simulated robot at 10 Hz, as a recorder writes them."""
    robot = SimRobot(SimConfig(seed=3))
    recorder = Recorder.create(path)
    for i in range(frames):
        robot.step(0.1)
        message = robot.make_telemetry()
        recorder.on_telemetry(message.SerializeToString(), T0_US + i * 100_000, message)
    recorder.finish()


async def test_a_replay_plays_to_its_end_and_waits_for_the_user(tmp_path: Path) -> None:
    path = tmp_path / "stand.mcap"
    sim_recording(path, 12)
    async with RobotSession(ReplayTransport(path, speed=math.inf)) as session:
        app = DashboardApp(session, Board(), None, robot_name=f"the recording {path}")
        async with app.run_test(size=(120, 40)) as pilot:
            deadline = time.monotonic() + BOUND_S
            while not session.source_ended or app.board.latest is None:
                assert time.monotonic() < deadline, "the replay did not end"
                await pilot.pause(0.02)
            await pilot.pause(0.3)
            assert app.is_running and app.return_code is None  # still on screen
            notes = [note.message for note in app._notifications]
            assert any("The recording ended" in note for note in notes)
            assert app.board.latest.sequence == session.latest.sequence  # type: ignore[union-attr]
            assert "VIEW ONLY" in app.query_one(TeleopPanel).content.plain  # type: ignore[union-attr]
            assert "L_Knee" in app.query_one(JointsPanel).content.plain  # type: ignore[union-attr]
            for key in ("w", "space", "t", "x", "y"):
                await pilot.press(key)
            assert not session.sent  # a recording takes no commands, and none were tried
            await pilot.press("ctrl+c")
            while app.return_code is None:
                assert time.monotonic() < deadline + BOUND_S
                await pilot.pause(0.02)
        assert app.return_code == 0
