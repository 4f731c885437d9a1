"""`asimov robots` over the saved robots (list, add, use, remove): what is printed, what is written.

Each test has a MENLO_HOME of its own (0700). The live check is the lead's
(asimov_cli.commands.robot_check); here it is replaced by a coroutine that
answers or fails, or left as it is (it says live checks are not there yet).
"""

from __future__ import annotations

import json
import os
import stat
import tomllib
from pathlib import Path

import pytest
from cli_helpers import Run

from asimov_cli.access.store import SavedRobot
from asimov_cli.commands import robot_check
from asimov_cli.session.errors import LinkError

SECRET = "s3cr3t-credential"
VENDOR = f"""\
default = "lab"

[robots.bench]
mode = "udp"
udp_host = "10.0.0.9"

[robots.lab]
mode = "hybrid"
udp_host = "192.168.22.32"
manager_url = "http://192.168.22.32"
credential = "{SECRET}"
room = "robot-menlo-0001"
colour = "blue"

[robots.lab.limits]
vx = 0.3
vy = 0.4
vyaw = 0.8
"""


@pytest.fixture(autouse=True)
def home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A MENLO_HOME of the test's own; returns the store's path (not created)."""
    menlo = tmp_path / "menlo"
    menlo.mkdir(mode=0o700, exist_ok=True)
    monkeypatch.setenv("MENLO_HOME", str(menlo))
    return menlo / "robots.toml"


@pytest.fixture
def saved(home: Path) -> Path:
    home.write_text(VENDOR)
    home.chmod(0o600)
    return home


@pytest.fixture
def checks(monkeypatch: pytest.MonkeyPatch) -> list[SavedRobot]:
    """A live check that answers; returns the robots it was asked to reach."""
    asked: list[SavedRobot] = []

    async def reached(robot: SavedRobot, *, timeout_s: float = 8.0) -> str:
        asked.append(robot)
        return "robot-menlo-0001 through the manager at http://192.168.22.32"

    monkeypatch.setattr(robot_check, "check_saved_robot", reached)
    return asked


def data(path: Path) -> dict[str, object]:
    return tomllib.loads(path.read_text())


# ---------------------------------------------------------------- listing
def test_an_empty_store_says_how_to_add_one(run: Run, home: Path) -> None:
    human = run("robots")
    as_json = run("robots", "--json")
    assert (human.exit_code, as_json.exit_code) == (0, 0)
    assert human.stdout == (
        f"no saved robots in {home}: add one with `asimov setup` or `asimov robots add NAME`\n"
    )
    assert as_json.stdout == "[]\n"
    assert not home.exists()


def test_the_table_marks_the_default_and_never_shows_the_credential(run: Run, saved: Path) -> None:
    result = run("robots")
    assert result.exit_code == 0, result.stderr
    rows = [line.split() for line in result.stdout.splitlines()]
    assert rows == [
        ["NAME", "MODE", "ADDRESS", "MANAGER", "ROOM"],
        ["bench", "udp", "10.0.0.9", "-", "-"],
        ["*", "lab", "hybrid", "192.168.22.32", "http://192.168.22.32", "robot-menlo-0001"],
    ]
    assert SECRET not in result.stdout + result.stderr


def test_json_is_one_list_with_credential_saved_never_the_credential(run: Run, saved: Path) -> None:
    result = run("robots", "--json")
    assert result.exit_code == 0 and result.stderr == ""
    assert SECRET not in result.stdout
    assert json.loads(result.stdout) == [
        {
            "name": "bench",
            "default": False,
            "mode": "udp",
            "udp_host": "10.0.0.9",
            "manager_url": None,
            "room": None,
            "credential_saved": False,
            "limits": None,
        },
        {
            "name": "lab",
            "default": True,
            "mode": "hybrid",
            "udp_host": "192.168.22.32",
            "manager_url": "http://192.168.22.32",
            "room": "robot-menlo-0001",
            "credential_saved": True,
            "limits": {"vx": 0.3, "vy": 0.4, "vyaw": 0.8},
        },
    ]


def test_text_from_the_file_is_escaped_in_the_table_and_exact_in_json(
    run: Run, saved: Path
) -> None:
    saved.write_text(VENDOR.replace("robot-menlo-0001", "robot\\u001b[2J\\u0007"))
    human = run("robots")
    assert "robot\\x1b[2J\\x07" in human.stdout and "\x1b" not in human.stdout
    (_, lab) = json.loads(run("robots", "--json").stdout)
    assert lab["room"] == "robot\x1b[2J\x07"


def test_a_store_other_users_can_read_is_refused(run: Run, saved: Path) -> None:
    saved.chmod(0o644)
    for args in (("robots",), ("robots", "use", "bench"), ("robots", "add", "x", "--udp", "h")):
        result = run(*args, "--no-check") if args[1:2] == ("add",) else run(*args)
        assert result.exit_code == 2
        assert result.stderr == (
            f"asimov: error: {saved} holds credentials but other users can read or write it "
            f"(mode 644); run: chmod 600 {saved}\n"
        )
    assert saved.read_text() == VENDOR


def test_a_store_that_is_not_toml_names_its_line(run: Run, saved: Path) -> None:
    saved.write_text("default = \n")
    result = run("robots")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"asimov: error: {saved} is not valid TOML: ")
    assert "line 1" in result.stderr and len(result.stderr.splitlines()) == 1


# ---------------------------------------------------------------- add
def test_add_a_udp_robot_writes_the_vendors_format(run: Run, home: Path) -> None:
    result = run("robots", "add", "bench", "--udp", "10.0.0.9", "--no-check")
    assert result.exit_code == 0, result.stderr
    assert result.stdout == f"saved bench (default) in {home}\n"
    body = [line for line in home.read_text().splitlines() if not line.startswith("#")]
    assert body == [
        "",
        'default = "bench"',
        "",
        "[robots.bench]",
        'mode = "udp"',
        'udp_host = "10.0.0.9"',
    ]
    assert stat.S_IMODE(home.stat().st_mode) == 0o600
    assert os.listdir(home.parent) == ["robots.toml"]


def test_add_hybrid_takes_the_manager_from_the_address_and_saves_limits(
    run: Run, home: Path
) -> None:
    args = ("--mode", "hybrid", "--udp", "192.168.22.40", "--credential", SECRET)
    result = run("robots", "add", "two", *args, "--limits", "0.2,0.2,0.5", "--no-check")
    assert result.exit_code == 0, result.stderr
    assert SECRET not in result.stdout + result.stderr
    assert data(home)["robots"] == {
        "two": {
            "mode": "hybrid",
            "udp_host": "192.168.22.40",
            "manager_url": "http://192.168.22.40",
            "credential": SECRET,
            "limits": {"vx": 0.2, "vy": 0.2, "vyaw": 0.5},
        }
    }


def test_a_bare_manager_host_gets_http_and_the_mode_follows_the_flags(run: Run, home: Path) -> None:
    result = run("robots", "add", "cloud", "--manager", "m.example:8080/", "--credential", "c",
                 "--no-check")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert data(home)["robots"] == {
        "cloud": {"mode": "livekit", "manager_url": "http://m.example:8080", "credential": "c"}
    }


def test_adding_over_a_saved_robot_keeps_what_was_not_given(run: Run, saved: Path) -> None:
    result = run("robots", "add", "lab", "--credential", "new-one", "--no-check")
    assert result.exit_code == 0, result.stderr
    assert result.stdout == f"saved lab (default) in {saved}\n"
    after = data(saved)
    before = tomllib.loads(VENDOR)
    before["robots"]["lab"]["credential"] = "new-one"  # type: ignore[index]
    assert after == before  # the unknown key, the room, the limits and bench stay


def test_default_makes_the_added_robot_the_default(run: Run, saved: Path) -> None:
    result = run("robots", "add", "new", "--udp", "h", "--default", "--no-check")
    assert result.exit_code == 0 and result.stdout == f"saved new (default) in {saved}\n"
    assert data(saved)["default"] == "new"
    assert list(data(saved)["robots"]) == ["bench", "lab", "new"]  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("bad name", "--udp", "h"), "bad robot name 'bad name': use 1 to 64 letters, digits"),
        (("x" * 65, "--udp", "h"), "bad robot name"),
        (("a", "--mode", "wifi", "--udp", "h"), "Invalid value for '--mode'"),
        (("a", "--manager", "ftp://m", "--credential", "c"),
         "--manager must be an http:// or https:// URL with a host, got 'ftp://m'"),
        (("a", "--manager", "http://m", "--credential", " "), "--credential is empty"),
        (("a", "--udp", "h", "--limits", "1,2"), "--limits must be three numbers VX,VY,VYAW"),
        (("a", "--udp", "h", "--limits", "0.3,0.3,9"),
         "--limits: vyaw must be above 0 and at most 2 rad/s, got 9"),
        (("a", "--mode", "hybrid", "--manager", "http://m", "--credential", "c"),
         "mode hybrid needs --udp HOST; nothing was saved"),
        (("a", "--mode", "livekit", "--udp", "h"),
         "mode livekit needs --manager URL, --credential C; nothing was saved"),
        (("a", "--mode", "hybrid", "--udp", "h", "--no-input"),
         "mode hybrid needs --credential C; nothing was saved"),
        (("a", "--mode", "hybrid", "--udp", "h"),  # no terminal to ask on
         "mode hybrid needs --credential C; nothing was saved"),
        (("a",), "a needs --udp HOST (udp, hybrid) or --manager URL with --credential (livekit)"),
    ],
)  # fmt: skip
def test_bad_input_is_exit_2_and_nothing_saved(
    run: Run, home: Path, checks: list[SavedRobot], args: tuple[str, ...], message: str
) -> None:
    result = run("robots", "add", *args)
    assert result.exit_code == 2
    assert message in result.stderr and len(result.stderr.splitlines()) == 1
    assert not home.exists() and checks == []


def test_a_robot_that_answers_the_check_is_saved(
    run: Run, home: Path, checks: list[SavedRobot]
) -> None:
    result = run("robots", "add", "lab", "--udp", "192.168.22.32", "--credential", SECRET)
    assert result.exit_code == 0, result.stderr
    assert result.stderr == (
        "reached robot-menlo-0001 through the manager at http://192.168.22.32\n"
    )
    assert [(r.name, r.mode, r.manager_url, r.credential) for r in checks] == [
        ("lab", "hybrid", "http://192.168.22.32", SECRET)
    ]
    assert data(home)["robots"]["lab"]["credential"] == SECRET  # type: ignore[index]


def test_a_failed_check_saves_nothing_and_exits_with_its_code(
    run: Run, saved: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    async def unreachable(robot: SavedRobot, *, timeout_s: float = 8.0) -> str:
        raise LinkError(f"cannot reach the manager at {robot.manager_url}")

    monkeypatch.setattr(robot_check, "check_saved_robot", unreachable)
    result = run("robots", "add", "lab", "--credential", "new-one")
    assert result.exit_code == 1
    assert result.stderr == (
        "asimov: error: cannot reach the manager at http://192.168.22.32; nothing was saved\n"
    )
    assert saved.read_text() == VENDOR


def test_a_udp_robot_is_checked_on_its_lan_and_not_saved_when_nothing_answers(
    run: Run, home: Path
) -> None:
    # Nothing answers /api/version on this loopback address (a closed port, or not the edge).
    result = run("robots", "add", "bench", "--udp", "127.0.0.3")
    assert result.exit_code == 3
    assert result.stderr.startswith("asimov: error: ")
    assert "http://127.0.0.3:3000/api/version" in result.stderr
    assert result.stderr.endswith("; nothing was saved\n")
    assert result.stderr.count("\n") == 1
    assert not home.exists()


# ---------------------------------------------------------------- use, remove
def test_use_sets_the_default(run: Run, saved: Path) -> None:
    result = run("robots", "use", "bench")
    assert result.exit_code == 0 and result.stdout == "default robot: bench\n"
    expected = tomllib.loads(VENDOR) | {"default": "bench"}
    assert data(saved) == expected


def test_remove_forgets_a_robot_and_the_default_it_was(run: Run, saved: Path) -> None:
    result = run("robots", "remove", "lab")
    assert result.exit_code == 0
    assert result.stdout == "removed lab; there is no default robot now\n"
    assert data(saved) == {"robots": {"bench": {"mode": "udp", "udp_host": "10.0.0.9"}}}
    assert run("robots", "remove", "bench").stdout == "removed bench\n"
    assert data(saved) == {}


@pytest.mark.parametrize("verb", ["use", "remove"])
def test_an_unknown_name_lists_the_saved_ones(run: Run, saved: Path, verb: str) -> None:
    result = run("robots", verb, "nope")
    assert result.exit_code == 2
    assert result.stderr == "asimov: error: no saved robot named 'nope'; saved: bench, lab\n"
    assert saved.read_text() == VENDOR


def test_use_on_an_empty_store_says_how_to_add_one(run: Run, home: Path) -> None:
    result = run("robots", "use", "lab")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: no saved robot named 'lab'; none are saved: add one with "
        "`asimov robots add NAME` or `asimov setup`\n"
    )
    assert not home.exists()


def test_a_saved_robots_limits_are_the_soft_limits_of_walk(run: Run, home: Path) -> None:
    import socket

    with socket.socket() as probe:  # a port nothing listens on, on this machine's loopback
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    home.write_text(
        f'[robots.lab]\nmode = "livekit"\nmanager_url = "http://127.0.0.1:{port}"\n'
        f'credential = "{SECRET}"\n\n[robots.lab.limits]\nvx = 0.2\nvy = 0.2\nvyaw = 0.4\n'
    )
    home.chmod(0o600)
    refused = run("walk", "--vx", "0.3")
    assert refused.exit_code == 2
    assert "--vx 0.3 m/s is above the soft limit 0.2 m/s" in refused.stderr
    # A flag still overrides the saved limit: the walk then goes on to the manager.
    allowed = run("walk", "--vx", "0.3", "--max-vx", "0.3", "--duration", "1")
    assert allowed.exit_code == 1
    assert f"cannot reach the manager at http://127.0.0.1:{port}" in allowed.stderr
    assert SECRET not in allowed.stderr
