"""The robot's manager swaps an owner's SDK credential for a LiveKit URL, room and token.

An owner holds no LiveKit secret: the manager on the robot (asimov-manager, HTTP) mints a
short-lived join token for a credential from its Developer page:
`POST <manager>/api/livekit/token` with the credential as a bearer and `{"label": ...}`.
The manager names the participant `sdk-<credential id>-<label>`, and LiveKit evicts the
older of two participants with one identity, so a process keeps one label for every token
it asks for (a rejoin is the same participant) and two processes never share one.

Nothing here opens a socket until `request_token` (or a `TokenSource`) is awaited, and
nothing here logs or shows the credential or a token.
"""

from __future__ import annotations

import asyncio
import functools
import ipaddress
import json
import logging
import math
import os
import re
import secrets
import socket
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any
from urllib.parse import urlsplit, urlunsplit

from asimov_cli.access.manager_http import (
    TOO_OLD,
    ManagerAuthError,
    ManagerError,
    ManagerUnreachable,
    post_json,
    shown,
)
from asimov_cli.session.errors import AuthError, UsageError
from asimov_cli.transports.livekit_token import read_claims

__all__ = [
    "DEFAULT_TIMEOUT_S",
    "MAX_LABEL_CHARS",
    "TOKEN_PATH",
    "ManagerAuthError",
    "ManagerError",
    "ManagerGrant",
    "ManagerUnreachable",
    "Role",
    "TokenSource",
    "check_credential",
    "check_label",
    "default_label",
    "manager_base_url",
    "request_token",
    "rewrite_loopback",
]

log = logging.getLogger(__name__)

TOKEN_PATH = "/api/livekit/token"
DEFAULT_TIMEOUT_S = 5.0

MAX_LABEL_CHARS = 48
"""The manager's identity `sdk-<credential id>-<label>` holds 64 characters at most: a
48-character label leaves 11 for the credential id (64 - len("sdk-") - len("-") - 48)."""

_LABEL = re.compile(rf"[A-Za-z0-9._-]{{1,{MAX_LABEL_CHARS}}}")
_LABEL_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
_HOST_CHARS = 16
_SFU_SCHEMES = frozenset({"ws", "wss", "http", "https"})


class Role(StrEnum):
    """What a credential may do in the robot's room."""

    CONTROL = "control"  # drive, talk through the speaker
    OBSERVE = "observe"  # watch only: the token cannot publish data or call RPCs


@dataclass(frozen=True)
class ManagerGrant:
    """One answer of the manager: where to join, as whom, with which token and role."""

    url: str  # the LiveKit URL as this machine reaches it (loopback rewritten)
    room: str  # the robot's room, robot-<serial>
    token: str = field(repr=False)  # a live join grant: never shown
    identity: str | None  # the participant identity, when the manager says
    role: Role
    manager: str  # the manager's base URL, as manager_base_url made it


def manager_base_url(text: str) -> str:
    """The manager's base URL from what a user typed: `http://` added to a bare host.

    `192.168.1.5` -> `http://192.168.1.5`; `robot.local:8080/` -> `http://robot.local:8080`.
    UsageError when it is empty, not http(s), has no host, a bad port, or carries
    a user name, a query or a fragment (the URL is shown in every error message).
    """
    url = text.strip()
    if not url:
        raise UsageError("the manager URL is empty (give a host such as 192.168.1.5)")
    if "://" not in url:
        url = "http://" + (f"[{url}]" if _is_ipv6(url) else url)
    shown_url = _safe(url)
    parts = urlsplit(url)
    if "@" in parts.netloc or parts.query or parts.fragment:  # checked first: never echoed
        raise UsageError(
            "the manager URL must be scheme://host[:port][/path], "
            "without a user name, a query or a fragment"
        )
    scheme = parts.scheme.lower()
    if scheme not in ("http", "https"):
        raise UsageError(f"the manager URL must be http:// or https://, not {shown_url}")
    try:
        parts.port  # noqa: B018 - parsing the port is the check
    except ValueError:
        raise UsageError(f"the manager URL {shown_url} has a bad port") from None
    if not parts.hostname:
        raise UsageError(f"the manager URL {shown_url} names no host")
    return urlunsplit((scheme, parts.netloc.lower(), parts.path.rstrip("/"), "", ""))


def _safe(text: str) -> str:
    """Text from a user or a server as a message shows it: short, controls escaped."""
    return shown(text, "")


def _is_ipv6(text: str) -> bool:
    try:
        return ipaddress.ip_address(text).version == 6
    except ValueError:
        return False


def default_label() -> str:
    """`<hostname, at most 16 chars>-<6 random hex>`, made once per process and kept.

    One label per process: every token it asks for names the same participant, so a
    rejoin replaces itself, while another process on the same credential gets its own
    and never evicts this one. A forked child makes its own. Hostname characters the
    manager would not keep become `-`.
    """
    return _label_of_process(os.getpid())


@functools.cache
def _label_of_process(pid: int) -> str:
    host = socket.gethostname().split(".")[0]
    host = _LABEL_UNSAFE.sub("-", host).strip("-").lower()[:_HOST_CHARS].strip("-")
    return f"{host or 'host'}-{secrets.token_hex(3)}"


def check_label(text: str) -> str:
    """`text` if it is a usable label, else UsageError naming the rule."""
    if not _LABEL.fullmatch(text):
        raise UsageError(
            f"the label '{_safe(text)}' must be 1 to {MAX_LABEL_CHARS} characters "
            "from A-Z a-z 0-9 . _ -"
        )
    return text


