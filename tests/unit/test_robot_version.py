"""The UDP lane's version gate against a real HTTP endpoint on 127.0.0.1.

Every refusal is one line that names the URL, quotes what the robot answered
(escaped, cut short) and ends with "nothing was sent"; exit 3 either way.
"""

from __future__ import annotations

import json
import socket

import pytest
from udp_edge import HOST, chunked_answer, document, http_answer, version_server

from asimov_cli.session.errors import LinkError, NotReached, RobotUnreachable, UnsupportedRobot
from asimov_cli.transports.robot_version import (
    RobotVersion,
    check_supported,
    fetch_robot_version,
    is_supported,
    parse_os_version,
)
from asimov_cli.wire.udp_lane import VERSION_MAX_BYTES


def url(port: int) -> str:
    return f"http://{HOST}:{port}/api/version"


def assert_one_line(message: str, port: int) -> None:
    assert "\n" not in message and "\r" not in message
    assert url(port) in message
    assert message.endswith("nothing was sent")


# ------------------------------------------------------------------ a good answer
async def test_a_supported_answer_is_read_and_the_request_is_a_plain_get() -> None:
    async with version_server() as server:
        version = await fetch_robot_version(HOST, server.port, timeout=5.0)
    assert version == RobotVersion("asimov_1", "0.2.3", document().decode())
    check_supported(version, allow_unsupported=False)
    [request] = server.requests
    lines = request.decode().split("\r\n")
    assert lines[0] == "GET /api/version HTTP/1.1"
    assert f"Host: {HOST}:{server.port}" in lines


async def test_the_address_is_where_it_connects_and_host_what_it_names() -> None:
    async with version_server() as server:
        version = await fetch_robot_version("robot.lan", server.port, address=HOST)
    assert version.model == "asimov_1"
    assert f"Host: robot.lan:{server.port}".encode() in server.requests[0]


@pytest.mark.parametrize(
    "answer",
    [
        http_answer(document(), length=False),
        chunked_answer(document(extra="x" * 2500)),
        # Exactly the limit is allowed.
        http_answer(document().ljust(VERSION_MAX_BYTES)),
    ],
    ids=["to the close", "chunked", "4096 bytes"],
)
async def test_every_way_of_ending_a_body_is_read(answer: bytes) -> None:
    async with version_server(answer) as server:
        version = await fetch_robot_version(HOST, server.port)
    assert (version.model, version.os_version) == ("asimov_1", "0.2.3")


# ------------------------------------------------------------------ unreadable
OVERSIZE = document(extra="x" * VERSION_MAX_BYTES)[: VERSION_MAX_BYTES + 1]


@pytest.mark.parametrize(
    ("answer", "said"),
    [
        (http_answer(b"<html>hello</html>"), "answered something that is not JSON ('<html>"),
        (http_answer(b""), "answered an empty body"),
        (http_answer(b"\xff\xfe{}"), "answered something that is not JSON"),
        (http_answer(b'["asimov_1", "0.2.3"]'), "answered JSON that is not an object"),
        (
            http_answer(
                b'{"robot_model": "asimov_1", "robot_os_version": "0.2.3", "robot_model": "other"}'
            ),
            "answered a JSON object with the key 'robot_model' twice",
        ),
        (http_answer(OVERSIZE), "answered 4097 bytes, more than the 4096"),
        (http_answer(OVERSIZE, length=False), "answered more than 4096 bytes"),
        (chunked_answer(OVERSIZE), "answered more than 4096 bytes"),
        (http_answer(document(model=None)), "answered robot_model missing"),  # type: ignore[arg-type]
        (http_answer(document(model="")), "answered robot_model '', not a model name"),
        (http_answer(document(model=" asimov_1")), "robot_model ' asimov_1', not"),
        (http_answer(document(model=5)), "robot_model 5, not a model name"),  # type: ignore[arg-type]
        (http_answer(document(os_version="0.2")), "robot_os_version '0.2', not a MAJOR"),
        (http_answer(json.dumps({"robot_model": "asimov_1"}).encode()), "robot_os_version missing"),
        (b"SSH-2.0-OpenSSH_9.6\r\n\r\n", "answered something that is not HTTP ('SSH-2.0"),
        (http_answer(document(), headers="Content-Length: 3\r\n"), "two content-length headers"),
    ],
    ids=[
        "html",
        "empty",
        "not utf-8",
        "array",
        "duplicate key",
        "4097 bytes announced",
        "4097 bytes to the close",
        "4097 bytes chunked",
        "no model",
        "empty model",
        "model with a blank",
        "model a number",
        "version 0.2",
        "no version",
        "not http",
        "two lengths",
    ],
)
async def test_an_unreadable_answer_is_refused_in_one_line(answer: bytes, said: str) -> None:
    async with version_server(answer) as server:
        with pytest.raises(UnsupportedRobot) as caught:
            await fetch_robot_version(HOST, server.port)
    message = str(caught.value)
    assert said in message
    assert_one_line(message, server.port)
    assert caught.value.exit_code == 3
    assert isinstance(caught.value, NotReached)
    assert len(message) < 400  # what the robot said is cut short


