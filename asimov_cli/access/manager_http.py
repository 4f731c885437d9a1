"""One POST to a robot's manager, over the standard library, with every failure as one line.

`post_json` is blocking (run it in a thread); it sends the credential to the URL it was
given and nowhere else: no redirect is followed and no proxy is used. Every message it
builds names the manager by its base URL, never the credential: server text that echoes
the credential has it replaced before it is shown.
"""

from __future__ import annotations

import http.client
import json
import socket
import ssl
import urllib.error
import urllib.request
from typing import Any

from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import AuthError, LinkError

MAX_ANSWER_BYTES = 64 * 1024
"""An answer larger than this is not a token reply; at most one byte more is read."""

SHOWN_DETAIL_CHARS = 200
"""How much of a server's error text a message quotes."""

TOO_OLD = "manager too old or not a manager"


class ManagerError(LinkError):
    """The robot's manager could not be asked, or its answer cannot be used (exit 1)."""


class ManagerAuthError(ManagerError, AuthError):
    """The manager refused the credential (HTTP 401 or 403)."""


class ManagerUnreachable(ManagerError):
    """Nothing answered at the manager's address within the timeout."""


class _RefuseRedirects(urllib.request.HTTPRedirectHandler):
    """Never follow a redirect: urllib would carry the Authorization header to the new URL."""

    def redirect_request(self, *args: Any, **kwargs: Any) -> None:
        return None  # urllib then raises the 3xx as an HTTPError


def _opener() -> urllib.request.OpenerDirector:
    # No proxy from the environment: the manager is on the robot's network and the
    # credential travels in clear over http://, so it goes straight there or not at all.
    return urllib.request.build_opener(urllib.request.ProxyHandler({}), _RefuseRedirects)


def shown(text: str, secret: str) -> str:
    """Server text as a message may quote it: `secret` masked, cut short, controls escaped."""
    if secret:
        text = text.replace(secret, "<credential>")
    text = text.strip()
    if len(text) > SHOWN_DETAIL_CHARS:
        text = text[:SHOWN_DETAIL_CHARS] + "..."
    return escape_control(text)


def error_detail(body: bytes) -> str:
    """What an error answer says: its JSON `error`, else its `detail`, else the body itself."""
    text = body.decode("utf-8", errors="replace")
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        return text
    if isinstance(data, dict):
        for key in ("error", "detail"):
            value = data.get(key)
            if isinstance(value, str) and value.strip():
                return value
            if value not in (None, "", [], {}):
                return json.dumps(value)
    return text


def _unreachable_reason(exc: BaseException, timeout_s: float) -> str:
    if isinstance(exc, urllib.error.URLError) and isinstance(exc.reason, BaseException):
        exc = exc.reason
    if isinstance(exc, TimeoutError):
        return f"no answer within {timeout_s:g} s"
    if isinstance(exc, ConnectionRefusedError):
        return "connection refused"
    if isinstance(exc, socket.gaierror):
        return "the name does not resolve"
    if isinstance(exc, ssl.SSLError):
        return f"TLS failed: {exc.reason or exc}"
    if isinstance(exc, ConnectionResetError):
        return "the connection was closed without an answer"
    if isinstance(exc, urllib.error.URLError):
        return str(exc.reason)
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc)


def _http_error(manager: str, exc: urllib.error.HTTPError, credential: str) -> ManagerError:
    code = exc.code
    if 300 <= code < 400:
        location = shown(exc.headers.get("Location") or "nowhere", credential)
        return ManagerError(
            f"the manager at {manager} answered {code} (a redirect to {location}); redirects "
            "are not followed, so the credential goes only to the address given: "
            "give the manager's own address"
        )
    try:
        body = exc.read(MAX_ANSWER_BYTES + 1)[:MAX_ANSWER_BYTES]
    except (OSError, http.client.HTTPException):
        body = b""
    detail = shown(error_detail(body), credential) or shown(str(exc.reason), credential)
    if code in (401, 403):
        return ManagerAuthError(
            f"the manager at {manager} refused the credential ({code}: {detail})"
        )
    return ManagerError(f"the manager at {manager} answered {code}: {detail}")


def post_json(
    manager: str, path: str, credential: str, body: dict[str, Any], timeout_s: float
) -> dict[str, Any]:
    """POST `body` to `manager + path` with the credential as a bearer; the JSON object answered.

    Raises ManagerAuthError (401/403), ManagerUnreachable (no connection, no answer in
    time) or ManagerError (any other HTTP error, a redirect, an answer that is not a JSON
    object of at most MAX_ANSWER_BYTES).
    """
    request = urllib.request.Request(
        manager + path,
        data=json.dumps(body).encode(),
        method="POST",
        headers={
            "Authorization": f"Bearer {credential}",
            "Content-Type": "application/json",
            "Accept": "application/json",
        },
    )
    try:
        with _opener().open(request, timeout=timeout_s) as response:
            raw: bytes = response.read(MAX_ANSWER_BYTES + 1)
            content_type = response.headers.get("Content-Type") or "no Content-Type"
    except urllib.error.HTTPError as exc:
        with exc:  # it holds the connection open until closed
            error = _http_error(manager, exc, credential)
        raise error from None
    except http.client.HTTPException:
        raise ManagerError(
            f"the manager at {manager} answered something that is not HTTP: {TOO_OLD}"
        ) from None
    except OSError as exc:  # URLError and TimeoutError are OSErrors
        reason = shown(_unreachable_reason(exc, timeout_s), credential)
        raise ManagerUnreachable(
            f"cannot reach the manager at {manager} ({reason}): check the address, that the "
            "manager is running on the robot, and that this machine is on the robot's network"
        ) from None
    return _json_object(manager, raw, shown(content_type, credential))


def _json_object(manager: str, raw: bytes, content_type: str) -> dict[str, Any]:
    if len(raw) > MAX_ANSWER_BYTES:
        raise ManagerError(
            f"the manager at {manager} answered more than {MAX_ANSWER_BYTES // 1024} KiB: {TOO_OLD}"
        )
    try:
        payload = json.loads(raw)
    except (ValueError, RecursionError):  # UnicodeDecodeError is a ValueError
        what = (
            "an empty body" if not raw.strip() else f"something that is not JSON ({content_type})"
        )
        raise ManagerError(f"the manager at {manager} answered {what}: {TOO_OLD}") from None
    if not isinstance(payload, dict):
        kind = {list: "a list", str: "a string", bool: "a boolean"}.get(type(payload), "a number")
        kind = "null" if payload is None else kind
        raise ManagerError(
            f"the manager at {manager} answered JSON {kind}, not an object: {TOO_OLD}"
        )
    return payload
