"""The simulated robot's manager: real HTTP requests on 127.0.0.1 to `SimManager`.

Tokens come from a fake mint that names what it was asked for, so each answer
shows the identity, room and role the manager chose. The raw-socket client
shows exactly what crossed the wire; urllib (what the vendor SDK uses) shows a
stock client reads it.
"""

from __future__ import annotations

import asyncio
import json
import urllib.error
import urllib.request
from collections.abc import AsyncIterator
from dataclasses import dataclass, field

import pytest

from asimov_cli.sim.manager import (
    MAX_BODY,
    Credential,
    Role,
    SimManager,
    default_listen_host,
    identity_for,
    loopback_url,
    parse_listen,
)

CONTROL = "control-secret-Zq9"
OBSERVE = "observe-secret-Xw4"
ROOM = "robot-sim-1"
SFU = "ws://10.77.0.1:7880"


@dataclass
class FakeMint:
    """Records every mint; the token names the call (so a test can see it came back)."""

    calls: list[tuple[str, str, Role]] = field(default_factory=list)

    def __call__(self, identity: str, room: str, *, role: Role) -> str:
        self.calls.append((identity, room, role))
        return f"token-{len(self.calls)}"


@dataclass
class Served:
    manager: SimManager
    port: int
    mint: FakeMint
    log: list[str]


@pytest.fixture
async def served() -> AsyncIterator[Served]:
    mint, log = FakeMint(), []
    manager = SimManager(
        sfu_url=SFU,
        room=ROOM,
        credentials=(
            Credential(CONTROL, "ctl1", "control"),
            Credential(OBSERVE, "obs1", "observe"),
        ),
        mint=mint,
        log=log.append,
    )
    async with manager:
        host, port = await manager.start("127.0.0.1", 0)
        assert host == "127.0.0.1" and port > 0
        yield Served(manager, port, mint, log)


@dataclass(frozen=True)
class Reply:
    status: int
    headers: dict[str, str]
    body: bytes

    def json(self) -> object:
        return json.loads(self.body)


