"""Kitty keyboard protocol release events: the splitter, Textual's naming, the driver's footing."""

from __future__ import annotations

import inspect
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st
from textual import events
from textual._xterm_parser import XTermParser
from textual.driver import Driver
from textual.drivers.linux_driver import LinuxDriver

from asimov_cli.tui.kitty import (
    NO_KITTY_ENV,
    KeyReleased,
    KittyDriver,
    KittyInput,
    KittyKeySplitter,
    Released,
    event_types_wanted,
    textual_key_names,
)

ESC = "\x1b"
W_PRESS = "\x1b[119;;119u"  # flags 8|16: every key as CSI u, with its text
W_REPEAT = "\x1b[119;1:2;119u"
W_RELEASE = "\x1b[119;1:3u"


def split(*chunks: str) -> KittyInput:
    """Feed the chunks to one splitter, then flush it; all pieces, adjacent text merged."""
    splitter = KittyKeySplitter()
    pieces = [piece for chunk in chunks for piece in splitter.feed(chunk).pieces]
    pieces += splitter.flush().pieces
    merged: list[str | Released] = []
    for piece in pieces:
        if isinstance(piece, str) and merged and isinstance(merged[-1], str):
            merged[-1] += piece
        else:
            merged.append(piece)
    return KittyInput(tuple(merged))


def keys_textual_sees(text: str) -> list[str]:
    """The key names Textual's parser makes of text the splitter passed on."""
    return [m.key for m in XTermParser().feed(text) if isinstance(m, events.Key)]


# -- press, repeat, release ---------------------------------------------------


def test_a_press_without_event_type_goes_on_unchanged() -> None:
    assert split(W_PRESS) == KittyInput((W_PRESS,))


@pytest.mark.parametrize("event_type", ["1", "2"])
def test_a_press_or_repeat_reaches_textual_as_an_ordinary_press(event_type: str) -> None:
    result = split(f"\x1b[119;1:{event_type};119u")
    assert result == KittyInput(("\x1b[119;1;119u",))
    assert keys_textual_sees(result.text) == ["w"]


@pytest.mark.parametrize(
    ("release", "key"),
    [
        (W_RELEASE, "w"),
        ("\x1b[32;1:3u", "space"),
        ("\x1b[49;1:3u", "1"),
        ("\x1b[1;1:3A", "up"),
        ("\x1b[1;1:3B", "down"),
        ("\x1b[1;1:3C", "right"),
        ("\x1b[1;1:3D", "left"),
        ("\x1b[99;5:3u", "ctrl+c"),
        ("\x1b[1;5:3A", "ctrl+up"),
        ("\x1b[45;1:3u", "minus"),
        ("\x1b[61;1:3u", "equals_sign"),
        ("\x1b[3;1:3~", "delete"),
    ],
)
def test_a_release_is_taken_out_and_named_as_textual_names_the_press(
    release: str, key: str
) -> None:
    assert split(release) == KittyInput((Released(key),))
    assert keys_textual_sees(release.replace(":3", "")) == [key]


@pytest.mark.parametrize(
    ("press", "release", "key"),
    [
        ("\x1b[61;2;43u", "\x1b[61;2:3u", "plus"),  # shift+= : the release carries no text
        ("\x1b[47;2;63u", "\x1b[47;2:3u", "question_mark"),
        (W_PRESS, "\x1b[119;2:3u", "w"),  # shift went down while w was held
        ("\x1b[A", "\x1b[1;1:3A", "up"),
        ("\x1b[1;5:1A", "\x1b[1;5:3A", "ctrl+up"),
    ],
)
def test_a_release_has_the_name_its_press_had(press: str, release: str, key: str) -> None:
    result = split(press, release)
    assert result.releases == (key,)
    assert keys_textual_sees(result.text) == [key]


def test_a_key_seen_under_two_names_is_released_under_both() -> None:
    result = split(W_PRESS, "\x1b[119;2:2;87u", "\x1b[119;2:3u")
    assert keys_textual_sees(result.text) == ["w", "W"]
    assert result.releases == ("w", "W")


def test_a_release_with_no_press_seen_is_named_from_itself() -> None:
    assert split("\x1b[119;2:3u").releases == ("shift+w",)


def test_presses_and_releases_keep_their_order() -> None:
    result = split(W_PRESS + W_RELEASE + "x" + W_PRESS)
    assert result.pieces == (W_PRESS, Released("w"), "x" + W_PRESS)


