"""`HelpScreen`: every key of the dashboard, read from the app's BINDINGS."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

from asimov_cli.motion.limits import TELEOP_DEADMAN_S, TELEOP_TAP_S

NOTES = (
    f"A tap moves for {TELEOP_TAP_S:g} s. A held key moves while it repeats, and stops "
    f"{TELEOP_DEADMAN_S:g} s after its last repeat (terminals send no key-up). Terminals "
    "with the Kitty keyboard protocol send real key-ups: then a key moves until it is let go.",
    "Nothing moves while the link is STALE or LOST, in DAMP, or after a stop: "
    "let go of every key and press again.",
    "Speed is a step of the soft limits (--max-vx/--max-vy/--max-vyaw).",
)


def key_label(binding: Binding) -> str:
    """The keys of one binding as a user types them."""
    keys = [key.strip() for key in binding.key.split(",")]
    if binding.key_display:
        return binding.key_display if len(keys) == 1 else f"{binding.key_display} ({keys[0]})"
    return " / ".join(keys)


class HelpScreen(ModalScreen[None]):
    """The key list; any of escape, q or ? closes it."""

    BINDINGS: ClassVar[list[BindingType]] = [Binding("escape,question_mark,q,f1", "close", "close")]

    def __init__(self, bindings: Sequence[BindingType], *, view_only: bool = False) -> None:
        super().__init__()
        self.bindings = [b for b in bindings if isinstance(b, Binding)]
        self.view_only = view_only

    def compose(self) -> ComposeResult:
        labels = [key_label(binding) for binding in self.bindings]
        width = max(len(label) for label in labels)
        keys = Text()
        for label, binding in zip(labels, self.bindings, strict=True):
            keys.append(f"{label:<{width}}  ", style="bold").append(binding.description + "\n")
        with VerticalScroll(id="help"):
            yield Static(Text("Keys", style="bold"))
            if self.view_only:
                yield Static(Text("VIEW ONLY: every command key is disabled.", style="yellow"))
            yield Static(keys)
            for note in NOTES:
                yield Static(Text(note, style="dim"))

    def action_close(self) -> None:
        """Back to the dashboard."""
        self.dismiss(None)
