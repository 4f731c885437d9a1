"""Making robot- and room-sourced text safe to print on a terminal.

A robot (buggy or hostile) and any participant in its room choose the bytes of
error messages, controller names and identities. Printed raw, an ESC or a C1
control could move the cursor, clear the screen, set the window title or write
the clipboard (OSC 52), and bidi or zero-width characters could make a line
read differently from what it holds. `escape_control` turns every such
character into a visible escape, the way Python's `repr` writes it:

- C0 controls U+0000–U+001F (tab and newline included), DEL U+007F and the
  C1 controls U+0080–U+009F (e.g. U+009B, the one-character CSI) as `\\xNN`;
- format characters (Unicode category Cf: zero-width spaces and joiners, the
  bidi marks, embeddings, overrides and isolates, U+FEFF, the tag characters),
  the line and paragraph separators U+2028/U+2029, lone surrogates (which no
  terminal encoding can write) and U+2065, as `\\uNNNN` (`\\UNNNNNNNN` above
  U+FFFF).

A backslash is left as it is. So text without any of those characters comes
back unchanged (paths and patterns stay readable), and a robot that sends the
four characters `\\x1b` looks like one that sent an ESC: that is harmless,
because the escape form is for reading only. Where the exact text matters,
use `--json`, whose string escapes are exact.
"""

from __future__ import annotations

import unicodedata

_UNSAFE_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Zl", "Zp"})
# Unassigned today, but inside the invisible-operator block that terminals and
# editors treat as format characters; escaped whatever Unicode version this is.
_ALSO_UNSAFE = frozenset({"\u2065"})


def is_unsafe(char: str) -> bool:
    """True for one character `escape_control` escapes (a control or format character)."""
    return unicodedata.category(char) in _UNSAFE_CATEGORIES or char in _ALSO_UNSAFE


def _escape(char: str) -> str:
    code = ord(char)
    if code < 0x100:
        return f"\\x{code:02x}"
    if code < 0x10000:
        return f"\\u{code:04x}"
    return f"\\U{code:08x}"


def escape_control(text: str) -> str:
    """`text` with every control and invisible format character written as a visible escape."""
    if text.isascii() and text.isprintable():
        return text  # the common case: nothing to look at one by one
    return "".join(_escape(char) if is_unsafe(char) else char for char in text)
