"""The little HTTP/1.1 the simulated manager speaks: one strict request in, one answer out.

Enough for a token endpoint and no more, so that every byte a client sends is
either understood or refused:

- a request line `METHOD SP TARGET SP HTTP/1.0|1.1`, header lines `Name: value`
  (no folded lines), a blank line, then exactly `Content-Length` bytes of body;
- no chunked bodies (a `Transfer-Encoding` is refused), no keep-alive: every
  answer says `Connection: close` and the connection ends after it;
- limits on the request line, the header block and the body, so a client
  cannot make the server hold more than a few tens of KiB per connection.

`read_head` reads up to the blank line; the caller decides from the head
whether it wants the body (`read_body`). Answers are JSON (`answer_bytes`).
"""

from __future__ import annotations

import asyncio
import json
import re
from dataclasses import dataclass, field

MAX_LINE = 8 * 1024
"""The longest request or header line read (bytes, with its CRLF)."""

MAX_HEADERS = 64
"""The most header lines a request may carry."""

REASONS = {
    100: "Continue",
    200: "OK",
    400: "Bad Request",
    401: "Unauthorized",
    404: "Not Found",
    405: "Method Not Allowed",
    408: "Request Timeout",
    413: "Content Too Large",
    500: "Internal Server Error",
}

_TOKEN = re.compile(r"[!#$%&'*+.^_`|~0-9A-Za-z-]+")
_VERSIONS = ("HTTP/1.0", "HTTP/1.1")


class HttpError(Exception):
    """A request the server answers with `status` and JSON `{"error": message}`."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True)
class RequestHead:
    """A request's line and headers (names lowercased; each name at most once)."""

    method: str
    path: str
    version: str
    headers: dict[str, str] = field(default_factory=dict)

    @property
    def content_length(self) -> int:
        """The body's declared length (0 without the header)."""
        return int(self.headers.get("content-length", "0"))

    @property
    def expects_continue(self) -> bool:
        """True when the client waits for `100 Continue` before sending its body."""
        return self.headers.get("expect", "").lower() == "100-continue"


async def read_head(reader: asyncio.StreamReader) -> RequestHead:
    """The request line and headers, or HttpError(400) naming what is malformed."""
    line = await _read_line(reader)
    parts = line.split(" ")
    if len(parts) != 3 or not _TOKEN.fullmatch(parts[0]) or not parts[1]:
        raise HttpError(400, "malformed request line")
    method, target, version = parts
    if version not in _VERSIONS:
        raise HttpError(400, f"unsupported protocol version {version[:16]!r}")
    if not target.startswith("/"):
        raise HttpError(400, "the request target must be a path")
    headers: dict[str, str] = {}
    for _ in range(MAX_HEADERS + 1):
        line = await _read_line(reader)
        if not line:
            return RequestHead(method, target.split("?", 1)[0], version, _checked(headers))
        name, colon, value = line.partition(":")
        if not colon or not _TOKEN.fullmatch(name):
            raise HttpError(400, "malformed header line")
        key = name.lower()
        if key in headers:
            raise HttpError(400, f"header {name} given twice")
        headers[key] = value.strip(" \t")
    raise HttpError(400, f"more than {MAX_HEADERS} header lines")


async def read_body(reader: asyncio.StreamReader, head: RequestHead) -> bytes:
    """Exactly the `Content-Length` bytes of the body; HttpError(400) if the client stops short."""
    try:
        return await reader.readexactly(head.content_length)
    except asyncio.IncompleteReadError:
        raise HttpError(400, "the body is shorter than its Content-Length") from None


def answer_bytes(status: int, body: object, headers: dict[str, str] | None = None) -> bytes:
    """A whole answer: status line, JSON headers, `Connection: close`, then `body` as JSON."""
    payload = json.dumps(body, separators=(",", ":")).encode()
    lines = [
        f"HTTP/1.1 {status} {REASONS.get(status, 'Error')}",
        "Content-Type: application/json",
        f"Content-Length: {len(payload)}",
        "Cache-Control: no-store",
        "Connection: close",
        *(f"{name}: {value}" for name, value in (headers or {}).items()),
    ]
    return ("\r\n".join(lines) + "\r\n\r\n").encode("latin-1") + payload


CONTINUE = b"HTTP/1.1 100 Continue\r\n\r\n"
"""The interim answer to a client that sent `Expect: 100-continue`."""


async def _read_line(reader: asyncio.StreamReader) -> str:
    """One CRLF-terminated line without its CRLF (a bare LF is tolerated, as RFC 9112 allows)."""
    try:
        raw = await reader.readuntil(b"\n")
    except asyncio.IncompleteReadError as error:
        raise HttpError(400, "the request ended before its headers did") from error
    except asyncio.LimitOverrunError:
        raise HttpError(400, f"a request line or header is over {MAX_LINE} bytes") from None
    if len(raw) > MAX_LINE:
        raise HttpError(400, f"a request line or header is over {MAX_LINE} bytes")
    line = raw[:-2] if raw.endswith(b"\r\n") else raw[:-1]
    if b"\r" in line or b"\x00" in line:
        raise HttpError(400, "a control character in the request head")
    try:
        return line.decode("ascii")
    except UnicodeDecodeError:
        raise HttpError(400, "the request head is not ASCII") from None


def _checked(headers: dict[str, str]) -> dict[str, str]:
    """`headers`, once the body's framing is one this server reads."""
    if "transfer-encoding" in headers:
        raise HttpError(400, "Transfer-Encoding is not supported; send a Content-Length")
    length = headers.get("content-length")
    if length is not None and not (length.isdigit() and len(length) <= 18):
        raise HttpError(400, "Content-Length is not a number")
    return headers
