"""One bounded HTTP/1.1 GET of the edge's `/api/version`, over asyncio streams.

The request goes straight to the address given: no proxy from the
environment, no redirect followed (a 3xx is an answer that is not 200). One
deadline covers the connection, the head and the body, so a robot that
trickles its answer byte by byte cannot hold the gate open; at most one byte
more than VERSION_MAX_BYTES of body is read (Content-Length, chunked or up to
the close). Failures are one line naming the URL and ending "nothing was
sent": RobotUnreachable when nothing usable answered (refused, timed out, not
200), UnsupportedRobot when the answer is not HTTP or is too long.
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import socket

from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import RobotUnreachable, UnsupportedRobot
from asimov_cli.wire.udp_lane import VERSION_MAX_BYTES, VERSION_PATH

HEAD_MAX_BYTES = 16 * 1024
"""A status line and headers longer than this are not the edge's answer."""
SHOWN_CHARS = 120
"""How much of the robot's text a message quotes (after escaping)."""
_STATUS_LINE = re.compile(rb"HTTP/1\.[01] ([0-9]{3})(?: ([^\r\n]*))?")


def version_url(host: str, port: int) -> str:
    """`http://HOST:PORT/api/version`, as messages name it."""
    return f"http://{_authority(host, port)}{VERSION_PATH}"


def _authority(host: str, port: int) -> str:
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


async def get_document(host: str, port: int, *, address: str, timeout: float) -> bytes:
    """The body of a 200 answer to `GET /api/version` from `address`:`port` (HOST named).

    The body returned may be one byte over VERSION_MAX_BYTES when the robot
    sent more without saying so up front: the caller refuses it.
    """
    url = version_url(host, port)
    try:
        async with asyncio.timeout(timeout):
            return await _exchange(host, port, address, url)
    except TimeoutError:
        raise RobotUnreachable(
            f"{url} did not answer within {timeout:g} s: nothing was sent"
        ) from None
    except OSError as exc:
        raise RobotUnreachable(f"cannot reach {url} ({_reason(exc)}): nothing was sent") from None


async def _exchange(host: str, port: int, address: str, url: str) -> bytes:
    reader, writer = await asyncio.open_connection(address, port, limit=HEAD_MAX_BYTES)
    try:
        writer.write(
            (
                f"GET {VERSION_PATH} HTTP/1.1\r\nHost: {_authority(host, port)}\r\n"
                "Accept: application/json\r\nUser-Agent: asimov-cli\r\nConnection: close\r\n\r\n"
            ).encode("ascii")
        )
        await writer.drain()
        headers = await _read_head(reader, url)
        return await _read_body(reader, headers, url)
    finally:
        writer.close()
        with contextlib.suppress(OSError):
            await writer.wait_closed()


async def _read_head(reader: asyncio.StreamReader, url: str) -> dict[str, str]:
    """The headers of a 200 answer (names lowercased); RobotUnreachable for another status."""
    try:
        head = await reader.readuntil(b"\r\n\r\n")
    except asyncio.IncompleteReadError as exc:
        if not exc.partial:
            raise RobotUnreachable(
                f"{url} closed the connection without answering: nothing was sent"
            ) from None
        raise _not_http(url, exc.partial) from None
    except asyncio.LimitOverrunError:
        raise _not_http(url, b"", f"a head longer than {HEAD_MAX_BYTES} bytes") from None
    status_line, *lines = head[:-4].split(b"\r\n")
    match = _STATUS_LINE.fullmatch(status_line)
    if match is None:
        raise _not_http(url, head)
    status = int(match[1])
    if status != 200:
        reason = _shown(match[2] or b"")
        raise RobotUnreachable(
            f"{url} answered HTTP {status}{' ' + reason if reason else ''}: nothing was sent"
        )
    headers: dict[str, str] = {}
    for line in lines:
        name, colon, value = line.partition(b":")
        if not colon:
            raise _not_http(url, head)
        key = name.strip().lower().decode("latin-1")
        text = value.strip().decode("latin-1")
        if key in headers and headers[key] != text:
            raise _not_http(url, head, f"two {key} headers")
        headers[key] = text
    return headers


async def _read_body(reader: asyncio.StreamReader, headers: dict[str, str], url: str) -> bytes:
    if "chunked" in headers.get("transfer-encoding", "").lower():
        return await _read_chunked(reader, url)
    length = headers.get("content-length")
    if length is None:
        return await _read_to_close(reader)
    if not length.isdigit():
        raise _not_http(url, b"", f"Content-Length '{_shown(length.encode())}'")
    size = int(length)
    if size > VERSION_MAX_BYTES:
        raise UnsupportedRobot(
            f"{url} answered {size} bytes, more than the {VERSION_MAX_BYTES} a version "
            "answer may have: nothing was sent"
        )
    try:
        return await reader.readexactly(size)
    except asyncio.IncompleteReadError as exc:
        raise _not_http(
            url, exc.partial, f"{len(exc.partial)} of the {size} bytes it announced"
        ) from None


async def _read_to_close(reader: asyncio.StreamReader) -> bytes:
    body = b""
    while len(body) <= VERSION_MAX_BYTES:
        chunk = await reader.read(VERSION_MAX_BYTES + 1 - len(body))
        if not chunk:
            break
        body += chunk
    return body


async def _read_chunked(reader: asyncio.StreamReader, url: str) -> bytes:
    body = b""
    while len(body) <= VERSION_MAX_BYTES:
        try:
            size_line = await reader.readuntil(b"\r\n")
            size = int(size_line.split(b";")[0].strip(), 16)
            if size == 0:
                return body
            take = min(size, VERSION_MAX_BYTES + 1 - len(body))
            body += await reader.readexactly(take)
            if take < size:
                break  # over the limit: the rest is never read
            if await reader.readexactly(2) != b"\r\n":
                raise ValueError("a chunk does not end with CRLF")
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, ValueError):
            raise _not_http(url, body, "a broken chunked body") from None
    return body


def _not_http(url: str, answer: bytes, what: str = "") -> UnsupportedRobot:
    detail = what or "something that is not HTTP"
    quoted = f" ('{_shown(answer)}')" if answer else ""
    return UnsupportedRobot(f"{url} answered {detail}{quoted}: nothing was sent")


def shown(text: str) -> str:
    """The robot's text as a message quotes it: controls escaped, cut to SHOWN_CHARS."""
    escaped = escape_control(text)
    return escaped if len(escaped) <= SHOWN_CHARS else escaped[:SHOWN_CHARS] + "..."


def _shown(raw: bytes) -> str:
    return shown(raw.decode("utf-8", errors="replace"))


def _reason(exc: OSError) -> str:
    if isinstance(exc, ConnectionRefusedError):
        return "connection refused: nothing listens on that port"
    if isinstance(exc, socket.gaierror):
        return "the name does not resolve"
    if isinstance(exc, ConnectionResetError):
        return "the connection was reset"
    return escape_control(exc.strerror or str(exc))
