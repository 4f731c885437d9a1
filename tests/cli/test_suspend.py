"""A suspend (Ctrl-Z, SIGTSTP) stops the robot first: the real `asimov --sim` in a pty.

What crossed the wire is what the simulated robot received (the sim tap), read
while the child is stopped or after it ended; nothing here asserts on timing.
A wait that only gives a broken build room to misbehave is marked as such.
"""

from __future__ import annotations

import re
import signal
import time
from pathlib import Path

import pytest
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from cli_helpers import FAST
from terminal import CTRL_Z, Terminal

from asimov_cli.commands.signals import run_motion
from asimov_cli.tui.kitty import REPORT_EVENT_TYPES

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ZERO = (0.0, 0.0, 0.0)
GRACE_S = 0.5  # room for a resumed motion to show itself; never asserted on

# As a Kitty-protocol terminal sends w: a release first (so the app trusts
# releases), then a press that holds w until its release, whatever the time.
W_RELEASE = "\x1b[119;1:3u"
W_PRESS = "\x1b[119;;119u"


def moving(terminal: Terminal) -> bool:
    return any(v != ZERO for v in terminal.velocities())


def hold_w(terminal: Terminal) -> None:
    """Hold w until a velocity goes out; again, as a user would, if a link blip latched it."""
    before = len(terminal.velocities())
    for _ in range(10):
        terminal.type(W_RELEASE + W_PRESS)
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            if any(v != ZERO for v in terminal.velocities()[before:]):
                return
            time.sleep(0.02)
    terminal.until("driving", lambda: False)  # fails, saying what the robot and screen had


# ---------------------------------------------------------------- walk, play-trajectory
@pytest.mark.parametrize("how", ["ctrl-z typed", "kill -TSTP"])
def test_a_suspended_walk_sends_its_zero_and_exits_148(tmp_path: Path, how: str) -> None:
    with Terminal(tmp_path, [*FAST, "walk", "--vx", "0.2", "--hold"]) as terminal:
        terminal.until("walking", lambda: moving(terminal))
        if how == "ctrl-z typed":
            terminal.type(CTRL_Z)  # the line discipline makes it SIGTSTP
        else:
            terminal.signal(signal.SIGTSTP)
        assert terminal.wait() == 148
    velocities = terminal.velocities()
    assert velocities[0][0] == pytest.approx(0.2) and velocities[0][1:] == (0.0, 0.0)
    assert velocities[-1] == ZERO
    screen = terminal.output.decode(errors="replace")
    assert "walk: interrupted after" in screen and "zero velocity sent" in screen
    assert "Traceback" not in screen


def test_a_suspended_trajectory_sends_stand_and_exits_148(tmp_path: Path) -> None:
    args = [*FAST, "play-trajectory", str(EXAMPLES / "wave.json"), "--hold"]
    with Terminal(tmp_path, args) as terminal:
        terminal.until("streaming", lambda: len(terminal.received()) >= 5)
        terminal.type(CTRL_Z)
        assert terminal.wait() == 148
    received = terminal.received()
    kinds = [command.WhichOneof("command") for command in received]
    assert kinds[:-1] == ["trajectory"] * (len(kinds) - 1)
    assert kinds[-1] == "mode" and received[-1].mode.mode == maker.MODE_STAND
    screen = terminal.output.decode(errors="replace")
    assert "play-trajectory: interrupted after" in screen and "STAND sent" in screen


def test_only_a_moving_command_takes_sigtstp_over() -> None:
    # tail, stats, record, stand... keep the shell's own suspend. (In a pty of the
    # test's own the child's process group is orphaned, so the kernel would drop
    # a default stop: hence the disposition here, not a stopped child.)
    async def disposition() -> object:
        return signal.getsignal(signal.SIGTSTP)

    default = signal.getsignal(signal.SIGTSTP)
    assert run_motion(disposition()) == default
    assert run_motion(disposition(), suspend_stops=True) != default
    assert signal.getsignal(signal.SIGTSTP) == default  # given back on the way out


# ---------------------------------------------------------------- dashboard
def _flat(screen: str) -> str:
    """The text drawn with panel borders and line breaks as single spaces.

    The status panel shares its column with the camera panel, so a long
    message wraps onto a second line.
    """
    return re.sub(r"[\s│]+", " ", screen)


@pytest.mark.parametrize("how", ["ctrl-z typed", "kill -TSTP"])
def test_a_suspended_dashboard_zeroes_first_and_resumes_nothing(tmp_path: Path, how: str) -> None:
    with Terminal(tmp_path, [*FAST, "dashboard"]) as terminal:
        terminal.wait_for_output(REPORT_EVENT_TYPES.encode())
        terminal.wait_for_output(b"FRESH")  # a key before fresh telemetry is refused, latched
        hold_w(terminal)  # held from now on, until released

        if how == "ctrl-z typed":
            terminal.type(CTRL_Z)  # a key in the app's raw terminal, not a signal
        else:
            terminal.signal(signal.SIGTSTP)
        terminal.wait_stopped()
        # Stopped, as a shell's `jobs` shows it: the zero had already reached the robot.
        at_suspend = terminal.velocities()
        assert at_suspend[0] != ZERO and at_suspend[-1] == ZERO

        resumed_at = len(terminal.output)
        terminal.signal(signal.SIGCONT)  # `fg`
        banner = "SUSPENDED (ctrl+z): zero sent; press a key to move again"
        terminal.until("drawn again, saying so", lambda: banner in _flat(terminal.text(resumed_at)))
        time.sleep(GRACE_S)
        terminal.type(W_PRESS)  # w again, never let go: still latched by the suspend
        time.sleep(GRACE_S)
        terminal.type(" ")  # space: a zero, as a marker that every key before it was read
        terminal.until("the marker", lambda: len(terminal.velocities()) > len(at_suspend))
        assert terminal.velocities()[len(at_suspend) :] == [ZERO]

        hold_w(terminal)  # let go and pressed anew: it drives again
        terminal.type("\x03")  # ctrl+c
        assert terminal.wait() == 0
    assert terminal.velocities()[-1] == ZERO
