"""`asimov dashboard` in a real pseudo-terminal, against `asimov sim` over a real livekit-server.

The dashboard runs as a user runs it: `python -m asimov_cli dashboard` on the
slave side of a pty (its controlling terminal, 120x40, TERM=xterm-256color).
The test is the terminal: a thread drains everything the app writes, and keys
go in as the bytes a terminal sends, a held key as its auto-repeat (one press,
a pause, then a press every 33 ms). A plain pty reports no key releases, so
this is the key-repeat path of teleop. What the robot received is its
`--record`, read back with the maker's classes (test_motion_livekit). Timing
bounds are generous: nothing here is a latency claim.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import pty
import re
import signal
import struct
import subprocess
import termios
import threading
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType

import pytest
import test_cli_livekit
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from test_cli_livekit import BOUND_S, asimov, robot
from test_motion_livekit import Received, received, received_when

from asimov_cli.recording.reader import RecordingReader
from asimov_cli.sim.camera import SKY

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room

ROWS, COLUMNS = 40, 120
REPEAT_DELAY_S = 0.5  # a terminal's auto-repeat delay, then a repeat every REPEAT_EVERY_S
REPEAT_EVERY_S = 0.033
TELEOP_SPEED = 0.2  # half the 0.4 m/s soft limit: the dashboard's default speed step
QUIET_S = 0.7  # how long "then nothing" is watched for
SECOND_US = 1_000_000
LEAVE_ALT_SCREEN = b"\x1b[?1049l"
POP_KEYBOARD_MODE = b"\x1b[<u"  # Textual's pop of the Kitty keyboard flags it pushed
_ESCAPES = re.compile(rb"\x1b(?:\[[0-?]*[ -/]*[@-~]|\][^\x07\x1b]*(?:\x07|\x1b\\)|.)", re.DOTALL)


def _as_controlling_terminal() -> None:
    """In the child: a session of its own, with the pty (its stdin) as controlling terminal."""
    os.setsid()
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # ignored when started from a script


class Dashboard:
    """`asimov dashboard` running in a pty of its own; the terminal's side of that pty.

    Used as a context manager: whatever happens in the block, the process is
    gone at its end (killed if it still runs) and the pty is closed.
    """

    def __init__(
        self, env: dict[str, str], *options: str, verb_options: tuple[str, ...] = ()
    ) -> None:
        """`asimov OPTIONS dashboard VERB_OPTIONS`."""
        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", ROWS, COLUMNS, 0, 0))
        keep = {
            k: v
            for k, v in env.items()
            if not k.startswith("TEXTUAL") and k not in ("COLUMNS", "LINES")
        }
        self.master = master
        self.process = subprocess.Popen(
            asimov(*options, "dashboard", *verb_options),
            env=keep | {"TERM": "xterm-256color"},
            stdin=slave,
            stdout=slave,
            stderr=slave,
            preexec_fn=_as_controlling_terminal,
        )
        os.close(slave)
        self._output = bytearray()
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._drain, name="pty-drain", daemon=True)
        self._reader.start()

    def _drain(self) -> None:
        while True:
            try:
                data = os.read(self.master, 65536)
            except OSError:  # EIO: every slave side is closed, the app has gone
                return
            if not data:
                return
            with self._lock:
                self._output += data

    @property
    def output(self) -> bytes:
        """Everything the app has written to the terminal so far."""
        with self._lock:
            return bytes(self._output)

    def mark(self) -> int:
        """Where the output is now, for `wait_for(..., since=mark)`."""
        with self._lock:
            return len(self._output)

    def screen_text(self, since: int = 0) -> str:
        """The output from `since` with escape sequences taken out: the text drawn."""
        return _ESCAPES.sub(b"", self.output[since:]).decode(errors="replace")

    def wait_for(self, text: str, since: int = 0, timeout: float = BOUND_S) -> None:
        """Wait until `text` is drawn (after `since`); fail, showing the screen, if it is not."""
        deadline = time.monotonic() + timeout
        while text not in self.screen_text(since):
            if self.process.poll() is not None or time.monotonic() > deadline:
                state = f"exited {self.process.returncode}" if self.process.poll() else "timed out"
                pytest.fail(f"the dashboard never drew {text!r} ({state})\n{self.tail()}")
            time.sleep(0.05)

    def press(self, key: bytes) -> None:
        """One key press, as the terminal sends it."""
        os.write(self.master, key)

    def hold(self, key: bytes, seconds: float) -> float:
        """Hold `key` for about `seconds` as a terminal's auto-repeat does; when it last repeated.

        Returns the wall clock (µs, the commands' `timestamp_us` clock) of the last repeat.
        """
        self.press(key)
        time.sleep(REPEAT_DELAY_S)
        ends = time.monotonic() + seconds - REPEAT_DELAY_S
        while True:
            self.press(key)
            last_us = time.time_ns() // 1000
            if time.monotonic() >= ends:
                return last_us
            time.sleep(REPEAT_EVERY_S)

    def finish(self, timeout: float = BOUND_S) -> int:
        """Wait for the exit (bounded) and for its last output; the exit code."""
        try:
            code = self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the dashboard still runs after {timeout:g} s\n{self.tail()}")
        self._reader.join(10)
        return code

    def tail(self, size: int = 3000) -> str:
        """The end of the output with escape sequences made visible, for failure messages."""
        return f"pty output (last {size} bytes): {self.output[-size:]!r}"

    def __enter__(self) -> Dashboard:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(10)
        self._reader.join(10)
        with contextlib.suppress(OSError):
            os.close(self.master)


def shown(commands: list[Received]) -> str:
    """The robot's record, one command a line, for failure messages."""
    lines = []
    for command in commands:
        body = ""
        if command.kind == "velocity":
            v = command.command.velocity
            body = f"vx={v.vx:+.3f} vy={v.vy:+.3f} vyaw={v.vyaw:+.3f}"
        elif command.kind == "mode":
            body = maker.Mode.Name(command.command.mode.mode)
        lines.append(f"  seq {command.sequence} t={command.command.timestamp_us} {body}")
    return "robot's record:\n" + ("\n".join(lines) or "  (nothing)")


def explain(dashboard: Dashboard, record: Path) -> str:
    """Both sides of the test: what the dashboard drew and what the robot received."""
    return f"{dashboard.tail()}\n{shown(received(record))}"


def is_velocity(command: Received, vx: float = 0.0, vy: float = 0.0) -> bool:
    """True for a velocity command of (vx, vy, 0), to float32 precision."""
    velocity = command.command.velocity
    sent = [velocity.vx, velocity.vy, velocity.vyaw]
    return command.kind == "velocity" and sent == pytest.approx([vx, vy, 0.0])


def count_grows(beyond: int) -> Callable[[list[Received]], bool]:
    return lambda commands: len(commands) > beyond


def no_traceback(dashboard: Dashboard) -> None:
    text = dashboard.screen_text()
    assert "Traceback" not in text and "asimov: error" not in text, dashboard.tail()


# ------------------------------------------------------------------ tests
def test_keys_in_a_terminal_reach_the_robot(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)), Dashboard(env) as dashboard:
        dashboard.wait_for(" FRESH ")
        assert received(record) == [], explain(dashboard, record)
        assert "key repeat" in dashboard.screen_text(), dashboard.tail()  # no Kitty releases

        # w held (a press, the repeat delay, then auto-repeat), then let go.
        first_us = time.time_ns() // 1000
        last_key_us = dashboard.hold(b"w", 1.5)
        received_when(record, lambda cs: any(c.is_zero for c in cs), timeout=5.0)
        time.sleep(QUIET_S)
        after_release = received(record)
        why = explain(dashboard, record)
        assert after_release, why
        *motion, zero = after_release
        assert len(motion) >= 5 and all(is_velocity(c, vx=TELEOP_SPEED) for c in motion), why
        assert zero.is_zero, why
        # It moved past the tap's 0.6 s (the repeats held it) and stopped within
        # a second of the last repeat (the deadman, TELEOP_DEADMAN_S = 0.3 s).
        assert motion[-1].command.timestamp_us > first_us + SECOND_US, why
        assert last_key_us < zero.command.timestamp_us < last_key_us + SECOND_US, why
        sequences = [c.sequence for c in after_release]
        assert sequences == sorted(set(sequences)), why

        # Space: one more zero, even with nothing held.
        since = dashboard.mark()
        dashboard.press(b" ")
        dashboard.wait_for("STOPPED (space)", since)
        received_when(record, count_grows(len(after_release)))
        time.sleep(0.3)
        after_space = received(record)
        why = explain(dashboard, record)
        assert after_space[: len(after_release)] == after_release, why
        (space_zero,) = after_space[len(after_release) :]
        assert space_zero.is_zero and space_zero.sequence > zero.sequence, why

        # DAMP asks first: n sends nothing, y sends DAMP (twice: motion/damp.py).
        since = dashboard.mark()
        dashboard.press(b"x")
        dashboard.wait_for("y: yes", since)
        since = dashboard.mark()
        dashboard.press(b"n")
        dashboard.wait_for("DAMP not sent", since)
        time.sleep(0.3)
        assert received(record) == after_space, explain(dashboard, record)
        since = dashboard.mark()
        dashboard.press(b"x")
        dashboard.wait_for("y: yes", since)
        dashboard.press(b"y")
        after_damp = received_when(record, count_grows(len(after_space) + 1))
        why = explain(dashboard, record)
        assert after_damp[: len(after_space)] == after_space, why
        damps = after_damp[len(after_space) :]  # and the second, after the stop notice
        modes = [(c.kind, c.command.mode.mode) for c in damps]
        assert modes == [("mode", maker.MODE_DAMP)] * 2, why

        # ctrl+c (raw mode: a key, not SIGINT) quits cleanly and sends nothing more.
        dashboard.press(b"\x03")
        code = dashboard.finish()
        time.sleep(0.3)
        assert code == 0, explain(dashboard, record)
        assert received(record) == after_damp, explain(dashboard, record)
    assert LEAVE_ALT_SCREEN in dashboard.output, dashboard.tail()
    assert POP_KEYBOARD_MODE in dashboard.output, dashboard.tail()
    no_traceback(dashboard)


