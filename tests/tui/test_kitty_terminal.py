"""Kitty release events in a real pseudo-terminal: what the app sees, what the terminal gets."""

from __future__ import annotations

import fcntl
import json
import os
import pty
import struct
import subprocess
import sys
import termios
import textwrap
import time
from pathlib import Path

import pytest
from pty_output import PtyOutput

from asimov_cli.tui.kitty import NO_KITTY_ENV, REPORT_EVENT_TYPES

# As a terminal with flags 1|2|8|16 sends w: every key as CSI u, with its text.
W_PRESS = "\x1b[119;;119u"
W_REPEAT = "\x1b[119;1:2;119u"
W_RELEASE = "\x1b[119;1:3u"

PROBE_APP = textwrap.dedent(
    """
    import json, sys
    from textual.app import App
    from asimov_cli.tui.kitty import KittyDriver

    out_path, mode = sys.argv[1], sys.argv[2]
    seen = []

    class Probe(App[None]):
        def on_key(self, event):
            seen.append(["key", event.key])

        def on_key_released(self, event):
            seen.append(["released", event.key])
            if mode == "raise":
                raise RuntimeError("the app fails while a key is down")
            self.exit()

    app = Probe(driver_class=KittyDriver)
    try:
        app.run()
    finally:
        with open(out_path, "w") as out:
            json.dump(seen, out)
    sys.exit(app.return_code)
    """
)


class TerminalSide(PtyOutput):
    """The terminal's end of a pty: collects everything the app writes."""

    def wait_for(self, marker: bytes, timeout: float = 10.0) -> None:
        deadline = time.monotonic() + timeout
        while marker not in self.output:
            assert time.monotonic() < deadline, f"no {marker!r}; last: {self.output[-300:]!r}"
            time.sleep(0.01)

    def type(self, sequence: str) -> None:
        os.write(self.master, sequence.encode())
        time.sleep(0.05)

    def finish(self) -> None:
        self.join(timeout=5)


def run_probe(tmp_path: Path, mode: str) -> tuple[bytes, list[list[str]], int]:
    """Run the probe app in a pty, type w (press, repeat, release); its output, keys seen, rc."""
    script, seen_path = tmp_path / "probe.py", tmp_path / "seen.json"
    script.write_text(PROBE_APP)
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    env = {k: v for k, v in os.environ.items() if not k.startswith("TEXTUAL") and k != NO_KITTY_ENV}
    env["TERM"] = "xterm-256color"
    process = subprocess.Popen(
        [sys.executable, str(script), str(seen_path), mode],
        stdin=slave,
        stdout=slave,
        stderr=slave,
        env=env,
        start_new_session=True,
    )
    os.close(slave)
    terminal = TerminalSide(master)
    try:
        terminal.wait_for(REPORT_EVENT_TYPES.encode())
        for sequence in (W_PRESS, W_REPEAT, W_RELEASE):
            terminal.type(sequence)
        returncode = process.wait(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        terminal.finish()
        os.close(master)
    return terminal.output, json.loads(seen_path.read_text()), returncode


@pytest.mark.parametrize("mode", ["exit", "raise"])
def test_in_a_real_terminal_the_app_sees_press_then_release(tmp_path: Path, mode: str) -> None:
    output, seen, returncode = run_probe(tmp_path, mode)
    assert seen == [["key", "w"], ["key", "w"], ["released", "w"]]
    assert returncode == (0 if mode == "exit" else 1)
    # Textual's push, our flag on its entry, one pop, before the alt screen ends.
    push, ours = output.index(b"\x1b[>25u"), output.index(REPORT_EVENT_TYPES.encode())
    pop, alt_screen_off = output.index(b"\x1b[<u"), output.rindex(b"\x1b[?1049l")
    assert push < ours < pop < alt_screen_off
    assert output.count(b"\x1b[>") == output.count(b"\x1b[<u") == 1
