"""The terminal's end of a pty: a thread that keeps everything the child writes.

Shared by the pty tests (tests/cli/terminal.py, tests/tui/test_kitty_terminal.py).
"""

from __future__ import annotations

import os
import threading


class PtyOutput:
    """Reads the pty's master side until the child's side closes; `output` is all of it."""

    def __init__(self, master: int) -> None:
        self.master = master
        self.output = b""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while True:
            try:
                data = os.read(self.master, 65536)
            except OSError:  # EIO: the child's side is closed
                return
            if not data:
                return
            self.output += data

    def join(self, timeout: float) -> None:
        """Wait for the reader to see the child's side close."""
        self._reader.join(timeout=timeout)
