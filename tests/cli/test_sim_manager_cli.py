"""`asimov sim --manager`: its refusals (exit 2, nothing started) and the tokens it mints.

No LiveKit server here: the refusals come before any connection, and the
manager's own tests serve it alone (`serve_manager`), with the real
`mint_token`, so the grants of each role are read back from the token.
"""

from __future__ import annotations

import asyncio
import base64
import json
import socket
import urllib.error
import urllib.request

import pytest
from cli_helpers import Run

from asimov_cli.commands.sim_manager import ManagerPlan, manager_plan, serve_manager
from asimov_cli.transports.livekit_token import read_claims

SFU = "ws://127.0.0.1:9"
MINTS = ("--url", SFU, "--room", "robot-sim", "--api-key", "devkey", "--api-secret", "secret")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((*MINTS, "--manager", "bogus"), "--manager wants [HOST:]PORT with a port 0-65535"),
        ((*MINTS, "--manager", "70000"), "--manager wants [HOST:]PORT with a port 0-65535"),
        ((*MINTS, "--manager", "robot.local:80"), "--manager wants an IP address"),
        ((*MINTS, "--manager", "::1:80"), "--manager wants an IPv6 HOST in brackets"),
        ((*MINTS, "--manager", ""), "--manager wants [HOST:]PORT"),
        (("--url", SFU, "--token", "a.b.c", "--manager", "8080"), "--manager mints tokens"),
        ((*MINTS, "--control-credential", "c"), "--control-credential is for the manager"),
        ((*MINTS, "--token-ttl", "5"), "--token-ttl is for the manager"),
        (
            (*MINTS, "--manager", "0", "--control-credential", "x", "--observe-credential", "x"),
            "the control and observe credentials must differ",
        ),
        (
            (*MINTS, "--manager", "0", "--control-credential", "has space"),
            "--control-credential (or ASIMOV_SIM_CONTROL_CREDENTIAL) must be printable",
        ),
    ],
)
def test_bad_manager_options_are_one_line_and_exit_2(
    run: Run, args: tuple[str, ...], message: str
) -> None:
    result = run("sim", *args)
    assert result.exit_code == 2
    assert result.stderr.startswith(f"asimov: error: {message}"), result.stderr
    assert len(result.stderr.splitlines()) == 1  # no start-up line: nothing was started
    assert result.stdout == ""


def test_a_token_ttl_under_a_second_is_refused(run: Run) -> None:
    result = run("sim", *MINTS, "--manager", "0", "--token-ttl", "0.5")
    assert result.exit_code == 2
    assert "--token-ttl" in result.stderr


def test_a_port_in_use_fails_before_the_robot_joins(run: Run) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = run("sim", *MINTS, "--manager", f"127.0.0.1:{port}")
    assert result.exit_code == 1
    assert result.stderr.startswith(f"asimov: error: --manager cannot listen on 127.0.0.1:{port}")
    assert len(result.stderr.splitlines()) == 1  # no LiveKit connection was tried


# ------------------------------------------------------------ serving, minting
def plan(**given: object) -> ManagerPlan:
    options: dict[str, object] = {
        "sfu_url": SFU, "api_key": "devkey", "api_secret": "s" * 32,
        "control": None, "observe": None, "token_ttl": None,
    }  # fmt: skip
    made = manager_plan("127.0.0.1:0", **(options | given))  # type: ignore[arg-type]
    assert made is not None
    return made


def mint_over_http(port: int, credential: str, label: str) -> dict[str, str]:
    req = urllib.request.Request(
        f"http://127.0.0.1:{port}/api/livekit/token",
        data=json.dumps({"label": label}).encode(),
        method="POST",
        headers={"Authorization": f"Bearer {credential}", "Content-Type": "application/json"},
    )
    with urllib.request.urlopen(req, timeout=5) as response:
        answer: dict[str, str] = json.loads(response.read())
        return answer


def jwt_claims(token: str) -> dict[str, object]:
    body = token.split(".")[1]
    claims: dict[str, object] = json.loads(base64.urlsafe_b64decode(body + "=" * (-len(body) % 4)))
    return claims


