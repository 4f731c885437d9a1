"""The manager's token exchange: what is sent, URLs, the loopback rewrite, roles, labels.

A real HTTP server on 127.0.0.1 plays the manager (tests/unit/manager_server.py); its
failures and what the user reads about them are in test_manager_errors.py.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections.abc import Iterator
from itertools import count

import pytest
from manager_server import (
    CONTROL_TOKEN,
    CREDENTIAL,
    FakeManager,
    grant_answer,
    json_answer,
    jwt,
    running_manager,
)

from asimov_cli.access import manager as manager_module
from asimov_cli.access.manager import (
    MAX_LABEL_CHARS,
    ManagerError,
    Role,
    TokenSource,
    check_credential,
    check_label,
    default_label,
    manager_base_url,
    request_token,
    rewrite_loopback,
)
from asimov_cli.session.errors import UsageError


@pytest.fixture
def fake() -> Iterator[FakeManager]:
    with running_manager() as server:
        yield server


async def test_the_request_carries_the_credential_and_the_label_as_the_manager_expects(
    fake: FakeManager,
) -> None:
    grant = await request_token(fake.url, CREDENTIAL, "lab-1")

    [sent] = fake.requests
    assert (sent.method, sent.path) == ("POST", "/api/livekit/token")
    assert sent.headers["authorization"] == f"Bearer {CREDENTIAL}"
    assert sent.headers["content-type"] == "application/json"
    assert sent.headers["accept"] == "application/json"
    assert sent.json() == {"label": "lab-1"}
    assert (grant.url, grant.room, grant.token) == (
        "ws://10.0.0.9:7880",
        "robot-menlo-0001",
        CONTROL_TOKEN,
    )
    assert (grant.identity, grant.role, grant.manager) == ("sdk-c1-lab", Role.CONTROL, fake.url)


async def test_a_bare_host_and_port_reach_the_manager_over_http(fake: FakeManager) -> None:
    bare = fake.url.removeprefix("http://")

    grant = await request_token(bare + "/", CREDENTIAL, "lab")

    assert grant.manager == fake.url
    assert len(fake.requests) == 1


async def test_a_proxy_in_the_environment_never_sees_the_credential(
    fake: FakeManager, monkeypatch: pytest.MonkeyPatch
) -> None:
    with running_manager() as proxy:
        for name in ("http_proxy", "HTTP_PROXY", "all_proxy", "ALL_PROXY"):
            monkeypatch.setenv(name, proxy.url)
        monkeypatch.delenv("no_proxy", raising=False)
        monkeypatch.delenv("NO_PROXY", raising=False)

        await request_token(fake.url, CREDENTIAL, "lab")

        assert proxy.requests == []
    assert len(fake.requests) == 1


@pytest.mark.parametrize(
    ("typed", "base"),
    [
        ("192.168.1.5", "http://192.168.1.5"),
        ("robot.local:8080", "http://robot.local:8080"),
        ("  Robot.Local:8080/  ", "http://robot.local:8080"),
        ("HTTPS://robot.local", "https://robot.local"),
        ("http://10.0.0.5:8080/manager/", "http://10.0.0.5:8080/manager"),
        ("::1", "http://[::1]"),
        ("[fe80::1]:8080", "http://[fe80::1]:8080"),
    ],
)
def test_manager_base_url_adds_http_to_a_bare_host(typed: str, base: str) -> None:
    assert manager_base_url(typed) == base


@pytest.mark.parametrize(
    ("typed", "said"),
    [
        ("", "empty"),
        ("   ", "empty"),
        ("ftp://robot.local", "must be http:// or https://"),
        ("ws://robot.local:7880", "must be http:// or https://"),
        ("http://", "names no host"),
        ("http://robot.local:99999", "bad port"),
        ("http://admin:hunter2@robot.local", "without a user name"),
        ("http://robot.local/?x=1", "without a user name, a query or a fragment"),
    ],
)
def test_a_manager_url_that_is_not_http_is_a_usage_error(typed: str, said: str) -> None:
    with pytest.raises(UsageError, match=re.escape(said)) as caught:
        manager_base_url(typed)
    assert caught.value.exit_code == 2
    assert "hunter2" not in str(caught.value)


async def test_a_non_http_manager_sends_nothing(fake: FakeManager) -> None:
    with pytest.raises(UsageError):
        await request_token(fake.url.replace("http://", "ftp://"), CREDENTIAL, "lab")
    assert fake.requests == []


@pytest.mark.parametrize(
    ("sfu", "manager", "reachable"),
    [
        ("ws://localhost:7880", "http://192.168.22.32", "ws://192.168.22.32:7880"),
        ("ws://127.0.0.1:7880", "http://192.168.22.32:8080", "ws://192.168.22.32:7880"),
        ("ws://0.0.0.0:7880", "http://robot.local", "ws://robot.local:7880"),
        ("ws://[::1]:7880", "http://robot.local", "ws://robot.local:7880"),
        ("wss://LOCALHOST/rtc/v1?x=1", "https://robot.local", "wss://robot.local/rtc/v1?x=1"),
        ("ws://localhost:7880", "http://[fe80::1]:8080", "ws://[fe80::1]:7880"),
        ("ws://localhost:7880", "http://127.0.0.1:8080", "ws://127.0.0.1:7880"),
    ],
)
def test_a_loopback_sfu_url_gets_the_managers_host(sfu: str, manager: str, reachable: str) -> None:
    assert rewrite_loopback(sfu, manager) == reachable


@pytest.mark.parametrize(
    "sfu", ["ws://10.0.0.9:7880", "wss://sfu.example.com/rtc", "ws://[fe80::2]"]
)
def test_a_sfu_url_elsewhere_is_kept(sfu: str) -> None:
    assert rewrite_loopback(sfu, "http://192.168.22.32") == sfu


async def test_the_grant_carries_the_rewritten_url(fake: FakeManager) -> None:
    fake.answer(json_answer(grant_answer(url="wss://[::1]:7880/rtc")))

    grant = await request_token(fake.url, CREDENTIAL, "lab")

    assert grant.url == "wss://127.0.0.1:7880/rtc"


async def test_the_role_the_manager_answers_wins_over_the_tokens_grants(fake: FakeManager) -> None:
    fake.answer(json_answer(grant_answer(role="observe", token=CONTROL_TOKEN)))

    assert (await request_token(fake.url, CREDENTIAL, "lab")).role is Role.OBSERVE


@pytest.mark.parametrize(
    ("video", "role"),
    [
        ({"roomJoin": True, "canPublishData": False}, Role.OBSERVE),
        ({"roomJoin": True, "canPublishData": True}, Role.CONTROL),
        ({"roomJoin": True}, Role.CONTROL),  # LiveKit reads an absent grant as allowed
    ],
)
async def test_without_a_role_the_tokens_grants_say_it(
    fake: FakeManager, video: dict[str, bool], role: Role
) -> None:
    fake.answer(json_answer(grant_answer(role=None, identity=None, token=jwt(video))))

    grant = await request_token(fake.url, CREDENTIAL, "lab")

    assert (grant.role, grant.identity) == (role, None)


async def test_without_a_role_a_token_that_is_not_a_jwt_is_refused(fake: FakeManager) -> None:
    fake.answer(json_answer(grant_answer(role=None, token="opaque")))

    with pytest.raises(ManagerError, match="answered no role and the LiveKit token is not a JWT"):
        await request_token(fake.url, CREDENTIAL, "lab")


def test_the_default_label_is_the_host_and_six_hex_and_stays_for_the_process() -> None:
    label = default_label()

    assert re.fullmatch(r"[a-z0-9._-]{1,16}-[0-9a-f]{6}", label)
    assert check_label(label) == label
    assert default_label() == label


def test_another_process_gets_another_default_label() -> None:
    probe = "from asimov_cli.access.manager import default_label; print(default_label())"
    labels = {
        subprocess.run(
            [sys.executable, "-c", probe], capture_output=True, text=True, check=True
        ).stdout.strip()
        for _ in range(2)
    }
    assert len(labels) == 2


@pytest.mark.parametrize(
    ("hostname", "host_part"),
    [
        ("My Laptop_ü!.corp.example", "my-laptop_"),
        ("a-very-long-hostname-indeed", "a-very-long-host"),
        ("¡¡¡", "host"),
    ],
)
def test_a_hostname_becomes_a_valid_label(
    monkeypatch: pytest.MonkeyPatch, hostname: str, host_part: str
) -> None:
    monkeypatch.setattr(manager_module.socket, "gethostname", lambda: hostname)
    manager_module._label_of_process.cache_clear()
    try:
        label = default_label()
    finally:
        manager_module._label_of_process.cache_clear()

    assert re.fullmatch(re.escape(host_part) + r"-[0-9a-f]{6}", label)
    assert check_label(label) == label


@pytest.mark.parametrize("label", ["a", "lab-1", "A.b_c-D", "x" * MAX_LABEL_CHARS])
def test_a_good_label_is_kept(label: str) -> None:
    assert check_label(label) == label


@pytest.mark.parametrize(
    "label", ["", "x" * (MAX_LABEL_CHARS + 1), "two words", "ünï", "a/b", "lab\n", "lab\x1b"]
)
async def test_a_bad_label_is_a_usage_error_naming_the_rule(fake: FakeManager, label: str) -> None:
    with pytest.raises(UsageError, match=r"1 to 48 characters from A-Z a-z 0-9 \. _ -") as caught:
        await request_token(fake.url, CREDENTIAL, label)
    assert caught.value.exit_code == 2
    assert "\x1b" not in str(caught.value) and "\n" not in str(caught.value)
    assert fake.requests == []


@pytest.mark.parametrize("credential", ["", "   ", "ab cd", "ab\tcd", "abc\n", "ab\x00c", "äbc"])
async def test_a_bad_credential_is_a_usage_error_that_never_quotes_it(
    fake: FakeManager, credential: str
) -> None:
    with pytest.raises(UsageError) as caught:
        await request_token(fake.url, credential, "lab")
    assert caught.value.exit_code == 2
    assert "credential" in str(caught.value)
    assert not (credential.strip() and credential.strip() in str(caught.value))
    assert fake.requests == []


def test_a_printable_credential_is_kept() -> None:
    assert check_credential("abc.DEF-123_~+/=") == "abc.DEF-123_~+/="


async def test_a_token_source_mints_a_fresh_token_for_every_join_with_one_label(
    fake: FakeManager,
) -> None:
    serial = count(1)
    fake.reply = lambda _: json_answer(grant_answer(token=jwt({"n": next(serial)})))
    source = TokenSource(fake.url, CREDENTIAL, "lab-7")

    grants = [await source() for _ in range(3)]

    assert len({grant.token for grant in grants}) == 3
    assert source.minted == 3
    assert [sent.json() for sent in fake.requests] == [{"label": "lab-7"}] * 3


async def test_a_token_source_counts_only_the_tokens_it_got(fake: FakeManager) -> None:
    fake.answer(json_answer({"error": "no"}, status=500))
    source = TokenSource(fake.url, CREDENTIAL, "lab")

    with pytest.raises(ManagerError):
        await source()
    assert source.minted == 0


@pytest.mark.parametrize(
    ("manager", "credential", "label"),
    [("ftp://x", CREDENTIAL, "lab"), ("x", "", "lab"), ("x", CREDENTIAL, "bad label")],
)
def test_a_token_source_checks_its_inputs_when_made(
    manager: str, credential: str, label: str
) -> None:
    with pytest.raises(UsageError):
        TokenSource(manager, credential, label)


async def test_reprs_show_neither_the_credential_nor_the_token(fake: FakeManager) -> None:
    source = TokenSource(fake.url, CREDENTIAL, "lab")
    grant = await source()

    for shown in (repr(source), repr(grant), str(grant)):
        assert CREDENTIAL not in shown
        assert CONTROL_TOKEN not in shown
    assert "robot-menlo-0001" in repr(grant)


def test_the_manager_module_loads_no_livekit_and_no_ui_library() -> None:
    probe = (
        "import json, sys; import asimov_cli.access.manager; "
        "print(json.dumps(sorted({name.partition('.')[0] for name in sys.modules})))"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    )
    loaded = set(json.loads(result.stdout))
    assert loaded & {"livekit", "typer", "rich", "textual", "click"} == set()
