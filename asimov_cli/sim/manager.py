"""The simulated robot's manager: an SDK credential in, a LiveKit URL, room and token out.

A real robot runs a manager (facts §7) that a client asks for a join token
with `POST /api/livekit/token`, `Authorization: Bearer <credential>` and a
body `{"label": ...}` (or `{}`). `SimManager` answers the same way for the
simulator's room, so a client of the robot's manager (the vendor SDK's
`ManagerConfig`, our own) can be tested against `asimov sim --manager`:

- 200 `{"url", "room", "token", "identity", "role"}`. The `url` is the SFU's
  as the robot sees it, on `localhost` (scheme and port kept): a client puts
  the manager's host in its place, as it must for a real robot.
- The identity is `sdk-<credential id>-<label>`, at most 64 characters; the
  label is sanitized the way the vendor SDK says the manager does (anything
  but letters, digits, `_`, `.` and `-` becomes `-`, the ends are stripped,
  lowercased), and an empty or absent label gets one of the manager's making.
- 401 `{"error": "invalid credential"}` without a known bearer credential;
  400 for a body that is not a JSON object or a label that is not a string;
  413 for a body over 64 KiB; 404 for any other path; 405 for another method
  on this one. Never a redirect.

Tokens come from a `Mint` the caller injects (this layer does not import
livekit), so the rules here are testable with a fake. Every mint is logged as
one line, `manager: minted a <role> token for <identity>`: never a token or a
credential. The server is plain asyncio (`manager_http` reads the requests,
`http_server` holds the connections), in the caller's event loop:
`async with SimManager(...)` listens, and leaving the block closes the socket
and ends any connection still open.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import json
import re
import secrets
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol
from urllib.parse import urlsplit, urlunsplit

from asimov_cli.model.text import escape_control
from asimov_cli.sim import manager_http as http
from asimov_cli.sim.http_server import OneRequestServer

Role = Literal["control", "observe"]
"""What a credential's token may do: `control` publishes data (drives); `observe` only watches."""

TOKEN_PATH = "/api/livekit/token"
MAX_BODY = 64 * 1024
"""The largest request body the manager reads (bytes); a longer one is answered 413."""
MAX_IDENTITY = 64
REQUEST_TIMEOUT_S = 10.0
"""How long one connection may take to send its request before it is dropped."""

_LABEL_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


class Mint(Protocol):
    """Signs a join token for `identity` in `room`, with the grants of `role`."""

    def __call__(self, identity: str, room: str, *, role: Role) -> str: ...


@dataclass(frozen=True)
class Credential:
    """One SDK credential the manager accepts: its secret, the id in identities, its role."""

    secret: str = field(repr=False)
    id: str
    role: Role


def loopback_url(sfu_url: str) -> str:
    """`sfu_url` with its host replaced by `localhost`, scheme, port and path kept."""
    parts = urlsplit(sfu_url)
    netloc = "localhost" if parts.port is None else f"localhost:{parts.port}"
    return urlunsplit(parts._replace(netloc=netloc))


def sanitize_label(label: str) -> str:
    """The label as the manager keeps it: only `[a-z0-9_.-]`, no dash at either end."""
    return _LABEL_UNSAFE.sub("-", label).strip("-").lower()


def identity_for(credential_id: str, label: str) -> str:
    """`sdk-<credential id>-<label>`, the label cut so the whole is at most 64 characters."""
    prefix = f"sdk-{credential_id}-"
    return prefix + label[: max(0, MAX_IDENTITY - len(prefix))]


def parse_listen(value: str, default_host: str) -> tuple[str, int]:
    """`[HOST:]PORT` as (host, port); ValueError naming what is wrong.

    HOST is an IP address (IPv6 in brackets) or `localhost` (127.0.0.1); PORT
    is 0–65535, 0 for any free port.
    """
    text = value.strip()
    host, port_text = default_host, text
    if text.startswith("["):
        inside, bracket, rest = text[1:].partition("]")
        if not bracket or not rest.startswith(":"):
            raise ValueError(f"wants [HOST:]PORT (IPv6 as [ADDR]:PORT), got {value!r}")
        host, port_text = inside, rest[1:]
    elif ":" in text:
        host, _, port_text = text.rpartition(":")
        if ":" in host:
            raise ValueError(f"wants an IPv6 HOST in brackets, [ADDR]:PORT, got {value!r}")
    if not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
        raise ValueError(f"wants [HOST:]PORT with a port 0-65535, got {value!r}")
    if host == "localhost":
        host = "127.0.0.1"
    try:
        ipaddress.ip_address(host)
    except ValueError:
        raise ValueError(f"wants an IP address (or localhost) as HOST, got {host!r}") from None
    return host, int(port_text)


