"""The manager's token exchange when it fails: one line naming the manager, never the secret.

A real HTTP server on 127.0.0.1 plays the manager (tests/unit/manager_server.py).
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Iterator

import pytest
from manager_server import (
    CONTROL_TOKEN,
    CREDENTIAL,
    Answer,
    FakeManager,
    closed_port,
    grant_answer,
    json_answer,
    running_manager,
)

from asimov_cli.access.manager import (
    ManagerAuthError,
    ManagerError,
    ManagerUnreachable,
    request_token,
)
from asimov_cli.session.errors import AuthError, LinkError

TOO_OLD = "manager too old or not a manager"


@pytest.fixture
def fake() -> Iterator[FakeManager]:
    with running_manager() as server:
        yield server


async def failure(fake: FakeManager, answer: Answer) -> ManagerError:
    """The error `request_token` raises when the manager answers `answer`."""
    fake.answer(answer)
    with pytest.raises(ManagerError) as caught:
        await request_token(fake.url, CREDENTIAL, "lab", timeout_s=0.5)
    message = str(caught.value)
    assert "\n" not in message and message.count(fake.url) == 1
    return caught.value


async def test_a_redirect_is_never_followed(fake: FakeManager) -> None:
    with running_manager() as elsewhere:
        fake.answer(Answer(status=302, headers={"Location": elsewhere.url + "/api/livekit/token"}))
        with pytest.raises(ManagerError) as caught:
            await request_token(fake.url, CREDENTIAL, "lab")
        assert elsewhere.requests == []
    assert not isinstance(caught.value, AuthError)
    assert str(caught.value).startswith(f"the manager at {fake.url} answered 302 (a redirect to ")
    assert "redirects are not followed" in str(caught.value)


@pytest.mark.parametrize("status", [301, 307, 308])
async def test_no_redirect_code_is_followed(fake: FakeManager, status: int) -> None:
    error = await failure(fake, Answer(status=status, headers={"Location": "/elsewhere"}))
    assert f"answered {status}" in str(error)
    assert len(fake.requests) == 1


@pytest.mark.parametrize("status", [401, 403])
async def test_a_refused_credential_is_an_auth_error_with_the_managers_reason(
    fake: FakeManager, status: int
) -> None:
    error = await failure(fake, json_answer({"error": "credential revoked"}, status=status))

    assert isinstance(error, ManagerAuthError) and isinstance(error, AuthError)
    assert str(error) == (
        f"the manager at {fake.url} refused the credential ({status}: credential revoked)"
    )
    assert error.exit_code == 1


@pytest.mark.parametrize(
    ("answer", "said"),
    [
        (json_answer({"detail": "minting failed"}, status=500), "500: minting failed"),
        (json_answer({"error": "busy", "detail": "later"}, status=503), "503: busy"),
        (
            Answer(status=500, body=b"Internal Server Error", headers={}),
            "500: Internal Server Error",
        ),
        (json_answer({"other": 1}, status=502), '502: {"other": 1}'),
        (Answer(status=500, body=b"", headers={}), "500: Internal Server Error"),
    ],
)
async def test_an_http_error_shows_its_code_and_what_the_manager_said(
    fake: FakeManager, answer: Answer, said: str
) -> None:
    error = await failure(fake, answer)

    assert str(error) == f"the manager at {fake.url} answered {said}"
    assert isinstance(error, LinkError) and not isinstance(error, AuthError)


async def test_an_error_body_has_its_control_characters_escaped(fake: FakeManager) -> None:
    body = "bad \x1b]52;c;aGk=\x07 news\r\n\u202eevil"
    error = await failure(fake, Answer(status=500, body=body.encode(), headers={}))

    message = str(error)
    assert "\x1b" not in message and "\x07" not in message and "\u202e" not in message
    assert "bad \\x1b]52;c;aGk=\\x07 news" in message
    assert "\\u202eevil" in message


async def test_a_long_error_body_is_cut_short(fake: FakeManager) -> None:
    error = await failure(fake, Answer(status=500, body=b"x" * 5000, headers={}))

    assert "x" * 200 + "..." in str(error)
    assert "x" * 201 not in str(error)


@pytest.mark.parametrize(
    ("answer", "said"),
    [
        (Answer(body=b"<html>login</html>", headers={"Content-Type": "text/html"}), "not JSON"),
        (Answer(body=b"\xff\xfe{}"), "not JSON"),
        (Answer(body=b""), "an empty body"),
        (json_answer([{"url": "ws://x"}]), "JSON a list, not an object"),
        (json_answer("token"), "JSON a string, not an object"),
        (Answer(body=b"[" * 100_000), "more than 64 KiB"),
        (json_answer({"pad": "x" * (64 * 1024)}), "more than 64 KiB"),
    ],
)
async def test_an_answer_that_is_no_json_object_is_refused(
    fake: FakeManager, answer: Answer, said: str
) -> None:
    error = await failure(fake, answer)

    assert said in str(error)
    assert str(error).endswith(TOO_OLD)


async def test_an_answer_of_exactly_64_kib_is_read(fake: FakeManager) -> None:
    answer = grant_answer(pad="")
    size = len(json.dumps(answer).encode())
    answer["pad"] = "x" * (64 * 1024 - size)
    fake.answer(json_answer(answer))
    assert len(json.dumps(answer).encode()) == 64 * 1024

    assert (await request_token(fake.url, CREDENTIAL, "lab")).token == CONTROL_TOKEN


@pytest.mark.parametrize(
    ("fields", "named"),
    [
        ({"url": None}, "url"),
        ({"room": None}, "room"),
        ({"token": None}, "token"),
        ({"token": ""}, "token"),
        ({"room": 7}, "room"),
        ({"url": None, "token": None}, "url, token"),
    ],
)
async def test_an_answer_missing_a_field_names_it(
    fake: FakeManager, fields: dict[str, object], named: str
) -> None:
    error = await failure(fake, json_answer(grant_answer(**fields)))

    assert (
        str(error) == f"the manager at {fake.url} answered without a non-empty {named}: {TOO_OLD}"
    )


async def test_a_livekit_url_that_is_not_a_url_is_refused(fake: FakeManager) -> None:
    error = await failure(fake, json_answer(grant_answer(url="robot-sfu")))
    assert "answered a LiveKit URL that is not ws:// or wss:// (robot-sfu)" in str(error)


@pytest.mark.parametrize(("role", "shown"), [("admin", "'admin'"), (1, "'1'"), ("", "''")])
async def test_an_unknown_role_is_refused(fake: FakeManager, role: object, shown: str) -> None:
    error = await failure(fake, json_answer(grant_answer(role=role)))

    assert str(error) == (
        f"the manager at {fake.url} answered an unknown role {shown} (expected control or observe)"
    )


async def test_a_closed_port_is_unreachable_and_says_what_to_check() -> None:
    manager = f"http://127.0.0.1:{closed_port()}"

    with pytest.raises(ManagerUnreachable) as caught:
        await request_token(manager, CREDENTIAL, "lab")

    assert str(caught.value).startswith(
        f"cannot reach the manager at {manager} (connection refused)"
    )
    for hint in ("the address", "manager is running", "robot's network"):
        assert hint in str(caught.value)


async def test_a_manager_that_never_answers_is_unreachable_after_the_timeout(
    fake: FakeManager,
) -> None:
    fake.answer(Answer(hang=True))

    with pytest.raises(ManagerUnreachable, match=r"\(no answer within 0\.5 s\)"):
        await request_token(fake.url, CREDENTIAL, "lab", timeout_s=0.5)
    assert len(fake.requests) == 1


# Every way the exchange can end, each with a server that repeats the credential back.
ECHOING = [
    json_answer(grant_answer()),
    json_answer({"error": f"bad credential {CREDENTIAL}"}, status=401),
    json_answer({"detail": f"Bearer {CREDENTIAL}"}, status=500),
    Answer(status=500, body=f"Authorization: Bearer {CREDENTIAL}".encode(), headers={}),
    Answer(status=302, headers={"Location": f"http://x/?c={CREDENTIAL}"}),
    Answer(body=f"<p>{CREDENTIAL}</p>".encode(), headers={"Content-Type": CREDENTIAL}),
    json_answer(grant_answer(role=CREDENTIAL)),
    json_answer(grant_answer(url=CREDENTIAL)),
    Answer(hang=True),
]


@pytest.mark.parametrize("answer", ECHOING)
async def test_the_credential_and_token_are_in_no_message_and_no_log(
    fake: FakeManager, answer: Answer, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.DEBUG)
    fake.answer(answer)
    shown: list[str] = []
    try:
        await request_token(fake.url, CREDENTIAL, "lab", timeout_s=0.5)
    except ManagerError as exc:
        shown.append(str(exc))
        shown.append(repr(exc))

    assert fake.requests[0].headers["authorization"] == f"Bearer {CREDENTIAL}"  # it was sent
    shown += [record.getMessage() for record in caplog.records]
    assert any("asking the manager" in line for line in shown)
    for line in shown:
        assert CREDENTIAL not in line
        assert CONTROL_TOKEN not in line


async def test_an_unreachable_manager_logs_no_credential(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.DEBUG)
    with pytest.raises(ManagerUnreachable) as caught:
        await request_token(f"127.0.0.1:{closed_port()}", CREDENTIAL, "lab")

    lines = [str(caught.value), *(record.getMessage() for record in caplog.records)]
    assert not [line for line in lines if re.search(re.escape(CREDENTIAL), line)]