def test_sigterm_while_a_key_is_held_ends_with_a_zero(env: dict[str, str], tmp_path: Path) -> None:
    """Also recorded (--record): SIGTERM still finishes the file, and it holds every command."""
    record = tmp_path / "commands.ndjson"
    recording = tmp_path / "drive.mcap"
    with (
        robot(env, "--record", str(record)),
        Dashboard(env, "--record", str(recording)) as dashboard,
    ):
        dashboard.wait_for(" FRESH ")
        dashboard.hold(b"a", 1.2)
        dashboard.process.send_signal(signal.SIGTERM)  # within a repeat of the last: still held
        code = dashboard.finish()
        received_when(record, lambda cs: bool(cs) and cs[-1].is_zero, timeout=5.0)
        time.sleep(0.3)
        commands = received(record)
        why = explain(dashboard, record)
    assert code == 143, why
    assert commands, why
    *motion, last = commands
    assert motion and all(is_velocity(c, vy=TELEOP_SPEED) for c in motion), why
    assert last.is_zero and last.sequence > motion[-1].sequence, why
    assert LEAVE_ALT_SCREEN in dashboard.output, dashboard.tail()
    no_traceback(dashboard)
    with RecordingReader(recording) as reader:
        sent = [m.data for m in reader.messages() if m.topic == "commands"]
    assert reader.complete and reader.damage is None
    assert [maker.CloudCommand.FromString(data) for data in sent] == [c.command for c in commands]


