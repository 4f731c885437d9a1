"""escape_control: robot-sourced text made safe for a terminal."""

from __future__ import annotations

import unicodedata

import pytest
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model.text import escape_control, is_unsafe

# Every character the issue names, by range.
NAMED_UNSAFE = [
    *range(0x00, 0x20),
    0x7F,
    *range(0x80, 0xA0),
    *range(0x200B, 0x2010),
    0x2028,
    0x2029,
    *range(0x202A, 0x202F),
    *range(0x2060, 0x206A),
    0xFEFF,
]


def unsafe_in(text: str) -> list[str]:
    return [
        char
        for char in text
        if unicodedata.category(char) in {"Cc", "Cf", "Cs", "Zl", "Zp"} or char == "\u2065"
    ]


@pytest.mark.parametrize("code", NAMED_UNSAFE)
def test_every_named_character_is_escaped(code: int) -> None:
    char = chr(code)
    assert is_unsafe(char)
    escaped = escape_control(f"a{char}b")
    assert escaped == (f"a\\x{code:02x}b" if code < 0x100 else f"a\\u{code:04x}b")


@pytest.mark.parametrize(
    ("raw", "shown"),
    [
        ("\x1b[2J\x1b[H", "\\x1b[2J\\x1b[H"),  # clear the screen, cursor home
        ("\x1b]52;c;aGVsbG8=\x07", "\\x1b]52;c;aGVsbG8=\\x07"),  # OSC 52: write the clipboard
        ("\x1b]0;pwned\x1b\\", "\\x1b]0;pwned\\x1b\\"),  # OSC 0: set the title (ST end)
        ("\u009b31m", "\\x9b31m"),  # C1 CSI
        ("line1\nline2\ttab\r", "line1\\x0aline2\\x09tab\\x0d"),
        ("abc\u202edcba", "abc\\u202edcba"),  # right-to-left override
        ("tag\U000e0041", "tag\\U000e0041"),  # an invisible tag character
        ("\ud800", "\\ud800"),  # a lone surrogate cannot even be encoded
    ],
)
def test_attacks_and_controls_become_visible(raw: str, shown: str) -> None:
    assert escape_control(raw) == shown


@pytest.mark.parametrize(
    "text",
    ["", "MOTOR_OVERTEMP", "C:\\robot\\log [x]", "crème brûlée 42 °C", "日本語 ✓ 🤖", "a\u00a0b"],
)
def test_printable_text_is_unchanged_backslashes_included(text: str) -> None:
    assert escape_control(text) == text


@given(st.text())
def test_the_result_never_holds_a_control_or_format_character(text: str) -> None:
    assert unsafe_in(escape_control(text)) == []


@given(st.text(st.characters(exclude_categories=("Cc", "Cf", "Cs", "Zl", "Zp"))))
def test_text_without_such_characters_is_returned_as_is(text: str) -> None:
    if "\u2065" not in text:
        assert escape_control(text) == text


@given(st.text().filter(lambda text: "\\" not in text))
def test_safe_characters_survive_in_order(text: str) -> None:
    # Without a literal backslash in the input, every backslash in the output
    # starts an escape: removing them gives back the safe characters, in order.
    escaped = escape_control(text)
    for char in set(unsafe_in(text)):
        code = ord(char)
        if code < 0x100:
            form = f"\\x{code:02x}"
        elif code < 0x10000:
            form = f"\\u{code:04x}"
        else:
            form = f"\\U{code:08x}"
        escaped = escaped.replace(form, "")
    assert escaped == "".join(char for char in text if not is_unsafe(char))
