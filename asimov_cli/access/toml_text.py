"""Writing TOML: the value types `tomllib` reads back, as text it reads back equal.

The standard library reads TOML (`tomllib`) but does not write it, and the
saved-robots store must be rewritten without losing what another program put in
it. `dumps` covers every type `tomllib.loads` returns: str, int, float (nan and
inf too), bool, lists, tables (dicts), and the four date-time kinds. Tables are
written as `[a.b]` sections after the plain keys of their parent; a list whose
items are all tables becomes `[[a.b]]` sections; a table inside any other list is
written inline. Comments and the layout of a file read earlier are not kept: the
data is.
"""

from __future__ import annotations

import datetime
import math
import re
from collections.abc import Mapping, Sequence

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r", '"': '\\"'}
_ESCAPES["\\"] = "\\\\"


class TomlTypeError(TypeError):
    """A value that TOML has no type for (None, a set, an object...)."""


def dumps(data: Mapping[str, object]) -> str:
    """`data` as a TOML document that `tomllib.loads` reads back equal to `data`."""
    lines: list[str] = []
    _table(lines, (), data, header=False)
    return "\n".join(lines) + "\n" if lines else ""


def quote(text: str) -> str:
    """`text` as a TOML basic string: quotes, backslashes and every control character escaped."""
    out = []
    for char in text:
        if char in _ESCAPES:
            out.append(_ESCAPES[char])
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04X}")
        elif 0xD800 <= ord(char) <= 0xDFFF:
            raise TomlTypeError("a lone surrogate (text that was not UTF-8) has no TOML form")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def key(name: str) -> str:
    """A key as written: bare when TOML allows it (letters, digits, `_`, `-`), else quoted."""
    return name if _BARE_KEY.fullmatch(name) else quote(name)


def value(item: object) -> str:
    """One value as written after `key = ` (tables inline)."""
    if isinstance(item, str):
        return quote(item)
    if isinstance(item, bool):  # before int: a bool is an int to Python
        return "true" if item else "false"
    if isinstance(item, int):
        return str(item)
    if isinstance(item, float):
        if math.isnan(item):
            return "nan"
        if math.isinf(item):
            return "inf" if item > 0 else "-inf"
        return repr(item)  # the shortest text that reads back as this float
    if isinstance(item, datetime.datetime | datetime.date | datetime.time):
        return item.isoformat()
    if isinstance(item, Mapping):
        inner = ", ".join(f"{key(str(k))} = {value(v)}" for k, v in item.items())
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(item, Sequence) and not isinstance(item, bytes | bytearray):
        return "[" + ", ".join(value(v) for v in item) + "]"
    raise TomlTypeError(f"TOML has no type for {type(item).__name__}")


def _is_table_list(item: object) -> bool:
    return (
        isinstance(item, Sequence)
        and not isinstance(item, str | bytes | bytearray)
        and len(item) > 0
        and all(isinstance(entry, Mapping) for entry in item)
    )


def _table(
    lines: list[str], path: tuple[str, ...], table: Mapping[str, object], *, header: bool
) -> None:
    """Write `table` at `path`: its plain keys, then its sub-tables and lists of tables."""
    plain = [
        (k, v) for k, v in table.items() if not isinstance(v, Mapping) and not _is_table_list(v)
    ]
    nested = [(k, v) for k, v in table.items() if isinstance(v, Mapping) or _is_table_list(v)]
    # A table holding only sub-tables needs no header of its own: theirs define it.
    if header and (plain or not nested):
        _blank(lines)
        lines.append("[" + ".".join(key(part) for part in path) + "]")
    lines.extend(f"{key(str(k))} = {value(v)}" for k, v in plain)
    for name, item in nested:
        where = (*path, str(name))
        if isinstance(item, Mapping):
            _table(lines, where, item, header=True)
            continue
        assert isinstance(item, Sequence)
        for entry in item:
            assert isinstance(entry, Mapping)
            _blank(lines)
            lines.append("[[" + ".".join(key(part) for part in where) + "]]")
            _table(lines, where, entry, header=False)


def _blank(lines: list[str]) -> None:
    if lines:
        lines.append("")