async def test_control_and_observe_tokens_have_their_grants_and_ttl(
    capsys: pytest.CaptureFixture[str],
) -> None:
    made = plan(token_ttl=30.0)
    async with serve_manager(made, sfu_url=SFU, room="robot-sim") as manager:
        port = manager.address[1]
        capsys.readouterr()
        control = await asyncio.to_thread(mint_over_http, port, made.control, "c")
        observe = await asyncio.to_thread(mint_over_http, port, made.observe, "o")
    assert manager.minted == 2
    assert control["url"] == "ws://localhost:9" and control["room"] == "robot-sim"
    drive, watch = read_claims(control["token"]), read_claims(observe["token"])
    assert (drive.identity, drive.room, drive.room_join) == ("sdk-ctl1-c", "robot-sim", True)
    assert drive.can_publish_data and drive.can_subscribe and drive.can_publish  # the speaker
    assert (watch.identity, watch.room) == ("sdk-obs1-o", "robot-sim")
    assert not watch.can_publish_data and watch.can_subscribe and not watch.can_publish
    for token in (control["token"], observe["token"]):
        claims = jwt_claims(token)
        assert isinstance(claims["exp"], int) and isinstance(claims["nbf"], int)
        assert claims["exp"] - claims["nbf"] == 30
        assert isinstance(claims["video"], dict)
    err = capsys.readouterr().err
    assert err.splitlines() == [
        "manager: minted a control token for sdk-ctl1-c",
        "manager: minted a observe token for sdk-obs1-o",
    ]
    assert control["token"] not in err and made.control not in err


async def test_generated_credentials_are_printed_once_at_start_and_work(
    capsys: pytest.CaptureFixture[str],
) -> None:
    made = plan()
    assert made.generated == ("control", "observe")
    assert len(made.control) >= 32 and made.control != made.observe
    async with serve_manager(made, sfu_url=SFU, room="robot-sim") as manager:
        lines = capsys.readouterr().err.splitlines()
        answer = await asyncio.to_thread(mint_over_http, manager.address[1], made.control, "x")
    assert answer["role"] == "control"
    assert lines[0].startswith("asimov sim: manager at http://127.0.0.1:")
    assert lines[1:] == [
        f"asimov sim: manager control credential: {made.control}",
        f"asimov sim: manager observe credential: {made.observe}",
    ]
    after = capsys.readouterr().err
    assert made.control not in after and made.observe not in after
    assert plan().control != made.control  # a new one every start


async def test_start_up_lines_say_where_and_show_only_made_up_credentials(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ASIMOV_SIM_OBSERVE_CREDENTIAL", "from-the-env")
    monkeypatch.setenv("ASIMOV_SIM_CONTROL_CREDENTIAL", "overridden-by-the-flag")
    made = plan(control="given-on-the-line")
    assert (made.control, made.observe, made.generated) == (
        "given-on-the-line", "from-the-env", ()
    )  # fmt: skip
    async with serve_manager(made, sfu_url=SFU, room="robot-sim"):
        (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("asimov sim: manager at http://127.0.0.1:")
    assert "for room robot-sim" in line and "answers url ws://localhost:9" in line
    assert "token TTL 21600 s" in line
    assert "given-on-the-line" not in line and "from-the-env" not in line


async def test_one_generated_credential_is_the_only_one_printed(
    capsys: pytest.CaptureFixture[str],
) -> None:
    made = plan(observe="watcher-credential")
    async with serve_manager(made, sfu_url=SFU, room="robot-sim"):
        lines = capsys.readouterr().err.splitlines()
    assert lines[1:] == [f"asimov sim: manager control credential: {made.control}"]
    assert "watcher-credential" not in "\n".join(lines)


async def test_an_unknown_credential_is_refused_over_http() -> None:
    async with serve_manager(plan(), sfu_url=SFU, room="robot-sim") as manager:
        with pytest.raises(urllib.error.HTTPError) as refused:
            await asyncio.to_thread(mint_over_http, manager.address[1], "guess", "x")
    assert refused.value.code == 401
    assert json.loads(refused.value.read()) == {"error": "invalid credential"}