async def exchange(port: int, raw: bytes) -> Reply:
    """Send `raw` as is, read to EOF: the server closes every connection after its answer."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(raw)
    await writer.drain()
    data = await reader.read()
    writer.close()
    await writer.wait_closed()
    head, _, body = data.partition(b"\r\n\r\n")
    status_line, *lines = head.decode("latin-1").split("\r\n")
    version, status, _ = status_line.split(" ", 2)
    assert version == "HTTP/1.1"
    headers = {}
    for line in lines:
        name, _, value = line.partition(":")
        headers[name.lower()] = value.strip()
    assert int(headers["content-length"]) == len(body)
    return Reply(int(status), headers, body)


def request(
    method: str = "POST",
    path: str = "/api/livekit/token",
    body: bytes | None = b"{}",
    credential: str | None = CONTROL,
    headers: tuple[str, ...] = (),
) -> bytes:
    lines = [f"{method} {path} HTTP/1.1", "Host: robot"]
    if credential is not None:
        lines.append(f"Authorization: Bearer {credential}")
    if body is not None:
        lines += ["Content-Type: application/json", f"Content-Length: {len(body)}"]
    lines += list(headers)
    return ("\r\n".join(lines) + "\r\n\r\n").encode() + (body or b"")


async def post(port: int, body: object, credential: str | None = CONTROL) -> Reply:
    return await exchange(port, request(body=json.dumps(body).encode(), credential=credential))


# ------------------------------------------------------------------ minting
async def test_a_control_credential_gets_url_room_token_identity_and_role(served: Served) -> None:
    reply = await post(served.port, {"label": "lab-pc-1a2b3c"})
    assert reply.status == 200
    assert reply.headers["content-type"] == "application/json"
    assert reply.headers["connection"] == "close"
    assert reply.json() == {
        "url": "ws://localhost:7880",  # loopback, as a real manager answers
        "room": ROOM,
        "token": "token-1",
        "identity": "sdk-ctl1-lab-pc-1a2b3c",
        "role": "control",
    }
    assert served.mint.calls == [("sdk-ctl1-lab-pc-1a2b3c", ROOM, "control")]
    assert served.log == ["manager: minted a control token for sdk-ctl1-lab-pc-1a2b3c"]


async def test_an_observe_credential_gets_an_observe_token(served: Served) -> None:
    reply = await post(served.port, {"label": "watcher"}, credential=OBSERVE)
    assert reply.status == 200
    answer = reply.json()
    assert isinstance(answer, dict)
    assert (answer["identity"], answer["role"]) == ("sdk-obs1-watcher", "observe")
    assert served.mint.calls == [("sdk-obs1-watcher", ROOM, "observe")]
    assert served.log == ["manager: minted a observe token for sdk-obs1-watcher"]


async def test_without_a_label_the_manager_makes_one_per_mint(served: Served) -> None:
    first, second = [(await post(served.port, {})).json() for _ in range(2)]
    assert isinstance(first, dict) and isinstance(second, dict)
    assert first["identity"].startswith("sdk-ctl1-sim-")
    assert first["identity"] != second["identity"]  # two sessions never evict each other
    assert [line.startswith("manager: minted a control token") for line in served.log] == [
        True,
        True,
    ]


async def test_the_identity_is_cut_to_64_characters(served: Served) -> None:
    reply = await post(served.port, {"label": "x" * 200})
    answer = reply.json()
    assert isinstance(answer, dict)
    assert answer["identity"] == "sdk-ctl1-" + "x" * 55
    assert len(answer["identity"]) == 64


async def test_a_label_is_sanitized_as_the_manager_does(served: Served) -> None:
    answer = (await post(served.port, {"label": " My Laptop!\x1b[2J "})).json()
    assert isinstance(answer, dict)
    assert answer["identity"] == "sdk-ctl1-my-laptop-2j"


async def test_a_rejoin_mints_a_fresh_token_for_the_same_label(served: Served) -> None:
    tokens = [(await post(served.port, {"label": "a"})).json() for _ in range(2)]
    assert [t["token"] for t in tokens if isinstance(t, dict)] == ["token-1", "token-2"]
    assert {t["identity"] for t in tokens if isinstance(t, dict)} == {"sdk-ctl1-a"}


async def test_urllib_reads_the_answer_and_the_refusal(served: Served) -> None:
    """A stock client, as the vendor SDK's: a 200 it parses, and a 401 whose JSON it reads."""

    def call(credential: str) -> tuple[int, object]:
        url = f"http://127.0.0.1:{served.port}/api/livekit/token"
        req = urllib.request.Request(
            url,
            data=b'{"label": "sdk"}',
            method="POST",
            headers={"Authorization": f"Bearer {credential}", "Content-Type": "application/json"},
        )
        try:
            with urllib.request.urlopen(req, timeout=5) as response:
                return response.status, json.loads(response.read())
        except urllib.error.HTTPError as error:
            return error.code, json.loads(error.read())

    ok = await asyncio.to_thread(call, CONTROL)
    refused = await asyncio.to_thread(call, "nope")
    assert ok[0] == 200 and isinstance(ok[1], dict) and ok[1]["identity"] == "sdk-ctl1-sdk"
    assert refused == (401, {"error": "invalid credential"})


# ------------------------------------------------------------------ refusals
@pytest.mark.parametrize(
    "credential",
    [None, "", "wrong", CONTROL + "x", CONTROL[:-1]],
    ids=["none", "empty", "unknown", "longer", "shorter"],
)
async def test_a_missing_or_unknown_credential_is_401(
    served: Served, credential: str | None
) -> None:
    reply = await post(served.port, {"label": "x"}, credential=credential)
    assert (reply.status, reply.json()) == (401, {"error": "invalid credential"})
    assert served.mint.calls == []


async def test_another_scheme_is_401(served: Served) -> None:
    raw = request(credential=None, headers=(f"Authorization: Basic {CONTROL}",))
    reply = await exchange(served.port, raw)
    assert (reply.status, reply.json()) == (401, {"error": "invalid credential"})


