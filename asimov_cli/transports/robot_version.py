"""The UDP lane's version gate: which robot answers at HOST, asked before any UDP socket opens.

    version = await fetch_robot_version("10.0.0.5")
    check_supported(version, allow_unsupported=False)

`fetch_robot_version` makes one HTTP/1.1 GET of `/api/version` on the edge's
HTTP port (version_http.py: no proxy, no redirect followed, one deadline for
the connection, the head and the body, at most VERSION_MAX_BYTES read) and
reads the answer strictly: one JSON object without duplicate keys, a
`robot_model` name and a `robot_os_version` of the form MAJOR.MINOR.PATCH
with an optional pre-release or dev suffix. Fetching and reading fail closed:
RobotUnreachable when nothing usable answered, UnsupportedRobot when the
answer cannot be read. `check_supported` is the policy: asimov_1 on Robot OS
0.2.3 or later on the 0.2 line; only it is waived by
`--allow-unsupported-robot`.

A suffix marks a build before its release (as in PEP 440 and SemVer), so
0.2.3rc1 and 0.2.3.dev.… come before 0.2.3 and are refused, while 0.2.4rc1
comes after it and is accepted. Every message is one line that names the URL
asked, quotes the robot's text escaped and cut short, and ends with "nothing
was sent".
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

from asimov_cli.session.errors import UnsupportedRobot
from asimov_cli.transports.version_http import get_document, shown, version_url
from asimov_cli.wire.udp_lane import VERSION_MAX_BYTES, VERSION_PORT

SUPPORTED_MODEL = "asimov_1"
SUPPORTED_LINE = (0, 2)
"""The Robot OS line (major, minor) this build drives."""
MIN_PATCH = 3
"""The first release on that line it drives: 0.2.3."""
_VERSION_MAX_CHARS = 64

_NUMBER = r"(?:0|[1-9][0-9]*)"
_OS_VERSION = re.compile(
    rf"(?P<major>{_NUMBER})\.(?P<minor>{_NUMBER})\.(?P<patch>{_NUMBER})"
    # 0.2.4rc1, 0.2.4-rc.1, 0.2.4.dev3, 0.2.4.dev.202501011200.abc1234(.dirty.202501011200)
    r"(?P<suffix>[-.]?(?:alpha|beta|a|b|rc|pre|dev)(?:[-.]?[0-9]+)?(?:\.[0-9a-z]+)*)?",
    re.ASCII | re.IGNORECASE,
)


@dataclass(frozen=True)
class RobotVersion:
    """What the robot answered at /api/version: its model, its Robot OS, the text itself."""

    model: str
    os_version: str
    document: str
    """The answer as received (a JSON object), for `diag`'s system info."""


@dataclass(frozen=True)
class OsVersion:
    """A `robot_os_version` in parts; `suffix` is non-empty for a pre-release or dev build."""

    major: int
    minor: int
    patch: int
    suffix: str


def parse_os_version(text: str) -> OsVersion | None:
    """`text` as MAJOR.MINOR.PATCH[suffix], or None when it is not one (no blanks, no `v`)."""
    match = _OS_VERSION.fullmatch(text) if len(text) <= _VERSION_MAX_CHARS else None
    if match is None:
        return None
    return OsVersion(
        int(match["major"]), int(match["minor"]), int(match["patch"]), match["suffix"] or ""
    )


async def fetch_robot_version(
    host: str, port: int = VERSION_PORT, *, timeout: float = 5.0, address: str | None = None
) -> RobotVersion:
    """Ask `http://HOST:PORT/api/version` which robot this is, within `timeout` s in all.

    `address` (HOST already resolved) is where to connect; HOST is what the
    request and the messages name. RobotUnreachable (exit 3) when it cannot be
    reached, does not answer in time or answers another status than 200;
    UnsupportedRobot (exit 3) when the answer is longer than VERSION_MAX_BYTES
    or is not a version document.
    """
    url = version_url(host, port)
    body = await get_document(host, port, address=address or host, timeout=timeout)
    return parse_version_document(body, url)


def parse_version_document(body: bytes, url: str) -> RobotVersion:
    """The robot's answer read strictly (module docstring); UnsupportedRobot when it cannot be."""
    if len(body) > VERSION_MAX_BYTES:
        raise _unreadable(url, f"more than {VERSION_MAX_BYTES} bytes", body)
    try:
        text = body.decode("utf-8")
        data = json.loads(text, object_pairs_hook=_unique_keys)
    except _DuplicateKey as exc:
        twice = f"a JSON object with the key '{shown(exc.key)}' twice"
        raise _unreadable(url, twice, body) from None
    except (ValueError, RecursionError):  # UnicodeDecodeError is a ValueError
        what = "an empty body" if not body.strip() else "something that is not JSON"
        raise _unreadable(url, what, body) from None
    if not isinstance(data, dict):
        raise _unreadable(url, "JSON that is not an object", body)
    model = data.get("robot_model")
    if not isinstance(model, str) or not model or model.strip() != model:
        raise _unreadable(url, f"robot_model {_value(model)}, not a model name", body)
    os_version = data.get("robot_os_version")
    if not isinstance(os_version, str) or parse_os_version(os_version) is None:
        raise _unreadable(
            url, f"robot_os_version {_value(os_version)}, not a MAJOR.MINOR.PATCH version", body
        )
    return RobotVersion(model=model, os_version=os_version, document=text)


def is_supported(version: RobotVersion) -> bool:
    """True for asimov_1 on Robot OS 0.2.3 or later on the 0.2 line (not a 0.2.3 pre-release)."""
    parts = parse_os_version(version.os_version)
    if version.model != SUPPORTED_MODEL or parts is None:
        return False
    if (parts.major, parts.minor) != SUPPORTED_LINE:
        return False
    return parts.patch > MIN_PATCH or (parts.patch == MIN_PATCH and not parts.suffix)


def check_supported(version: RobotVersion, *, allow_unsupported: bool) -> None:
    """UnsupportedRobot (exit 3) unless `is_supported(version)` or `allow_unsupported`."""
    if allow_unsupported or is_supported(version):
        return
    major, minor = SUPPORTED_LINE
    raise UnsupportedRobot(
        f"the robot answered robot_model '{shown(version.model)}' on Robot OS "
        f"'{shown(version.os_version)}': asimov drives {SUPPORTED_MODEL} on Robot OS "
        f"{major}.{minor}.{MIN_PATCH} or later on the {major}.{minor} line "
        "(--allow-unsupported-robot waives this check, at your own risk); nothing was sent"
    )


class _DuplicateKey(ValueError):
    def __init__(self, key: str) -> None:
        self.key = key
        super().__init__(key)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's pairs as a dict; a key seen twice is refused, never last-one-wins."""
    data: dict[str, Any] = {}
    for key, value in pairs:
        if key in data:
            raise _DuplicateKey(key)
        data[key] = value
    return data


def _value(value: object) -> str:
    """A value of the answer as a message names it: 'text' for a string, else its JSON."""
    if value is None:
        return "missing"
    if isinstance(value, str):
        return f"'{shown(value)}'"
    return shown(json.dumps(value, ensure_ascii=False))


def _unreadable(url: str, what: str, body: bytes) -> UnsupportedRobot:
    answer = shown(body.decode("utf-8", errors="replace"))
    return UnsupportedRobot(f"{url} answered {what} ('{answer}'): nothing was sent")
