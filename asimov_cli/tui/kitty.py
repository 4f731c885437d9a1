"""Real key releases from the Kitty keyboard protocol, for Textual.

A terminal reports key presses only, so the teleop infers a release from the end
of key repeat. Terminals that speak the Kitty keyboard protocol (kitty, foot,
WezTerm, Ghostty, recent Alacritty) can also report repeats and releases once
asked for progressive enhancement flag 2, "report event types". Textual 8 asks
for flags 1|8|16 but not 2, and its parser cannot read an event type: the
release `CSI 119;1:3u` makes it raise, which panics the app. So:

- `KittyKeySplitter` takes what the terminal sent and splits off the releases.
  A press or repeat goes on to Textual as an ordinary press, without its event
  type (a repeat is a press to Textual, as with legacy key repeat); anything
  that is not a key event with an event type goes on byte for byte.
- `KittyDriver` is Textual's LinuxDriver plus flag 2, with input going through
  the splitter; each release reaches the app as a `KeyReleased` event.

The sequences (spec: sw.kovidgoyal.net/kitty/keyboard-protocol), CSI = ESC [:
`CSI code[:alternates] ; modifiers[:event-type] [; text-codepoints] u`, and the
same fields ending in `~` or one of `ABCDEFHPQRS` for function and arrow keys.
Event type 1 is a press (the default when absent), 2 a repeat, 3 a release.

A terminal without the protocol ignores the request, sends what it always did,
and no `KeyReleased` ever comes: the first one is the proof that this terminal
reports releases. `ASIMOV_NO_KITTY=1` leaves flag 2 off (Textual's own
`TEXTUAL_DISABLE_KITTY_KEY=1` turns the whole protocol off, flag 2 with it).
"""

from __future__ import annotations

import os
import re
import selectors
from codecs import getincrementaldecoder
from collections.abc import Iterable, Mapping
from contextlib import suppress
from dataclasses import dataclass
from functools import lru_cache

from textual import constants, events
from textual._parser import ParseError
from textual._xterm_parser import XTermParser
from textual.drivers.linux_driver import LinuxDriver

NO_KITTY_ENV = "ASIMOV_NO_KITTY"
# "Set the bits of 2, leave the others": it changes the entry Textual pushed
# (`CSI > 25 u`), so Textual's single pop on exit (`CSI < u`) takes it away too.
REPORT_EVENT_TYPES = "\x1b[=2;2u"

PASTE_START = "\x1b[200~"
PASTE_END = "\x1b[201~"
_PRESS, _REPEAT, _RELEASE = "1", "2", "3"
_KEY_SEQUENCE = re.compile(r"\x1b\[([0-9:;]*)([u~ABCDEFHPQRS])")
# What may still become a key sequence once the next read comes in.
_TRAILING_FRAGMENT = re.compile(r"\x1b(?:\[[0-9:;]*)?\Z")
_MAX_FRAGMENT = 64
_MAX_KEYS_HELD = 64
_MAX_NAMES_PER_KEY = 4
_IDLE_WAIT = 0.1
# How long a fragment waits for the rest of its sequence before going on as it is.
_FRAGMENT_WAIT = 0.05
_READ_SIZE = 4096


@dataclass(frozen=True, slots=True)
class Released:
    """A key release found in the input, named as Textual named the press."""

    key: str


@dataclass(frozen=True, slots=True)
class KittyInput:
    """What one read of terminal input became: text for Textual and releases, in arrival order."""

    pieces: tuple[str | Released, ...] = ()

    @property
    def text(self) -> str:
        """All the text to pass on to Textual's parser."""
        return "".join(piece for piece in self.pieces if isinstance(piece, str))

    @property
    def releases(self) -> tuple[str, ...]:
        """The key names of the releases found."""
        return tuple(piece.key for piece in self.pieces if isinstance(piece, Released))


def _joined(pieces: Iterable[str | Released]) -> KittyInput:
    merged: list[str | Released] = []
    for piece in pieces:
        if piece == "":
            continue
        if isinstance(piece, str) and merged and isinstance(merged[-1], str):
            merged[-1] += piece
        else:
            merged.append(piece)
    return KittyInput(tuple(merged))


@lru_cache(maxsize=512)
def textual_key_names(press_sequence: str) -> tuple[str, ...]:
    """The key names Textual's own parser gives a press sequence ("\\x1b[119;1u" -> ("w",))."""
    try:
        messages = list(XTermParser().feed(press_sequence))
    except (ValueError, OverflowError):
        return ()
    return tuple(message.key for message in messages if isinstance(message, events.Key))


