"""The simulated edge's `GET /api/version`: a real server on 127.0.0.1, asked with raw sockets.

Raw requests, so what crosses the wire is exactly what the test says: the
answer's bytes (status, Content-Length, `Connection: close`, the JSON body),
and the refusals of another path, another method and a malformed head.
"""

from __future__ import annotations

import asyncio
import json
import urllib.request

import pytest

from asimov_cli.sim import sdk_robot
from asimov_cli.sim.version_http import VersionEndpoint, serve_version
from asimov_cli.wire.udp_lane import VERSION_MAX_BYTES

LOCAL = "127.0.0.1"


async def ask(port: int, request: bytes) -> tuple[int, dict[str, str], bytes]:
    """Send `request` as is; the answer's status, headers (lowercased) and body, read to EOF."""
    reader, writer = await asyncio.open_connection(LOCAL, port)
    writer.write(request)
    await writer.drain()
    async with asyncio.timeout(5):
        raw = await reader.read()
    writer.close()
    await writer.wait_closed()
    head, _, body = raw.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    headers = dict(line.split(": ", 1) for line in lines[1:])
    return int(lines[0].split(" ")[1]), {k.lower(): v for k, v in headers.items()}, body


async def test_it_answers_the_model_and_os_version_it_was_given() -> None:
    async with serve_version(LOCAL, 0, "asimov_1", "0.2.9") as endpoint:
        port = endpoint.address[1]
        status, headers, body = await ask(port, b"GET /api/version HTTP/1.1\r\nHost: x\r\n\r\n")
    assert status == 200
    assert json.loads(body) == {"robot_model": "asimov_1", "robot_os_version": "0.2.9"}
    assert headers["content-length"] == str(len(body))
    assert headers["connection"] == "close"
    assert headers["content-type"] == "application/json"
    assert len(body) <= VERSION_MAX_BYTES
    assert endpoint.asked == 1


async def test_a_plain_http_client_reads_it() -> None:
    async with serve_version(LOCAL, 0, "asimov_2", "0.1.0") as endpoint:
        url = f"http://{LOCAL}:{endpoint.address[1]}/api/version"
        answer = await asyncio.to_thread(lambda: urllib.request.urlopen(url, timeout=5).read())
    assert json.loads(answer) == {"robot_model": "asimov_2", "robot_os_version": "0.1.0"}


@pytest.mark.parametrize(
    ("request_bytes", "status"),
    [
        (b"GET /api/versions HTTP/1.1\r\n\r\n", 404),
        (b"GET / HTTP/1.1\r\n\r\n", 404),
        (b"POST /api/version HTTP/1.1\r\nContent-Length: 2\r\n\r\n{}", 405),
        (b"DELETE /api/version HTTP/1.1\r\n\r\n", 405),
        (b"GET /api/version SPDY/3\r\n\r\n", 400),
        (b"nonsense\r\n\r\n", 400),
        (b"GET /api/version HTTP/1.1\r\nX: " + b"a" * 9000 + b"\r\n\r\n", 400),
    ],
)
async def test_other_requests_are_refused(request_bytes: bytes, status: int) -> None:
    async with serve_version(LOCAL, 0, "asimov_1", "0.2.3") as endpoint:
        got, headers, body = await ask(endpoint.address[1], request_bytes)
        assert endpoint.asked == 0
    assert got == status
    assert headers["connection"] == "close"
    assert "error" in json.loads(body)
    if status == 405:
        assert headers["allow"] == "GET, HEAD"


async def test_a_client_that_never_finishes_its_request_is_dropped() -> None:
    endpoint = VersionEndpoint("asimov_1", "0.2.3")
    endpoint.timeout_s = 0.2  # the deadline, shortened for the test
    await endpoint.start(LOCAL, 0)
    try:
        reader, writer = await asyncio.open_connection(LOCAL, endpoint.address[1])
        writer.write(b"GET /api/version HTTP/1.1\r\n")  # and nothing more
        async with asyncio.timeout(5):
            assert await reader.read() == b""  # the server hung up, answering nothing
        writer.close()
    finally:
        await endpoint.close()


async def test_a_busy_port_raises_before_anything_is_served() -> None:
    async with serve_version(LOCAL, 0, "asimov_1", "0.2.3") as first:
        with pytest.raises(OSError):
            async with serve_version(LOCAL, first.address[1], "asimov_1", "0.2.3"):
                pass


def test_the_default_answer_is_the_rpcs() -> None:
    assert (sdk_robot.ROBOT_MODEL, sdk_robot.ROBOT_OS_VERSION) == ("asimov_1", "0.2.3")
