"""`asimov --sim ...` in a pseudo-terminal of its own, as a shell runs a foreground job.

The child is a session leader whose controlling terminal is the pty, so a
Ctrl-Z typed on the terminal side is a real SIGTSTP from the line discipline
when the child's terminal is in cooked mode (and a key when it is raw, as a
Textual app sets it). What the simulated robot received is read from the tap
file written by sim_tap.py, decoded with the maker's own classes.
"""

from __future__ import annotations

import fcntl
import json
import os
import pty
import re
import signal
import struct
import subprocess
import sys
import termios
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType

from asimov_protocol.v1 import edge_cloud_pb2 as maker
from pty_output import PtyOutput

TAP = Path(__file__).with_name("sim_tap.py")
BOUND_S = 30.0  # a bound for a step that should take well under a second, never a claim
CTRL_Z = "\x1a"
_ESCAPE = re.compile(r"\x1b\[[0-9;?<>=:$]*[a-zA-Z~]|\x1b[=>]")


def _take_the_terminal() -> None:
    """In the child: the pty on stdin becomes its controlling terminal (it leads a new session)."""
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class Terminal:
    """A pty running `asimov ARGS` with the sim tap; the test types, signals and reads."""

    def __init__(self, tmp_path: Path, args: Sequence[str], env: dict[str, str] | None = None):
        self.tap_path = tmp_path / "received.ndjson"
        self.tap_path.touch()
        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
        child_env = {
            k: v for k, v in os.environ.items() if not k.startswith(("TEXTUAL", "ASIMOV_NO"))
        }
        child_env.update({"TERM": "xterm-256color", "NO_COLOR": "1", **(env or {})})
        self.process = subprocess.Popen(
            [sys.executable, str(TAP), str(self.tap_path), *args],
            stdin=slave,
            stdout=slave,
            stderr=slave,
            env=child_env,
            start_new_session=True,
            preexec_fn=_take_the_terminal,
        )
        os.close(slave)
        self.master = master
        self._screen = PtyOutput(master)

    @property
    def output(self) -> bytes:
        """Everything the child wrote to the terminal so far."""
        return self._screen.output

    def __enter__(self) -> Terminal:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if self.process.poll() is None:  # the test failed on the way: no child outlives it
            self.process.kill()
            self.process.wait()
        self._screen.join(timeout=5)
        os.close(self.master)

    # ------------------------------------------------------------ the terminal side
    def type(self, text: str) -> None:
        """Send `text` as a user types it on this terminal."""
        os.write(self.master, text.encode())

    def signal(self, signum: signal.Signals) -> None:
        """`kill -SIG` from another shell."""
        self.process.send_signal(signum)

    def text(self, since: int = 0) -> str:
        """What the child wrote from byte `since` on, without escape sequences."""
        return _ESCAPE.sub("", self.output[since:].decode(errors="replace"))

    def wait_for_output(self, marker: bytes) -> None:
        self.until(f"{marker!r} on the terminal", lambda: marker in self.output)

    def wait_stopped(self) -> None:
        """Until the child is stopped by job control (state T), as a shell's `jobs` shows it."""
        self.until("the child stopped", lambda: self.state() == "T")

    def state(self) -> str:
        """The child's process state letter (R, S, T, Z...)."""
        stat = Path(f"/proc/{self.process.pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[0]

    def wait(self) -> int:
        """Until the child exits; its exit code."""
        return self.process.wait(timeout=BOUND_S)

    def until(self, what: str, check: Callable[[], bool]) -> None:
        """Poll `check` until true; past BOUND_S, fail saying what the robot and screen had."""
        deadline = time.monotonic() + BOUND_S
        while not check():
            if time.monotonic() > deadline:
                raise AssertionError(
                    f"not within {BOUND_S:g} s: {what}; velocities {self.velocities()[-6:]}, "
                    f"screen ends {self.text()[-600:]!r}"
                )
            time.sleep(0.02)

    # ------------------------------------------------------------ the robot side
    def received(self) -> list[maker.CloudCommand]:
        """Every command the simulated robot received so far, in order."""
        lines = self.tap_path.read_text().splitlines()
        records = [json.loads(line) for line in lines if line.endswith("}")]
        return [maker.CloudCommand.FromString(bytes.fromhex(r["payload_hex"])) for r in records]

    def velocities(self) -> list[tuple[float, float, float]]:
        """The velocities received, in order."""
        return [
            (c.velocity.vx, c.velocity.vy, c.velocity.vyaw)
            for c in self.received()
            if c.WhichOneof("command") == "velocity"
        ]


def answered_on_a_terminal(args: Sequence[str], answer: bytes) -> tuple[int, str, str]:
    """`asimov ARGS` with a pty as stdin, its [y/N] question answered; (code, out, err).

    Only stdin is the terminal: the question and the command's lines stay on
    stdout and stderr pipes, so the test reads them exactly.
    """
    import select

    leader, follower = pty.openpty()
    child = subprocess.Popen(
        [sys.executable, "-m", "asimov_cli", *args],
        stdin=follower,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    os.close(follower)
    try:
        assert child.stderr is not None
        asked = b""
        while b"[y/N]" not in asked:
            ready, _, _ = select.select([child.stderr], [], [], 30)
            assert ready, f"no question within 30 s: {asked!r}"
            chunk = os.read(child.stderr.fileno(), 4096)
            assert chunk, f"stderr closed before the question: {asked!r}"
            asked += chunk
        os.write(leader, answer)
        out, err = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
        os.close(leader)
    return child.returncode, out.decode(), (asked + err).decode()