def test_a_second_release_of_the_same_key_is_named_from_itself() -> None:
    assert split("\x1b[61;2;43u", "\x1b[61;2:3u", "\x1b[61;2:3u").releases == (
        "plus",
        "shift+equals_sign",
    )


# -- sequences split across reads ---------------------------------------------


@pytest.mark.parametrize("cut", range(1, len(W_RELEASE)))
def test_a_release_split_across_two_reads_is_put_back_together(cut: int) -> None:
    splitter = KittyKeySplitter()
    first = splitter.feed("ab" + W_RELEASE[:cut])
    assert first == KittyInput(("ab",))  # the text before the fragment is not held back
    assert splitter.holding
    assert splitter.feed(W_RELEASE[cut:] + "c") == KittyInput((Released("w"), "c"))
    assert not splitter.holding


def test_a_sequence_fed_one_character_at_a_time_is_found() -> None:
    assert split(*(W_PRESS + W_REPEAT + W_RELEASE)).pieces == (
        W_PRESS + "\x1b[119;1;119u",
        Released("w"),
    )


@pytest.mark.parametrize(
    ("first", "second"),
    [("\x1b[1", "2x"), (ESC, "a"), (ESC, ESC), ("\x1b[", "<0;3;4M"), ("\x1b[12;", "5R")],
)
def test_a_held_fragment_that_turns_out_not_kitty_goes_on_with_the_next_read(
    first: str, second: str
) -> None:
    splitter = KittyKeySplitter()
    assert splitter.feed(first).text == ""
    assert splitter.feed(second).text + splitter.flush().text == first + second


def test_flush_hands_on_a_lone_escape() -> None:
    splitter = KittyKeySplitter()
    assert splitter.feed(ESC) == KittyInput()
    assert splitter.flush() == KittyInput((ESC,))
    assert not splitter.holding


def test_a_long_unfinished_sequence_is_not_held() -> None:
    fragment = "\x1b[" + "1" * 100
    assert KittyKeySplitter().feed(fragment).text == fragment


# -- everything else passes through ------------------------------------------


@pytest.mark.parametrize(
    "text",
    [
        "hello, world ✓",
        "\x1b[<0;10;5M\x1b[<0;10;5m\x1b[<35;1;1M",  # SGR mouse
        "\x1b[I\x1b[O",  # focus in and out
        "\x1b[200~pasted \x1b[119;1:3u text\x1b[201~",  # bracketed paste, as pasted
        "\x1b[?2026;2$y\x1b[48;24;80;480;800t",  # mode report, in-band resize
        "\x1b[12;40R\x1bOA\x1b[A\x1b[15~\r\t\x7f",  # cursor position, legacy keys
    ],
)
def test_other_input_passes_through_byte_for_byte(text: str) -> None:
    assert split(text) == KittyInput((text,))


@pytest.mark.parametrize(
    "sequence",
    ["\x1b[119;1:4u", "\x1b[119;1:3:1u", "\x1b[119;1:3;119;1u", "\x1b[99999999;1:2u"],
)
def test_an_event_sequence_textual_cannot_read_is_dropped(sequence: str) -> None:
    assert split(sequence) == KittyInput()


def test_alternate_key_codes_are_dropped_from_what_textual_sees() -> None:
    assert split("\x1b[97:65;2:2;65u").text == "\x1b[97;2;65u"


_ALPHABET = st.sampled_from(list("\x1b[0123456789:;u~ABCDHPSMI<?wé\x00 "))
_EVENT_TYPE_SEQUENCE = re.compile(r"\x1b\[([0-9:;]*)[u~ABCDEFHPQRS]")


def has_event_type(text: str) -> bool:
    """Whether the text holds a key sequence with an event type (the spec's second field)."""
    for match in _EVENT_TYPE_SEQUENCE.finditer(text):
        fields = match.group(1).split(";")
        if len(fields) > 1 and ":" in fields[1]:
            return True
    return False


@given(st.lists(st.text(_ALPHABET, max_size=20) | st.text(max_size=5), max_size=8))
def test_garbage_never_raises_and_is_never_held_for_long(chunks: list[str]) -> None:
    splitter = KittyKeySplitter()
    for chunk in chunks:
        for piece in splitter.feed(chunk).pieces:
            assert isinstance(piece, str | Released)
    assert len(splitter.flush().text) <= 64


