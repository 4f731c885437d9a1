"""How the camera panel draws: the terminal's graphics protocol where it has one, else half blocks.

`ASIMOV_CAMERA_GRAPHICS` chooses: `auto` (the default) asks the terminal,
`halfblock`, `kitty` (Kitty's graphics protocol) or `sixel` (iTerm2 3.5 and
later, WezTerm, foot, xterm -ti vt340, ...) force one. Asking means loading
textual-image, which queries the terminal as it loads (a Device Attributes
request, answered in a round trip) and cannot once Textual runs and reads the
terminal itself: so the command calls `detect_graphics` after the session is
open and before the app starts, and only when the link carries media (a panel
that can never show a picture asks nothing). `halfblock` never loads it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

from asimov_cli.model.text import escape_control
from asimov_cli.tui.camera_state import GRAPHICS_CHOICES, CameraGraphics

GRAPHICS_ENV = "ASIMOV_CAMERA_GRAPHICS"
GraphicsChoice = CameraGraphics | Literal["auto"]


def graphics_choice(environ: Mapping[str, str]) -> GraphicsChoice:
    """What `ASIMOV_CAMERA_GRAPHICS` asks for; ValueError (one line) for anything else."""
    value = environ.get(GRAPHICS_ENV, "").strip().lower() or "auto"
    if value == "auto":
        return "auto"
    for choice in GRAPHICS_CHOICES:
        if value == choice:
            return choice
    names = ", ".join(("auto", *GRAPHICS_CHOICES))
    raise ValueError(f"{GRAPHICS_ENV} must be one of {names}; got '{escape_control(value)}'")


def detect_graphics(choice: GraphicsChoice, *, terminal: bool) -> CameraGraphics:
    """The renderer for `choice`: for `auto`, what the terminal answers (half blocks without one).

    Loads textual-image for anything but half blocks; call it before the app starts.
    """
    if choice == "halfblock" or (choice == "auto" and not terminal):
        return "halfblock"
    try:
        import textual_image.renderable as renderable  # asks the terminal, once
        import textual_image.widget  # noqa: F401 - measures the terminal's cells, once
    except Exception:  # e.g. a pty of 0x0 cells, which it divides by: half blocks then
        return "halfblock"
    if choice != "auto":
        return choice
    if renderable.Image is renderable.SixelImage:
        return "sixel"
    if renderable.Image is renderable.TGPImage:
        return "kitty"
    return "halfblock"