HALF_BLOCK = "\u2580"  # the upper half block: one cell, two picture rows
_SGR = re.compile(rb"\x1b\[([0-9;]*)m")
_CUBE = (0, 95, 135, 175, 215, 255)  # xterm's 6x6x6 colour cube, indexes 16-231


def _colours(output: bytes) -> list[tuple[int, int, int]]:
    """The colours SGR sequences set in `output`, 24-bit or xterm-256 (as RGB)."""
    found = []
    for params in _SGR.findall(output):
        values = [int(p) for p in params.split(b";") if p]
        i = 0
        while i < len(values):
            if values[i] in (38, 48) and values[i + 1 : i + 2] == [2]:
                found.append((values[i + 2], values[i + 3], values[i + 4]))
                i += 5
            elif values[i] in (38, 48) and values[i + 1 : i + 2] == [5]:
                found.append(_xterm_256(values[i + 2]))
                i += 3
            else:
                i += 1
    return found


def _xterm_256(n: int) -> tuple[int, int, int]:
    if 16 <= n <= 231:
        n -= 16
        return (_CUBE[n // 36], _CUBE[n // 6 % 6], _CUBE[n % 6])
    if n >= 232:
        return (8 + 10 * (n - 232),) * 3
    return (-1000, -1000, -1000)  # the 16 system colours: the terminal's own choice


def test_the_camera_panel_shows_the_robots_camera_when_c_opens_it(
    env: dict[str, str],
) -> None:
    """Off in --view-only until `c`; then the sim's picture in half blocks, with its caption."""
    colour = {k: v for k, v in env.items() if k != "NO_COLOR"} | {"COLORTERM": "truecolor"}
    with robot(env), Dashboard(colour, verb_options=("--view-only",)) as dashboard:
        dashboard.wait_for(" FRESH ")
        time.sleep(1.0)  # the camera's frames are arriving: the panel still stays shut
        assert "320x240" not in dashboard.screen_text(), dashboard.tail()
        opened = dashboard.mark()
        dashboard.press(b"c")
        dashboard.wait_for("320x240  age ", since=opened)
        dashboard.wait_for(HALF_BLOCK * 20, since=opened)
        time.sleep(0.5)
        drawn = dashboard.output[opened:]
        dashboard.press(b"\x03")  # ctrl+c
        code = dashboard.finish()
    assert code == 0, dashboard.tail()
    # The test picture's sky, through VP8: many cells of it (NO_COLOR would draw it in grey).
    colours = _colours(drawn)
    near_sky = [c for c in colours if max(abs(a - b) for a, b in zip(c, SKY, strict=True)) <= 24]
    from collections import Counter

    assert len(near_sky) >= 50, Counter(colours).most_common(12)
    no_traceback(dashboard)