@given(st.lists(st.text(_ALPHABET, max_size=20) | st.text(max_size=5), max_size=8))
def test_text_without_event_types_passes_through_unchanged(chunks: list[str]) -> None:
    if has_event_type("".join(chunks)):
        return
    result = split(*chunks)
    assert result.text == "".join(chunks)
    assert result.releases == ()


_KEY_CODES = st.sampled_from(["119", "115", "97", "100", "32", "49", "61", "1"])
_FINALS = st.sampled_from(["u", "u", "A", "D", "~"])


@st.composite
def key_events(draw: st.DrawFn) -> str:
    """One key event as a terminal with flags 1|2|8|16 sends it."""
    code, final = draw(_KEY_CODES), draw(_FINALS)
    modifiers = draw(st.sampled_from(["", "1", "2", "5"]))
    event_type = draw(st.sampled_from(["", ":1", ":2", ":3"]))
    text = draw(st.sampled_from(["", ";119", ";87"])) if final == "u" else ""
    return f"\x1b[{code};{modifiers or '1'}{event_type}{text}{final}"


_STREAM_TOKENS = st.one_of(
    key_events(),
    st.text(st.characters(blacklist_characters=ESC), max_size=3),
    st.sampled_from(["\x1b[<0;3;4M", "\x1b[I", "\x1b[O", ESC, "\x1b[200~a\x1b[201~"]),
)


@given(st.lists(_STREAM_TOKENS, max_size=12), st.lists(st.integers(0, 200), max_size=6))
def test_where_the_reads_split_the_input_changes_nothing(
    tokens: list[str], cuts: list[int]
) -> None:
    stream = "".join(tokens)
    points = sorted({min(cut, len(stream)) for cut in cuts})
    chunks = [stream[a:b] for a, b in zip([0, *points], [*points, len(stream)], strict=True)]
    assert split(*chunks) == split(stream)


# -- what the driver depends on ----------------------------------------------


def test_textual_names_press_forms_as_the_splitter_expects() -> None:
    assert textual_key_names("\x1b[119;1u") == ("w",)
    assert textual_key_names("\x1b[119;1;119:120u") == ("w", "x")
    assert textual_key_names("\x1b[99999999;1u") == ()
    assert textual_key_names("\x1b[12;40R") == ()  # a cursor position report is no key


def test_linux_driver_still_has_what_kitty_driver_builds_on() -> None:
    # KittyDriver replaces run_input_thread and extends start_application_mode; if
    # Textual renames these or moves the kitty push/pop, the override silently stops working.
    assert "self.run_input_thread()" in inspect.getsource(LinuxDriver._run_input_thread)
    init = inspect.getsource(LinuxDriver.__init__)
    for attribute in ("self.fileno =", "self.exit_event =", "self._writer_thread:"):
        assert attribute in init
    assert "self._debug =" in inspect.getsource(Driver.__init__)
    assert "self._writer_thread = WriterThread(" in inspect.getsource(
        LinuxDriver.start_application_mode
    )
    assert r"\x1b[>{KITTY_PROTOCOL_FLAG}u" in inspect.getsource(LinuxDriver.start_application_mode)
    assert r'"\x1b[<u"' in inspect.getsource(LinuxDriver.stop_application_mode)


class FakeDriver:
    """Stands in for the driver around `KittyDriver._dispatch`: keeps what it would post."""

    _debug = False

    def __init__(self) -> None:
        self.posted: list[object] = []

    def process_message(self, message: object) -> None:
        self.posted.append(message)


def test_a_sequence_textual_cannot_read_costs_that_sequence_not_the_input() -> None:
    driver = FakeDriver()
    chunk = KittyInput(("\x1b[1;2:3:4u", "w", Released("w")))
    parser = KittyDriver._dispatch(driver, XTermParser(), chunk)  # type: ignore[arg-type]
    assert isinstance(parser, XTermParser)
    keys = [m.key for m in driver.posted if isinstance(m, events.Key | KeyReleased)]
    assert keys == ["w", "w"]
    assert isinstance(driver.posted[-1], KeyReleased)


def test_asimov_no_kitty_turns_release_events_off(monkeypatch: pytest.MonkeyPatch) -> None:
    assert event_types_wanted({})
    assert event_types_wanted({NO_KITTY_ENV: "0"})
    assert not event_types_wanted({NO_KITTY_ENV: "1"})
    monkeypatch.setattr("textual.constants.DISABLE_KITTY_KEY", True)
    assert not event_types_wanted({})