@pytest.mark.parametrize(
    ("body", "error"),
    [
        (b"[]", "the body must be a JSON object"),
        (b'"label"', "the body must be a JSON object"),
        (b"{label: 1}", "the body must be a JSON object"),
        (b"", "the body must be a JSON object"),
        (b"\xff\xfe", "the body must be a JSON object"),
        (b'{"label": 5}', "label must be a string"),
        (b'{"label": null}', "label must be a string"),
        (b'{"label": ["a"]}', "label must be a string"),
    ],
)
async def test_a_bad_body_is_400(served: Served, body: bytes, error: str) -> None:
    reply = await exchange(served.port, request(body=body))
    assert (reply.status, reply.json()) == (400, {"error": error})
    assert served.mint.calls == []


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("POST", "/"),
        ("POST", "/api/livekit/token/"),
        ("POST", "/api/livekit"),
        ("GET", "/api/version"),
        ("POST", "/API/livekit/token"),
    ],
)
async def test_other_paths_are_404_never_a_redirect(served: Served, method: str, path: str) -> None:
    reply = await exchange(served.port, request(method=method, path=path))
    assert (reply.status, reply.json()) == (404, {"error": "not found"})
    assert "location" not in reply.headers


@pytest.mark.parametrize("method", ["GET", "PUT", "DELETE", "PATCH", "OPTIONS"])
async def test_other_methods_are_405(served: Served, method: str) -> None:
    reply = await exchange(served.port, request(method=method))
    assert reply.status == 405 and reply.headers["allow"] == "POST"
    assert served.mint.calls == []


async def test_a_body_over_64_kib_is_413(served: Served) -> None:
    body = json.dumps({"label": "x" * MAX_BODY}).encode()
    reply = await exchange(served.port, request(body=body))
    assert reply.status == 413
    assert served.mint.calls == []


async def test_a_body_of_64_kib_is_read(served: Served) -> None:
    label = "y" * (MAX_BODY - len('{"label":""}'))
    body = json.dumps({"label": label}, separators=(",", ":")).encode()
    assert len(body) == MAX_BODY
    assert (await exchange(served.port, request(body=body))).status == 200


@pytest.mark.parametrize(
    ("raw", "error"),
    [
        (b"POST /api/livekit/token\r\n\r\n", "malformed request line"),
        (b"POST /api/livekit/token HTTP/2.0\r\n\r\n", "unsupported protocol version"),
        (b"POST http://x/api/livekit/token HTTP/1.1\r\n\r\n", "the request target must be a path"),
        (
            b"POST /api/livekit/token HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n",
            "Transfer-Encoding is not supported",
        ),
        (
            b"POST /api/livekit/token HTTP/1.1\r\nContent-Length: -1\r\n\r\n",
            "Content-Length is not a number",
        ),
        (
            b"POST /api/livekit/token HTTP/1.1\r\nContent-Length: 2\r\nContent-Length: 2\r\n\r\n{}",
            "header Content-Length given twice",
        ),
        (b"POST /api/livekit/token HTTP/1.1\r\n folded\r\n\r\n", "malformed header line"),
        (b"POST /api/livekit/token HTTP/1.1\r\nX: " + b"a" * 9000 + b"\r\n\r\n", "over 8192"),
        (b"POST /api/livekit/token HTTP/1.1\r\nContent-Length: 5\r\n\r\n{}", "shorter than"),
    ],
)
async def test_a_malformed_request_is_400(served: Served, raw: bytes, error: str) -> None:
    reader, writer = await asyncio.open_connection("127.0.0.1", served.port)
    writer.write(raw)
    writer.write_eof()  # a client that stops short: the server must not wait for more
    data = await reader.read()
    writer.close()
    await writer.wait_closed()
    assert data.startswith(b"HTTP/1.1 400 Bad Request\r\n")
    assert error in json.loads(data.partition(b"\r\n\r\n")[2])["error"]
    assert served.mint.calls == []


async def test_expect_100_continue_gets_the_interim_answer(served: Served) -> None:
    raw = request(body=b'{"label":"c"}', headers=("Expect: 100-continue",))
    reader, writer = await asyncio.open_connection("127.0.0.1", served.port)
    head, _, body = raw.partition(b"\r\n\r\n")
    writer.write(head + b"\r\n\r\n")
    assert await reader.readuntil(b"\r\n\r\n") == b"HTTP/1.1 100 Continue\r\n\r\n"
    writer.write(body)
    data = await reader.read()
    writer.close()
    await writer.wait_closed()
    assert data.startswith(b"HTTP/1.1 200 OK\r\n")