async def test_control_characters_in_the_answer_are_escaped() -> None:
    async with version_server(http_answer(b"\x1b[2J\x1b]52;c;aGk=\x07 not json\n")) as server:
        with pytest.raises(UnsupportedRobot) as caught:
            await fetch_robot_version(HOST, server.port)
    message = str(caught.value)
    assert "\x1b" not in message and "\x07" not in message
    assert "\\x1b[2J\\x1b]52;c;aGk=\\x07 not json\\x0a" in message


async def test_a_model_with_control_characters_is_refused_escaped() -> None:
    async with version_server(http_answer(document(model="asimov_1\u202e\x9b31m"))) as server:
        version = await fetch_robot_version(HOST, server.port)
    with pytest.raises(UnsupportedRobot) as caught:
        check_supported(version, allow_unsupported=False)
    assert "robot_model 'asimov_1\\u202e\\x9b31m'" in str(caught.value)


# ------------------------------------------------------------------ unreachable
async def test_an_http_error_is_unreachable_and_names_the_status() -> None:
    async with version_server(http_answer(b"gone", "404 Not Found")) as server:
        with pytest.raises(RobotUnreachable) as caught:
            await fetch_robot_version(HOST, server.port)
    assert "answered HTTP 404 Not Found" in str(caught.value)
    assert_one_line(str(caught.value), server.port)
    assert caught.value.exit_code == 3
    assert isinstance(caught.value, LinkError)


async def test_a_redirect_is_not_followed() -> None:
    answer = http_answer(b"", "301 Moved", headers="Location: http://10.9.9.9/api/version\r\n")
    async with version_server(answer) as server:
        with pytest.raises(RobotUnreachable, match="answered HTTP 301 Moved"):
            await fetch_robot_version(HOST, server.port)
    assert len(server.requests) == 1


async def test_a_trickling_answer_runs_out_of_time() -> None:
    async with version_server(http_answer(document()), trickle=True) as server:
        with pytest.raises(RobotUnreachable) as caught:
            await fetch_robot_version(HOST, server.port, timeout=0.3)
    assert f"{url(server.port)} did not answer within 0.3 s" in str(caught.value)
    assert_one_line(str(caught.value), server.port)


async def test_a_closed_port_is_unreachable() -> None:
    # Bound but not listening: a connection to it is refused, and nothing else can take it.
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as closed:
        closed.bind((HOST, 0))
        port = closed.getsockname()[1]
        with pytest.raises(RobotUnreachable) as caught:
            await fetch_robot_version(HOST, port)
    assert "connection refused" in str(caught.value)
    assert_one_line(str(caught.value), port)


async def test_a_server_that_closes_without_answering_is_unreachable() -> None:
    async with version_server(b"") as server:
        with pytest.raises(RobotUnreachable, match="closed the connection without answering"):
            await fetch_robot_version(HOST, server.port)


# ------------------------------------------------------------------ the policy
@pytest.mark.parametrize(
    "text",
    ["0.2.3", "0.2.10", "10.20.30", "0.2.4rc1", "0.2.4-rc.1", "0.2.3.dev4", "0.2.4a1",
     "0.2.3.dev.202501011200.abc1234", "0.2.3.dev.202501011200.abc1234.dirty.202501011300"],
)  # fmt: skip
def test_version_strings_that_parse(text: str) -> None:
    assert parse_os_version(text) is not None


@pytest.mark.parametrize(
    "text",
    ["0.2", "v0.2.3", "0.2.3 ", " 0.2.3", "00.2.3", "0.02.3", "0.2.3.4", "0.2.x", "",
     "0.2.3foo", "0.2.3-", "０.2.3", "0.2.3\n", "0.2.3rc1" + ".1" * 40],
)  # fmt: skip
def test_version_strings_that_do_not(text: str) -> None:
    assert parse_os_version(text) is None


@pytest.mark.parametrize(
    ("model", "os_version", "supported"),
    [
        ("asimov_1", "0.2.3", True),
        ("asimov_1", "0.2.10", True),
        ("asimov_1", "0.2.4rc1", True),  # a pre-release of 0.2.4 comes after 0.2.3
        ("asimov_1", "0.2.4.dev.202501011200.abc1234", True),
        ("asimov_1", "0.2.3rc1", False),  # ...but one of 0.2.3 comes before it
        ("asimov_1", "0.2.3.dev.202501011200.abc1234", False),
        ("asimov_1", "0.2.2", False),
        ("asimov_1", "0.3.0", False),
        ("asimov_1", "1.2.3", False),
        ("asimov_2", "0.2.3", False),
        ("Asimov_1", "0.2.3", False),
    ],
)
def test_the_supported_robots(model: str, os_version: str, supported: bool) -> None:
    version = RobotVersion(model, os_version, "{}")
    assert is_supported(version) is supported
    if supported:
        check_supported(version, allow_unsupported=False)
        return
    with pytest.raises(UnsupportedRobot) as caught:
        check_supported(version, allow_unsupported=False)
    message = str(caught.value)
    assert f"robot_model '{model}' on Robot OS '{os_version}'" in message
    assert "0.2.3 or later on the 0.2 line" in message
    assert "--allow-unsupported-robot waives" in message
    assert message.endswith("nothing was sent") and "\n" not in message
    assert caught.value.exit_code == 3
    check_supported(version, allow_unsupported=True)  # the waiver covers this check only