class KittyKeySplitter:
    """Splits terminal input into text for Textual's parser and key releases.

    Feed it each decoded read. A trailing piece that may be the start of a key
    sequence (`ESC`, `ESC [ 1 1 9 ; 1`) is held for the next read, and nothing
    else is; `flush` hands the held piece on when no next read comes. A release
    is named after what Textual called the key's press (shift+= is "plus" when
    pressed but its release carries no text), so a handler can pair the two.
    """

    def __init__(self) -> None:
        self._pending = ""
        self._in_paste = False
        self._names_held: dict[str, list[str]] = {}

    @property
    def holding(self) -> bool:
        """Whether a fragment is waiting for the next read."""
        return bool(self._pending)

    def feed(self, chunk: str) -> KittyInput:
        """Split one read (after any fragment held from the last one)."""
        data, self._pending = self._pending + chunk, ""
        pieces: list[str | Released] = []
        position = 0
        for match in _KEY_SEQUENCE.finditer(data):
            pieces.append(data[position : match.start()])
            pieces.extend(self._translate(match))
            position = match.end()
        tail = data[position:]
        fragment = _TRAILING_FRAGMENT.search(tail)
        if fragment is not None and len(fragment.group()) <= _MAX_FRAGMENT:
            self._pending = fragment.group()
            tail = tail[: fragment.start()]
        pieces.append(tail)
        return _joined(pieces)

    def flush(self) -> KittyInput:
        """Hand on the held fragment as it is: no more input came to complete it."""
        fragment, self._pending = self._pending, ""
        return _joined([fragment])

    def _translate(self, match: re.Match[str]) -> list[str | Released]:
        sequence = match.group()
        if sequence in (PASTE_START, PASTE_END):
            self._in_paste = sequence == PASTE_START
            return [sequence]
        if self._in_paste:
            return [sequence]
        fields = match.group(1).split(";")
        final = match.group(2)
        # Alternate key codes (flag 4) are not asked for, and Textual cannot read them.
        code = fields[0].partition(":")[0]
        physical_key = (code or "1") + final
        if len(fields) < 2 or ":" not in fields[1]:
            self._remember(physical_key, textual_key_names(sequence))
            return [sequence]
        modifiers, _, event_type = fields[1].partition(":")
        if len(fields) > 3 or event_type not in (_PRESS, _REPEAT, _RELEASE):
            # Not a key event this protocol defines; Textual would fail on it.
            return []
        press = "\x1b[" + ";".join([code, modifiers or "1", *fields[2:]]) + final
        if event_type == _RELEASE:
            names = self._names_held.pop(physical_key, None) or textual_key_names(press)
            return [Released(name) for name in names]
        names = textual_key_names(press)
        if not names:
            return []
        self._remember(physical_key, names)
        return [press]

    def _remember(self, physical_key: str, names: tuple[str, ...]) -> None:
        if not names:
            return
        if physical_key not in self._names_held and len(self._names_held) >= _MAX_KEYS_HELD:
            del self._names_held[next(iter(self._names_held))]
        held = self._names_held.setdefault(physical_key, [])
        held.extend(name for name in names if name not in held)
        del held[:-_MAX_NAMES_PER_KEY]


class KeyReleased(events.Event, bubble=False):
    """A key was let go; only terminals that report key events send these (see module doc).

    `key` is the name the press had (`events.Key.key`: "w", "space", "up",
    "ctrl+c"). The first one an app sees means this terminal reports releases.
    """

    def __init__(self, key: str) -> None:
        super().__init__()
        self.key = key


def event_types_wanted(environ: Mapping[str, str] | None = None) -> bool:
    """Whether `KittyDriver` asks for release events: not when `ASIMOV_NO_KITTY` is set (not 0)."""
    env = os.environ if environ is None else environ
    # Without Textual's push there is no entry of ours to change, nor a pop that restores it.
    if constants.DISABLE_KITTY_KEY:
        return False
    return env.get(NO_KITTY_ENV, "") in ("", "0")


class KittyDriver(LinuxDriver):
    """Textual's Linux driver, with key releases (`KeyReleased`) where the terminal reports them.

    Use it as `App(driver_class=KittyDriver)`. It asks for flag 2 on top of the
    flags Textual pushes, so Textual's pop on exit, which it makes on every way
    out including an exception, restores the terminal's keyboard mode.
    """

    def start_application_mode(self) -> None:
        """Start as Textual does, then ask for event types."""
        writer_before = self._writer_thread
        super().start_application_mode()  # type: ignore[no-untyped-call]  # untyped in Textual
        # Textual gives up before making a new writer when it may not use the
        # terminal (a background job); it pushed nothing then, so neither do we.
        started = self._writer_thread is not None and self._writer_thread is not writer_before
        if started and event_types_wanted():
            self.write(REPORT_EVENT_TYPES)
            self.flush()

    def run_input_thread(self) -> None:
        """Read the terminal: releases go to the app as events, the rest to Textual's parser."""
        splitter = KittyKeySplitter()
        parser = XTermParser(self._debug)
        decode = getincrementaldecoder("utf-8")(errors="replace").decode
        selector = selectors.SelectSelector()
        selector.register(self.fileno, selectors.EVENT_READ)
        try:
            while not self.exit_event.is_set():
                wait = _FRAGMENT_WAIT if splitter.holding else _IDLE_WAIT
                if selector.select(wait):
                    parser = self._dispatch(
                        parser, splitter.feed(decode(os.read(self.fileno, _READ_SIZE)))
                    )
                else:
                    parser = self._dispatch(parser, splitter.flush())
                for message in parser.tick():
                    self.process_message(message)
        finally:
            selector.close()
            with suppress(ParseError, ValueError):
                for _ in parser.feed(""):
                    pass

    def _dispatch(self, parser: XTermParser, chunk: KittyInput) -> XTermParser:
        for piece in chunk.pieces:
            if isinstance(piece, Released):
                self.process_message(KeyReleased(piece.key))
                continue
            try:
                for message in parser.feed(piece):
                    self.process_message(message)
            except (ValueError, OverflowError):
                # A sequence Textual cannot read (one split by a long pause, say) ends
                # its parser; a new one loses that sequence where Textual would panic.
                parser = XTermParser(self._debug)
        return parser
