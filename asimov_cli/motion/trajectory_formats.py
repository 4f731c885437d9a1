"""Parsing the two trajectory formats (JSON, CSV) into one raw shape, checked for form only.

The parsers check the shape of the text: keys, columns, counts, numbers, joint
names. What the numbers mean (limits, times, gains) is checked once for both
formats by `trajectory_file`.
"""

from __future__ import annotations

import csv
import json
import math
import re
from array import array
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from asimov_cli.model.joints import JOINT_COUNT, JOINT_INDEX, JOINT_NAMES


class FormatProblem(ValueError):
    """One thing wrong with a file's text; `where` is its line or keyframe, if known."""

    def __init__(self, where: str | None, message: str) -> None:
        super().__init__(message)
        self.where = where
        self.message = message


@dataclass
class RawTrajectory:
    """A parsed file before its values are checked: columns in file order."""

    names: tuple[str, ...]
    times: array[float]
    values: array[float]  # row-major, len(names) per keyframe
    lines: array[int] | None  # the CSV line of each keyframe; None for JSON
    kp: list[float] | None = None
    kd: list[float] | None = None
    upper_only: bool = False


def check_names(names: Sequence[str], where: str) -> None:
    """Refuse an unknown or repeated joint name, or no name at all."""
    if not names:
        raise FormatProblem(where, "names no joint")
    seen: set[str] = set()
    for name in names:
        if name not in JOINT_INDEX:
            raise FormatProblem(where, f"unknown joint {name!r} (see the firmware-order table)")
        if name in seen:
            raise FormatProblem(where, f"joint {name} is named twice")
        seen.add(name)


# ---------------------------------------------------------------------- CSV

_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")


def _csv_number(text: str, column: str, where: str) -> float:
    if not text:
        raise FormatProblem(where, f"no value for {column}")
    if not _NUMBER.fullmatch(text):
        if text.lstrip("+-").lower() in {"nan", "inf", "infinity"}:
            raise FormatProblem(where, f"{column}={text} is not a finite number")
        raise FormatProblem(where, f"{column} value {text!r} is not a number")
    value = float(text)
    if not math.isfinite(value):
        raise FormatProblem(where, f"{column}={text} is not a finite number")
    return value


def _csv_fields(line: str, where: str) -> list[str]:
    try:
        (fields,) = csv.reader([line], strict=True)
    except (csv.Error, ValueError) as error:
        raise FormatProblem(where, f"malformed CSV: {error}") from None
    return [field.strip() for field in fields]


