"""A saved robot as plain values, and the checks on what a user types to save one.

asimov_cli.access.store reads and writes these; the types are re-exported there.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, get_args

from asimov_cli.motion.limits import WIRE_VX, WIRE_VY, WIRE_VYAW
from asimov_cli.session.errors import UsageError

Mode = Literal["udp", "hybrid", "livekit"]
MODES: tuple[Mode, ...] = get_args(Mode)

ENTRY_KEYS = ("mode", "udp_host", "manager_url", "credential", "room")
"""The keys of a `[robots.NAME]` entry, in the order they are written."""
LIMIT_KEYS = ("vx", "vy", "vyaw")
REQUIRED: Mapping[Mode, tuple[str, ...]] = {
    "udp": ("udp_host",),
    "hybrid": ("udp_host", "manager_url", "credential"),
    "livekit": ("manager_url", "credential"),
}
"""What each mode needs saved."""
SAVE_FLAGS: Mapping[str, str] = {
    "udp_host": "--udp HOST",
    "manager_url": "--manager URL",
    "credential": "--credential C",
}
"""The `asimov robots add` flag that saves each key a mode needs."""

_NAME = re.compile(r"[A-Za-z0-9._-]{1,64}")
_CAPS = {"vx": (WIRE_VX, "m/s"), "vy": (WIRE_VY, "m/s"), "vyaw": (WIRE_VYAW, "rad/s")}


@dataclass(frozen=True)
class RobotLimits:
    """Soft velocity limits for one robot: |vx|, |vy| in m/s, |vyaw| in rad/s."""

    vx: float
    vy: float
    vyaw: float


@dataclass(frozen=True)
class SavedRobot:
    """One `[robots.NAME]` entry: how to reach the robot, on which lane, and its limits.

    Only what its mode needs has to be set (`missing` names the rest). `extra`
    holds the entry's keys this program does not know, as read, so writing keeps them.
    """

    name: str
    mode: Mode | None = None
    udp_host: str | None = None
    manager_url: str | None = None
    credential: str | None = field(default=None, repr=False)  # a bearer secret
    room: str | None = None
    limits: RobotLimits | None = None
    extra: Mapping[str, object] = field(default_factory=dict)

    def effective_mode(self) -> Mode | None:
        """`mode`, else the one mode the saved fields allow, else None."""
        if self.mode is not None:
            return self.mode
        possible = [mode for mode in MODES if not self.missing(mode)]
        return possible[0] if len(possible) == 1 else None

    def missing(self, mode: Mode | None = None) -> tuple[str, ...]:
        """The keys `mode` (default: this robot's) needs that this entry lacks."""
        wanted = mode if mode is not None else self.mode
        if wanted is None:
            return ()
        return tuple(key for key in REQUIRED[wanted] if not getattr(self, key))


@dataclass(frozen=True)
class RobotStore:
    """The whole file: the default's name, the robots in file order, unknown top-level keys."""

    default: str | None = None
    robots: tuple[SavedRobot, ...] = ()
    extra: Mapping[str, object] = field(default_factory=dict)
    warnings: tuple[str, ...] = field(default=(), compare=False)  # for stderr, from loading

    def names(self) -> tuple[str, ...]:
        """The robots' names, in file order."""
        return tuple(robot.name for robot in self.robots)

    def get(self, name: str) -> SavedRobot | None:
        """The robot called `name`, or None."""
        return next((robot for robot in self.robots if robot.name == name), None)


def check_name(name: str) -> str:
    """`name` if it can name a saved robot (1–64 of letters, digits, `.`, `_`, `-`)."""
    if not _NAME.fullmatch(name):
        raise UsageError(f"bad robot name {name!r}: use 1 to 64 letters, digits, '.', '_' or '-'")
    return name


def check_mode(text: str) -> Mode:
    """`text` as a connection mode: udp, hybrid or livekit."""
    for mode in MODES:
        if text == mode:
            return mode
    raise UsageError(f"bad mode {text!r}: one of {', '.join(MODES)}")


def check_limits(limits: RobotLimits, source: str) -> RobotLimits:
    """`limits` if each is a finite number above 0 and at most the wire's cap for its axis."""
    for key in LIMIT_KEYS:
        number = getattr(limits, key)
        cap, unit = _CAPS[key]
        if not (math.isfinite(number) and 0 < number <= cap):
            raise UsageError(
                f"{source}: {key} must be above 0 and at most {cap:g} {unit}, got {number:g}"
            )
    return limits


def parse_limits(text: str, source: str = "--limits") -> RobotLimits:
    """`"VX,VY,VYAW"` (the form of `--limits` and `MENLO_LIMITS`) as checked limits."""
    parts = [part.strip() for part in text.split(",")]
    try:
        if len(parts) != 3:
            raise ValueError(text)
        vx, vy, vyaw = (float(part) for part in parts)
    except ValueError:
        raise UsageError(
            f"{source} must be three numbers VX,VY,VYAW (m/s, m/s, rad/s), got {text!r}"
        ) from None
    return check_limits(RobotLimits(vx, vy, vyaw), source)


def check_text(text: str, what: str) -> str:
    """`text` stripped, if it is not empty and holds no control character."""
    stripped = text.strip()
    if not stripped:
        raise UsageError(f"{what} is empty")
    if any(_unwritable(char) for char in stripped):
        raise UsageError(f"{what} holds a control character or bytes that are not UTF-8")
    return stripped


def normalize_manager_url(text: str, what: str = "the manager URL") -> str:
    """An http(s) URL for the manager: a bare host gets `http://`; no trailing slash."""
    url = check_text(text, what)
    if "://" not in url:
        url = "http://" + url
    scheme, _, rest = url.partition("://")
    host = rest.split("/", 1)[0].rpartition("@")[2]
    if scheme.lower() not in ("http", "https") or not host or host.startswith(":"):
        raise UsageError(f"{what} must be an http:// or https:// URL with a host, got {text!r}")
    return url.rstrip("/")


def _unwritable(char: str) -> bool:
    code = ord(char)
    return code < 0x20 or code == 0x7F or 0xD800 <= code <= 0xDFFF
