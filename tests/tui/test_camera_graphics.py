"""How the camera panel draws: ASIMOV_CAMERA_GRAPHICS, and what a terminal answers in a pty."""

from __future__ import annotations

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios
import time

import pytest
from pty_output import PtyOutput

from asimov_cli.tui.camera_graphics import GRAPHICS_ENV, detect_graphics, graphics_choice

DEVICE_ATTRIBUTES = b"\x1b[c"

DETECT = (
    "import sys; from asimov_cli.tui.camera_graphics import detect_graphics; "
    "print('RENDERER', detect_graphics(sys.argv[1], terminal=sys.stdout.isatty())); "
    "print('LOADED', 'textual_image' in sys.modules)"
)


@pytest.mark.parametrize(
    ("value", "choice"),
    [
        ("", "auto"),
        ("auto", "auto"),
        (" Sixel ", "sixel"),
        ("kitty", "kitty"),
        ("halfblock", "halfblock"),
    ],
)
def test_the_environment_chooses(value: str, choice: str) -> None:
    assert graphics_choice({GRAPHICS_ENV: value}) == choice
    assert graphics_choice({}) == "auto"


def test_anything_else_is_refused_in_one_line_with_the_choices() -> None:
    with pytest.raises(ValueError, match=r"one of auto, halfblock, kitty, sixel; got 'x\\x1b'"):
        graphics_choice({GRAPHICS_ENV: "x\x1b"})


def test_half_blocks_ask_the_terminal_nothing() -> None:
    assert detect_graphics("halfblock", terminal=True) == "halfblock"
    assert detect_graphics("auto", terminal=False) == "halfblock"
    for choice in ("halfblock", "auto"):  # not a tty here: nothing to ask
        done = subprocess.run(
            [sys.executable, "-c", DETECT, choice], capture_output=True, text=True, check=True
        )
        assert done.stdout.split() == ["RENDERER", "halfblock", "LOADED", "False"]


class Terminal(PtyOutput):
    """A terminal that answers Device Attributes with `attributes` (None: answers nothing)."""

    def __init__(self, master: int, attributes: bytes | None) -> None:
        self.attributes = attributes
        self.answered = False
        super().__init__(master)

    def _read(self) -> None:
        while True:
            try:
                data = os.read(self.master, 65536)
            except OSError:
                return
            if not data:
                return
            self.output += data
            if self.attributes and not self.answered and DEVICE_ATTRIBUTES in self.output:
                self.answered = True
                os.write(self.master, self.attributes)


def detect_in_a_pty(attributes: bytes | None, cells: tuple[int, int]) -> bytes:
    master, slave = pty.openpty()
    rows, cols = cells
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, cols * 10, rows * 20))
    process = subprocess.Popen(
        [sys.executable, "-c", DETECT, "auto"], stdin=slave, stdout=slave, stderr=slave
    )
    os.close(slave)
    terminal = Terminal(master, attributes)
    try:
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        deadline = time.monotonic() + 5
        while b"LOADED" not in terminal.output and time.monotonic() < deadline:
            time.sleep(0.01)
        os.close(master)
    return terminal.output


def test_a_terminal_that_speaks_sixel_gets_sixel() -> None:
    output = detect_in_a_pty(b"\x1b[?62;4;22c", (40, 120))  # 4: sixel graphics
    assert b"RENDERER sixel" in output


def test_a_terminal_without_graphics_gets_half_blocks() -> None:
    output = detect_in_a_pty(b"\x1b[?62;22c", (40, 120))
    assert b"RENDERER halfblock" in output


def test_a_pty_of_no_size_gets_half_blocks_not_a_crash() -> None:
    output = detect_in_a_pty(None, (0, 0))  # textual-image would divide by its 0 columns
    assert b"RENDERER halfblock" in output and b"Traceback" not in output