def parse_csv(text: str) -> RawTrajectory:
    """Header `t,<joint>,...`, then one keyframe per row; blank and `#` lines are skipped."""
    names: tuple[str, ...] | None = None
    raw: RawTrajectory | None = None
    for number, line in enumerate(text.split("\n"), start=1):
        line = line.removesuffix("\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        where = f"line {number}"
        fields = _csv_fields(line, where)
        if names is None:
            if fields[0] != "t":
                raise FormatProblem(where, "the header must be t, then joint names")
            names = tuple(fields[1:])
            check_names(names, where)
            raw = RawTrajectory(names, array("d"), array("d"), array("l"))
            continue
        assert raw is not None
        if len(fields) != len(names) + 1:
            raise FormatProblem(
                where, f"{len(fields)} values, but the header has {len(names) + 1} columns"
            )
        raw.times.append(_csv_number(fields[0], "t", where))
        raw.values.extend(_csv_number(v, n, where) for n, v in zip(names, fields[1:], strict=True))
        assert raw.lines is not None
        raw.lines.append(number)
    if raw is None:
        raise FormatProblem(None, "has no header line (t, then joint names)")
    return raw


# --------------------------------------------------------------------- JSON

_TOP_KEYS = ("keyframes", "upper_only", "kp", "kd", "description")
_KEYFRAME_KEYS = ("t", "positions")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    result: dict[str, Any] = {}
    for key, value in pairs:
        if key in result:
            raise FormatProblem(None, f"malformed JSON: key {key!r} appears twice in one object")
        result[key] = value
    return result


def _no_constant(name: str) -> float:
    raise FormatProblem(None, f"malformed JSON: {name} is not a finite number")


def _json_number(value: object, what: str, where: str | None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise FormatProblem(where, f"{what} must be a number, got {json.dumps(value)[:40]}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise FormatProblem(where, f"{what}={value} is not a finite number")
    return number


def _keys(obj: dict[str, Any], allowed: Sequence[str], what: str, where: str | None) -> None:
    for key in obj:
        if key not in allowed:
            raise FormatProblem(
                where, f"unknown key {key!r} in {what} (allowed: {', '.join(allowed)})"
            )


def _all_joints(value: object, what: str, where: str | None) -> list[float]:
    """25 numbers in firmware order, from a list or an object naming all 25 joints."""
    if isinstance(value, list):
        if len(value) != JOINT_COUNT:
            raise FormatProblem(where, f"{what} has {len(value)} values, it needs {JOINT_COUNT}")
        return [
            _json_number(v, f"{what}[{i}] ({JOINT_NAMES[i]})", where) for i, v in enumerate(value)
        ]
    if isinstance(value, dict):
        check_names(list(value), where or what)
        missing = [name for name in JOINT_NAMES if name not in value]
        if missing:
            raise FormatProblem(
                where, f"{what} must name all {JOINT_COUNT} joints; missing {missing[0]}"
            )
        return [_json_number(value[name], f"{what} {name}", where) for name in JOINT_NAMES]
    raise FormatProblem(where, f"{what} must be a list of {JOINT_COUNT} numbers or an object")


def _keyframe_positions(value: object, where: str) -> dict[str, float]:
    if isinstance(value, list):
        return dict(zip(JOINT_NAMES, _all_joints(value, "positions", where), strict=True))
    if not isinstance(value, dict):
        raise FormatProblem(where, "positions must be an object of joint names or a list of 25")
    check_names(list(value), where)
    return {name: _json_number(v, name, where) for name, v in value.items()}


def parse_json(text: str) -> RawTrajectory:
    """An object: keyframes [{t, positions}], optional upper_only, kp, kd, description."""
    try:
        top = json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_no_constant)
    except json.JSONDecodeError as error:
        where = f"line {error.lineno} column {error.colno}"
        raise FormatProblem(where, f"malformed JSON: {error.msg}") from None
    except RecursionError:
        raise FormatProblem(None, "malformed JSON: nested too deeply") from None
    if not isinstance(top, dict):
        raise FormatProblem(None, "must hold a JSON object with a keyframes list")
    _keys(top, _TOP_KEYS, "the trajectory", None)
    frames = top.get("keyframes")
    if not isinstance(frames, list):
        raise FormatProblem(None, "needs a keyframes list")
    if not frames:
        raise FormatProblem(None, "has no keyframes")
    upper_only = top.get("upper_only", False)
    if not isinstance(upper_only, bool):
        raise FormatProblem(None, "upper_only must be true or false")
    if not isinstance(top.get("description", ""), str):
        raise FormatProblem(None, "description must be a string")
    gains = [None if top.get(k) is None else _all_joints(top[k], k, None) for k in ("kp", "kd")]
    names: tuple[str, ...] = ()
    raw = RawTrajectory(names, array("d"), array("d"), None, gains[0], gains[1], upper_only)
    for k, frame in enumerate(frames, start=1):
        where = f"keyframe {k}"
        if not isinstance(frame, dict):
            raise FormatProblem(where, "must be an object with t and positions")
        _keys(frame, _KEYFRAME_KEYS, "a keyframe", where)
        for key in _KEYFRAME_KEYS:
            if key not in frame:
                raise FormatProblem(where, f"has no {key}")
        positions = _keyframe_positions(frame["positions"], where)
        if k == 1:
            names = raw.names = tuple(positions)
        elif set(positions) != set(names):
            extra = sorted(set(positions) - set(names), key=JOINT_INDEX.__getitem__)
            missing = sorted(set(names) - set(positions), key=JOINT_INDEX.__getitem__)
            detail = f"names {extra[0]}" if extra else f"does not name {missing[0]}"
            raise FormatProblem(
                where, f"{detail}, unlike keyframe 1 (every keyframe names the same joints)"
            )
        raw.times.append(_json_number(frame["t"], "t", where))
        raw.values.extend(positions[name] for name in names)
    return raw