def default_listen_host(sfu_url: str) -> str:
    """Where the manager listens unless told: the SFU URL's host if it is an IP, else 127.0.0.1."""
    host = urlsplit(sfu_url).hostname or ""
    try:
        return str(ipaddress.ip_address(host))
    except ValueError:
        return "127.0.0.1"


@dataclass(frozen=True)
class Answer:
    """One HTTP answer: status, JSON body, extra headers."""

    status: int
    body: dict[str, str]
    headers: dict[str, str] = field(default_factory=dict)


class SimManager(OneRequestServer):
    """The token endpoint of one room, served on `host:port` while the block runs.

    `url` is the loopback SFU URL it answers, `room` the room, `minted` how many
    tokens it has minted. `start` listens, `close` (or leaving `async with`) stops.
    """

    def __init__(
        self,
        *,
        sfu_url: str,
        room: str,
        credentials: Sequence[Credential],
        mint: Mint,
        log: Callable[[str], None],
    ) -> None:
        self.url = loopback_url(sfu_url)
        self.room = room
        self._credentials = tuple(credentials)
        self._mint = mint
        self._log = log
        super().__init__(self._serve, timeout_s=REQUEST_TIMEOUT_S)
        self.minted = 0

    def answer(self, method: str, path: str, authorization: str | None, body: bytes) -> Answer:
        """The answer to one request whose body was read (the rules in the module docstring)."""
        refused = self._route(method, path)
        if refused is not None:
            return refused
        credential = self._credential(authorization)
        if credential is None:
            return Answer(401, {"error": "invalid credential"}, {"WWW-Authenticate": "Bearer"})
        try:
            request = json.loads(body)
        except (ValueError, UnicodeDecodeError):
            request = None
        if not isinstance(request, dict):
            return Answer(400, {"error": "the body must be a JSON object"})
        label = request.get("label", "")
        if not isinstance(label, str):
            return Answer(400, {"error": "label must be a string"})
        kept = sanitize_label(label) or f"sim-{secrets.token_hex(3)}"
        identity = identity_for(credential.id, kept)
        token = self._mint(identity, self.room, role=credential.role)
        self.minted += 1
        self._log(f"manager: minted a {credential.role} token for {identity}")
        return Answer(
            200,
            {
                "url": self.url,
                "room": self.room,
                "token": token,
                "identity": identity,
                "role": credential.role,
            },
        )

    def _route(self, method: str, path: str) -> Answer | None:
        if path != TOKEN_PATH:
            return Answer(404, {"error": "not found"})
        if method != "POST":
            return Answer(405, {"error": f"use POST on {TOKEN_PATH}"}, {"Allow": "POST"})
        return None

    def _credential(self, authorization: str | None) -> Credential | None:
        scheme, _, given = (authorization or "").strip().partition(" ")
        given = given.strip()
        if scheme.lower() != "bearer" or not given:
            return None
        found = None
        for credential in self._credentials:
            # Every credential compared, in constant time: the answer's timing says nothing.
            if hmac.compare_digest(credential.secret.encode(), given.encode()):
                found = credential
        return found

    async def _serve(
        self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter
    ) -> tuple[bytes, bool]:
        """Read one request; the whole answer to it, and whether input may be left unread."""
        try:
            head = await http.read_head(reader)
            refused = self._route(head.method, head.path)
            if refused is None and head.content_length > MAX_BODY:
                refused = Answer(413, {"error": f"the body is over {MAX_BODY} bytes"})
            if refused is not None:
                self._refused(head.method, head.path, refused)
                return http.answer_bytes(refused.status, refused.body, refused.headers), True
            if head.expects_continue:
                writer.write(http.CONTINUE)
            body = await http.read_body(reader, head)
        except http.HttpError as error:
            self._log(f"manager: refused a malformed request: {error.message} ({error.status})")
            return http.answer_bytes(error.status, {"error": error.message}), True
        try:
            answer = self.answer(head.method, head.path, head.headers.get("authorization"), body)
        except Exception as error:  # a failing mint is the server's fault, not the client's
            self._log(f"manager: could not mint a token: {type(error).__name__}")
            return http.answer_bytes(500, {"error": "could not mint a token"}), False
        if answer.status != 200:
            self._refused(head.method, head.path, answer)
        return http.answer_bytes(answer.status, answer.body, answer.headers), False

    def _refused(self, method: str, path: str, answer: Answer) -> None:
        reason = answer.body.get("error", "")
        self._log(
            f"manager: refused {escape_control(method)} {escape_control(path[:200])}: "
            f"{reason} ({answer.status})"
        )