async def test_neither_credential_nor_token_is_ever_logged(served: Served) -> None:
    await post(served.port, {"label": "a"})
    await post(served.port, {"label": "b"}, credential=OBSERVE)
    await post(served.port, {}, credential="guess-" + CONTROL)
    await exchange(served.port, request(body=b"[]"))
    await exchange(served.port, request(method="GET", path=f"/?c={CONTROL}"))
    assert len(served.log) == 5
    text = "\n".join(served.log)
    assert CONTROL not in text and OBSERVE not in text and "token-" not in text
    assert [line for line in served.log if "minted" in line] == [
        "manager: minted a control token for sdk-ctl1-a",
        "manager: minted a observe token for sdk-obs1-b",
    ]


async def test_a_failing_mint_is_500_and_names_no_secret() -> None:
    def broken(identity: str, room: str, *, role: Role) -> str:
        raise RuntimeError(f"bad secret {CONTROL}")

    log: list[str] = []
    manager = SimManager(
        sfu_url=SFU, room=ROOM, credentials=(Credential(CONTROL, "ctl1", "control"),),
        mint=broken, log=log.append,
    )  # fmt: skip
    async with manager:
        _, port = await manager.start("127.0.0.1", 0)
        reply = await post(port, {})
    assert (reply.status, reply.json()) == (500, {"error": "could not mint a token"})
    assert log == ["manager: could not mint a token: RuntimeError"]


# ------------------------------------------------------------------ lifecycle
async def test_close_ends_open_connections_and_stops_listening() -> None:
    manager = SimManager(
        sfu_url=SFU, room=ROOM, credentials=(), mint=FakeMint(), log=lambda line: None
    )
    _, port = await manager.start("127.0.0.1", 0)
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(b"POST /api/livekit/token HTTP/1.1\r\n")  # and then nothing more
    await writer.drain()
    await manager.close()
    try:
        left = await reader.read()
    except ConnectionResetError:
        left = b""
    assert left == b""  # the half-sent request was dropped, not answered
    writer.close()
    with pytest.raises(OSError):
        await asyncio.open_connection("127.0.0.1", port)


# ------------------------------------------------------------------ pure rules
@pytest.mark.parametrize(
    ("sfu", "loopback"),
    [
        ("ws://10.77.0.1:7880", "ws://localhost:7880"),
        ("wss://lk.example.com", "wss://localhost"),
        ("wss://lk.example.com:443/rtc", "wss://localhost:443/rtc"),
        ("ws://[fd00::1]:7880", "ws://localhost:7880"),
        ("ws://localhost:7880", "ws://localhost:7880"),
    ],
)
def test_the_url_is_the_sfus_on_localhost(sfu: str, loopback: str) -> None:
    assert loopback_url(sfu) == loopback


def test_identity_for_fits_64_characters() -> None:
    assert identity_for("ctl1", "lab") == "sdk-ctl1-lab"
    assert len(identity_for("ctl1", "z" * 64)) == 64


@pytest.mark.parametrize(
    ("value", "parsed"),
    [
        ("8080", ("10.0.0.9", 8080)),
        ("0", ("10.0.0.9", 0)),
        ("127.0.0.1:9000", ("127.0.0.1", 9000)),
        ("localhost:9000", ("127.0.0.1", 9000)),
        ("0.0.0.0:80", ("0.0.0.0", 80)),
        ("[::1]:9000", ("::1", 9000)),
    ],
)
def test_listen_addresses(value: str, parsed: tuple[str, int]) -> None:
    assert parse_listen(value, "10.0.0.9") == parsed


@pytest.mark.parametrize(
    "value", ["", "x", "70000", "-1", "robot.local:80", ":80", "1.2.3.4:", "[::1]", "::1:80"]
)
def test_bad_listen_addresses(value: str) -> None:
    with pytest.raises(ValueError, match="wants"):
        parse_listen(value, "127.0.0.1")


@pytest.mark.parametrize(
    ("sfu", "host"),
    [
        ("ws://10.77.0.1:7880", "10.77.0.1"),
        ("ws://[fd00::1]:7880", "fd00::1"),
        ("ws://localhost:7880", "127.0.0.1"),
        ("wss://lk.example.com", "127.0.0.1"),
    ],
)
def test_the_manager_listens_on_the_sfus_ip_else_loopback(sfu: str, host: str) -> None:
    assert default_listen_host(sfu) == host