def check_credential(text: str) -> str:
    """`text` if it can be sent as a bearer credential; UsageError (never quoting it) if not."""
    if not text.strip():
        raise UsageError("the credential is empty (copy it from the manager's Developer page)")
    for position, char in enumerate(text, start=1):
        if not ("!" <= char <= "~"):
            raise UsageError(
                "the credential must be printable ASCII without spaces "
                f"(character {position} of {len(text)} is not)"
            )
    return text


def rewrite_loopback(sfu_url: str, manager: str) -> str:
    """`sfu_url` as this machine reaches it: a loopback host becomes the manager's host.

    The manager runs on the robot beside the SFU, so it may answer `ws://localhost:7880`,
    which is right only on the robot. The scheme, port, path and query stay; any other
    host is kept as it is.
    """
    parts = urlsplit(sfu_url)
    if not _is_loopback(parts.hostname):
        return sfu_url
    try:
        port = parts.port
    except ValueError:
        return sfu_url  # not a URL a transport can use either way; leave it to say so
    host = urlsplit(manager).hostname or ""
    if ":" in host:  # an IPv6 address takes its brackets back in a URL
        host = f"[{host}]"
    netloc = f"{host}:{port}" if port is not None else host
    return urlunsplit(parts._replace(netloc=netloc))


def _is_loopback(host: str | None) -> bool:
    if host is None:
        return False
    host = host.rstrip(".").lower()
    if host == "localhost":
        return True
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        return False
    return address.is_loopback or address.is_unspecified  # 0.0.0.0 and :: mean "here" too


async def request_token(
    manager: str, credential: str, label: str, *, timeout_s: float = DEFAULT_TIMEOUT_S
) -> ManagerGrant:
    """Ask the manager for one LiveKit token for `label`; the grant, its URL made reachable.

    UsageError (nothing sent) for a bad manager URL, credential or label; ManagerAuthError
    when the manager refuses the credential; ManagerUnreachable when nothing answers
    within `timeout_s`; ManagerError for any other failure or an unusable answer.
    """
    base = manager_base_url(manager)
    check_credential(credential)
    check_label(label)
    if not (math.isfinite(timeout_s) and timeout_s > 0):
        raise ValueError(f"timeout_s must be a positive number of seconds, not {timeout_s!r}")
    log.debug("asking the manager at %s for a LiveKit token (label %s)", base, label)
    answer = await asyncio.to_thread(
        post_json, base, TOKEN_PATH, credential, {"label": label}, timeout_s
    )
    grant = _grant(base, answer, credential)
    log.debug(
        "the manager at %s granted room %s at %s as %s (%s)",
        base,
        _safe(grant.room),
        _safe(grant.url),
        _safe(grant.identity or "an unnamed identity"),
        grant.role,
    )
    return grant


def _grant(manager: str, answer: dict[str, Any], credential: str) -> ManagerGrant:
    unusable = [key for key in ("url", "room", "token") if not _text(answer.get(key))]
    if unusable:
        raise ManagerError(
            f"the manager at {manager} answered without a non-empty "
            f"{', '.join(unusable)}: {TOO_OLD}"
        )
    url, room, token = str(answer["url"]), str(answer["room"]), str(answer["token"])
    if not _usable_sfu_url(url):
        raise ManagerError(
            f"the manager at {manager} answered a LiveKit URL that is not ws:// or wss:// "
            f"({shown(url, credential)}): {TOO_OLD}"
        )
    identity = answer.get("identity")
    return ManagerGrant(
        url=rewrite_loopback(url, manager),
        room=room,
        token=token,
        identity=identity if _text(identity) else None,
        role=_role(manager, answer.get("role"), token, credential),
        manager=manager,
    )


def _usable_sfu_url(url: str) -> bool:
    parts = urlsplit(url)
    try:
        parts.port  # noqa: B018 - parsing the port is the check
    except ValueError:
        return False
    return parts.scheme.lower() in _SFU_SCHEMES and bool(parts.hostname)


def _text(value: object) -> bool:
    return isinstance(value, str) and bool(value.strip())


def _role(manager: str, answered: object, token: str, credential: str) -> Role:
    """The role the manager named, else what the token's grants allow."""
    if answered is not None:
        known = {role.value: role for role in Role}
        if isinstance(answered, str) and answered in known:
            return known[answered]
        quoted = shown(answered if isinstance(answered, str) else json.dumps(answered), credential)
        raise ManagerError(
            f"the manager at {manager} answered an unknown role '{quoted}' "
            f"(expected {Role.CONTROL} or {Role.OBSERVE})"
        )
    try:
        claims = read_claims(token)
    except AuthError as exc:
        raise ManagerError(
            f"the manager at {manager} answered no role and {exc}: {TOO_OLD}"
        ) from None
    return Role.CONTROL if claims.can_publish_data else Role.OBSERVE


class TokenSource:
    """A fresh token from the manager for every join, always with the same label.

    A transport awaits it before each join (the first and every rejoin). The manager
    URL, credential and label are checked here, before anything is sent.
    """

    def __init__(
        self, manager: str, credential: str, label: str, *, timeout_s: float = DEFAULT_TIMEOUT_S
    ) -> None:
        self.manager = manager_base_url(manager)
        self._credential = check_credential(credential)
        self.label = check_label(label)
        self.timeout_s = timeout_s
        self.minted = 0  # tokens fetched so far

    async def __call__(self) -> ManagerGrant:
        """A new grant from the manager (see `request_token` for the errors)."""
        grant = await request_token(
            self.manager, self._credential, self.label, timeout_s=self.timeout_s
        )
        self.minted += 1
        return grant

    def __repr__(self) -> str:
        return f"TokenSource(manager={self.manager!r}, label={self.label!r}, minted={self.minted})"
