"""The saved-robots store: its format (as the maker's `menlo` writes and reads it), writing, rules.

The vendor-shaped text below is laid out as menlo-sdk 0.1.0's writer lays it
out (two comment lines, `default`, the robots sorted by name, the five string
keys when set, `[robots.NAME.limits]` with three floats); the checks on what we
write follow what its reader accepts: string values, a limits table of exactly
vx, vy and vyaw as numbers, a string default naming an entry.
"""

from __future__ import annotations

import datetime
import math
import os
import stat
import tomllib
from pathlib import Path

import pytest

from asimov_cli.access import store as store_module
from asimov_cli.access.rooms import entry_for_answer
from asimov_cli.access.store import (
    RobotLimits,
    RobotStore,
    SavedRobot,
    StoreWriteError,
    dump_store,
    load_store,
    normalize_manager_url,
    parse_limits,
    put_robot,
    remove_robot,
    save_store,
    select_robot,
    set_default,
    store_path,
)
from asimov_cli.session.errors import UsageError

VENDOR_TEXT = """\
# menlo-sdk: saved robots.
# keep it 0600.
default = "lab"

[robots.bench]
mode = "udp"
udp_host = "10.0.0.9"

[robots.lab]
mode = "hybrid"
udp_host = "192.168.22.32"
manager_url = "http://192.168.22.32"
credential = "cred-\\"quoted\\"-\\\\-é"
room = "robot-menlo-0001"

[robots.lab.limits]
vx = 0.3
vy = 0.4
vyaw = 0.8
"""

LAB = SavedRobot(
    "lab",
    mode="hybrid",
    udp_host="192.168.22.32",
    manager_url="http://192.168.22.32",
    credential='cred-"quoted"-\\-é',
    room="robot-menlo-0001",
    limits=RobotLimits(0.3, 0.4, 0.8),
)
BENCH = SavedRobot("bench", mode="udp", udp_host="10.0.0.9")


def write(path: Path, text: str, mode: int = 0o600) -> Path:
    path.write_text(text, encoding="utf-8")
    os.chmod(path, mode)
    return path


@pytest.fixture
def path(tmp_path: Path) -> Path:
    home = tmp_path / "menlo"
    home.mkdir(mode=0o700)
    return home / "robots.toml"


def refusal(path: Path) -> str:
    with pytest.raises(UsageError) as raised:
        load_store(path)
    (line,) = str(raised.value).splitlines()
    return line


# ---------------------------------------------------------------- the vendor's format
def test_a_store_menlo_wrote_reads_as_its_robots_in_file_order(path: Path) -> None:
    store = load_store(write(path, VENDOR_TEXT))
    assert store == RobotStore(default="lab", robots=(BENCH, LAB))
    assert store.warnings == ()


def test_what_we_write_back_is_the_same_data_and_looks_like_menlos(path: Path) -> None:
    text = dump_store(load_store(write(path, VENDOR_TEXT)))
    assert tomllib.loads(text) == tomllib.loads(VENDOR_TEXT)
    body = [line for line in text.splitlines() if line and not line.startswith("#")]
    expected = [line for line in VENDOR_TEXT.splitlines() if line and not line.startswith("#")]
    assert body == expected  # default first, [robots.NAME], [robots.NAME.limits], same lines


def test_what_we_write_is_what_the_vendors_reader_accepts() -> None:
    store = RobotStore(
        default="lab",
        robots=(
            BENCH,
            LAB,
            SavedRobot(
                "cloud", "livekit", None, "https://m.example", "c", None, RobotLimits(1, 1, 2)
            ),
        ),
    )
    data = tomllib.loads(dump_store(store))
    assert set(data) == {"default", "robots"} and data["default"] in data["robots"]
    for entry in data["robots"].values():
        plain = {key: value for key, value in entry.items() if key != "limits"}
        assert set(plain) <= {"mode", "udp_host", "manager_url", "credential", "room"}
        assert all(isinstance(value, str) and value for value in plain.values())
        assert plain["mode"] in ("udp", "hybrid", "livekit")
        if "limits" in entry:
            assert set(entry["limits"]) == {"vx", "vy", "vyaw"}
            assert all(type(value) is float for value in entry["limits"].values())
    assert data["robots"]["cloud"]["limits"] == {"vx": 1.0, "vy": 1.0, "vyaw": 2.0}


def test_unknown_keys_of_every_toml_type_survive_a_round_trip(path: Path) -> None:
    extra_keys = """\
nickname = "blue"
serial = 42
tags = ["a", 1, [true, 2.5], {k = "v"}]
seen = 2026-01-02T03:04:05.123456+01:00
day = 2026-01-02
at = 07:08:09
local = 2026-01-02T03:04:05
ratio = nan
far = -inf
"""
    tables = """
[robots.lab.notes]
text = "line\\nbreak\\ttab\\u0001\\u007f"

[[robots.lab.history]]
room = "robot-old"

[[robots.lab.history]]
room = "robot-older"
[robots.lab.history.where]
x = 1

[tool]
flag = false

[[plugins]]
name = "p"
"""
    room = 'room = "robot-menlo-0001"\n'
    text = VENDOR_TEXT.replace(room, room + extra_keys) + tables
    first = load_store(write(path, text))
    lab = first.get("lab")
    assert lab is not None and lab.limits == LAB.limits
    assert set(lab.extra) == {
        "nickname", "serial", "tags", "seen", "day", "at", "local", "ratio", "far", "notes",
        "history",
    }  # fmt: skip
    assert set(first.extra) == {"tool", "plugins"}
    save_store(first, path)
    again = load_store(path)
    assert again == _without_nan(first, again)
    raw = tomllib.loads(path.read_text())
    assert raw["robots"]["lab"]["seen"] == datetime.datetime(
        2026, 1, 2, 3, 4, 5, 123456, datetime.timezone(datetime.timedelta(hours=1))
    )
    assert raw["robots"]["lab"]["history"][1]["where"] == {"x": 1}
    assert raw["robots"]["lab"]["notes"]["text"] == "line\nbreak\ttab\x01\x7f"
    assert math.isnan(raw["robots"]["lab"]["ratio"])
    assert raw["plugins"] == [{"name": "p"}] and raw["tool"] == {"flag": False}


def _without_nan(first: RobotStore, again: RobotStore) -> RobotStore:
    """`first`, its nan replaced by `again`'s (nan is never equal to itself)."""
    lab, again_lab = first.get("lab"), again.get("lab")
    assert lab is not None and again_lab is not None and math.isnan(again_lab.extra["ratio"])  # type: ignore[arg-type]
    extra = {**lab.extra, "ratio": again_lab.extra["ratio"]}
    robots = tuple(
        SavedRobot(**{**r.__dict__, "extra": extra}) if r.name == "lab" else r for r in first.robots
    )
    return RobotStore(first.default, robots, first.extra)


def test_names_that_are_not_bare_keys_are_quoted(path: Path) -> None:
    store = RobotStore(default="lab.1", robots=(SavedRobot("lab.1", "udp", "h"),))
    text = dump_store(store)
    assert '[robots."lab.1"]' in text
    save_store(store, path)
    assert load_store(path) == store


def test_a_partial_limits_table_takes_the_makers_caps_for_the_rest(path: Path) -> None:
    write(path, '[robots.a]\nudp_host = "h"\n[robots.a.limits]\nvx = 0.2\n')
    assert load_store(path).robots[0].limits == RobotLimits(0.2, 0.4, 0.8)


def test_empty_values_are_no_values_and_a_mode_can_be_left_out(path: Path) -> None:
    write(path, '[robots.a]\nudp_host = " h "\nroom = ""\nmanager_url = "http://m"\n')
    (robot,) = load_store(path).robots
    assert (robot.udp_host, robot.room, robot.mode) == ("h", None, None)
    assert robot.effective_mode() == "udp"  # no credential: only udp fits
    both = SavedRobot("b", udp_host="h", manager_url="http://m", credential="c")
    assert both.effective_mode() is None  # every mode fits: menlo asks for --mode


def test_a_default_that_names_no_robot_is_ignored_with_a_warning(path: Path) -> None:
    store = load_store(write(path, 'default = "gone"\n[robots.a]\nudp_host = "h"\n'))
    assert store.default is None
    assert store.warnings == (f"{path}: default 'gone' names no saved robot; ignored",)
    assert select_robot(store, None).name == "a"


def test_a_missing_file_is_an_empty_store(path: Path) -> None:
    assert load_store(path) == RobotStore()


def test_store_path_is_menlo_home_else_dot_menlo() -> None:
    assert store_path({"MENLO_HOME": "/x/y"}) == Path("/x/y/robots.toml")
    assert store_path({"MENLO_HOME": " "}) == Path.home() / ".menlo" / "robots.toml"
    assert store_path({}) == Path.home() / ".menlo" / "robots.toml"


# ---------------------------------------------------------------- writing
def test_save_makes_a_0700_directory_and_a_0600_file_and_leaves_no_temporary(
    tmp_path: Path,
) -> None:
    path = tmp_path / "new" / "robots.toml"
    save_store(RobotStore(robots=(LAB,)), path)
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert os.listdir(path.parent) == ["robots.toml"]


def test_save_over_a_loose_file_leaves_it_0600(path: Path) -> None:
    write(path, VENDOR_TEXT.replace('credential = "cred-\\"quoted\\"-\\\\-é"\n', ""), 0o644)
    save_store(load_store(path), path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_a_failed_write_keeps_the_old_file_and_removes_its_temporary(
    path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    write(path, VENDOR_TEXT)

    def full_disk(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(store_module.os, "replace", full_disk)
    with pytest.raises(StoreWriteError, match=r"cannot write .*: No space left on device"):
        save_store(RobotStore(), path)
    assert path.read_text() == VENDOR_TEXT
    assert os.listdir(path.parent) == ["robots.toml"]


def test_text_toml_cannot_hold_fails_before_the_disk_is_touched(path: Path) -> None:
    bad = SavedRobot("a", "udp", "h\udcff")  # a surrogate: argv bytes that were not UTF-8
    with pytest.raises(TypeError):
        save_store(RobotStore(robots=(bad,)), path)
    assert not path.parent.exists() or os.listdir(path.parent) == []


# ---------------------------------------------------------------- refusals
def test_credentials_other_users_can_reach_are_refused(path: Path) -> None:
    for mode in (0o640, 0o604, 0o620):
        write(path, VENDOR_TEXT, mode)
        assert refusal(path) == (
            f"{path} holds credentials but other users can read or write it "
            f"(mode {mode:o}); run: chmod 600 {path}"
        )


def test_a_loose_store_without_credentials_is_a_warning(path: Path) -> None:
    store = load_store(write(path, '[robots.a]\nudp_host = "h"\n', 0o644))
    assert store.warnings == (
        f"{path} is open to other users (mode 644); consider chmod 600 {path}",
    )


def test_a_store_that_is_not_toml_names_the_file_and_the_line(path: Path) -> None:
    write(path, 'default = "lab"\n\n[robots.lab\n')
    line = refusal(path)
    assert line.startswith(f"{path} is not valid TOML: ") and "line 3" in line
    path.write_bytes(b'default = "\xff"\n')
    assert refusal(path) == f"{path} is not valid TOML: it is not UTF-8 text"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("default = 1\n", "'default' must be a robot's name (a string)"),
        ("robots = 1\n", "'robots' must be a table of [robots.NAME] tables"),
        ("[robots]\na = 1\n", "[robots.a] must be a table"),
        ('[robots.a]\nudp_host = 1\n', "[robots.a]: udp_host must be a string"),
        ('[robots.a]\nudp_host = "h"\nmode = "wifi"\n',
         "[robots.a]: mode 'wifi' is not one of udp, hybrid, livekit"),
        ('[robots.a]\nroom = "r"\n', "[robots.a] has neither udp_host nor manager_url"),
        ('[robots.a]\nudp_host = "h"\ncredential = " "\n', "[robots.a]: the credential is empty"),
        ('[robots.a]\nudp_host = "h"\nlimits = 1\n',
         "[robots.a].limits must be a table of vx, vy and vyaw"),
        ('[robots.a]\nudp_host = "h"\n[robots.a.limits]\nvz = 1\n',
         "[robots.a].limits: unknown key 'vz' (known: vx, vy, vyaw)"),
        ('[robots.a]\nudp_host = "h"\n[robots.a.limits]\nvx = "fast"\n',
         "[robots.a].limits: vx must be a number"),
        ('[robots.a]\nudp_host = "h"\n[robots.a.limits]\nvx = true\n',
         "[robots.a].limits: vx must be a number"),
        ('[robots.a]\nudp_host = "h"\n[robots.a.limits]\nvy = 0\n',
         "[robots.a].limits: vy must be above 0 and at most 1 m/s, got 0"),
        ('[robots.a]\nudp_host = "h"\n[robots.a.limits]\nvyaw = inf\n',
         "[robots.a].limits: vyaw must be above 0 and at most 2 rad/s, got inf"),
    ],
)  # fmt: skip
def test_a_shape_the_makers_reader_refuses_is_refused(path: Path, text: str, message: str) -> None:
    write(path, text)
    assert refusal(path) == f"{path}: {message}"


def test_unreadable_is_one_line(path: Path) -> None:
    path.mkdir()
    assert refusal(path) == f"cannot read {path}: Is a directory"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0.3,0.3", "--limits must be three numbers VX,VY,VYAW (m/s, m/s, rad/s), got '0.3,0.3'"),
        ("a,b,c", "--limits must be three numbers VX,VY,VYAW (m/s, m/s, rad/s), got 'a,b,c'"),
        ("0.3,0.3,nan", "--limits: vyaw must be above 0 and at most 2 rad/s, got nan"),
        ("-0.1,0.3,0.6", "--limits: vx must be above 0 and at most 2 m/s, got -0.1"),
        ("0.3,1.5,0.6", "--limits: vy must be above 0 and at most 1 m/s, got 1.5"),
    ],
)
def test_bad_limits_are_refused(text: str, message: str) -> None:
    with pytest.raises(UsageError) as raised:
        parse_limits(text)
    assert str(raised.value) == message


def test_limits_parse_with_spaces_up_to_the_wire_caps() -> None:
    assert parse_limits(" 0.3, 0.2 ,0.6") == RobotLimits(0.3, 0.2, 0.6)
    assert parse_limits("2,1,2", "MENLO_LIMITS") == RobotLimits(2.0, 1.0, 2.0)


@pytest.mark.parametrize(
    ("text", "url"),
    [
        ("192.168.22.32", "http://192.168.22.32"),
        (" https://m.example:8443/ ", "https://m.example:8443"),
        ("HTTP://m", "HTTP://m"),
    ],
)
def test_a_manager_url_is_http_and_a_bare_host_gets_http(text: str, url: str) -> None:
    assert normalize_manager_url(text) == url


@pytest.mark.parametrize("text", ["ftp://m", "http://", "ws://m:7880", "", "http://:80"])
def test_a_manager_url_that_is_not_http_is_refused(text: str) -> None:
    with pytest.raises(UsageError):
        normalize_manager_url(text, "--manager")


# ---------------------------------------------------------------- selection
TWO = RobotStore(robots=(BENCH, LAB))


def test_a_named_robot_wins() -> None:
    assert select_robot(RobotStore("lab", (BENCH, LAB)), "bench") == BENCH


def test_without_a_name_the_default_then_the_only_robot() -> None:
    assert select_robot(RobotStore("lab", (BENCH, LAB)), None) == LAB
    assert select_robot(RobotStore(robots=(BENCH,)), None) == BENCH


def test_several_robots_and_no_default_lists_the_names() -> None:
    with pytest.raises(UsageError) as raised:
        select_robot(TWO, None)
    assert str(raised.value) == (
        "2 saved robots and no default: pick one with --robot NAME or `asimov robots use NAME` "
        "(saved: bench, lab)"
    )


def test_a_name_that_is_not_saved_lists_the_names() -> None:
    with pytest.raises(UsageError, match=r"^no saved robot named 'x'; saved: bench, lab$"):
        select_robot(TWO, "x")
    with pytest.raises(UsageError, match=r"none are saved: add one with `asimov robots add"):
        select_robot(RobotStore(), None)


# ---------------------------------------------------------------- changing
def test_put_replaces_in_place_or_appends_and_the_first_becomes_the_default() -> None:
    store = put_robot(RobotStore(), BENCH)
    assert store.default == "bench"
    store = put_robot(store, LAB)
    assert (store.names(), store.default) == (("bench", "lab"), "bench")
    moved = SavedRobot("bench", "udp", "10.0.0.10")
    store = put_robot(store, moved, default=True)
    assert store.robots == (moved, LAB) and store.default == "bench"
    assert put_robot(store, LAB, default=True).default == "lab"


def test_remove_clears_the_default_it_pointed_at_and_use_sets_it() -> None:
    store = RobotStore("lab", (BENCH, LAB), extra={"keep": 1})
    assert remove_robot(store, "lab") == RobotStore(None, (BENCH,), {"keep": 1})
    assert remove_robot(store, "bench").default == "lab"
    assert set_default(store, "bench").default == "bench"
    for change in (remove_robot, set_default):
        with pytest.raises(UsageError, match=r"^no saved robot named 'x'; saved: bench, lab$"):
            change(store, "x")


# ---------------------------------------------------------------- whose answer is it
MANAGER = "http://192.168.22.32"


def test_a_named_robot_is_updated_whatever_the_manager_answered() -> None:
    store = RobotStore(robots=(LAB,))
    assert entry_for_answer(store, "lab", "http://elsewhere", "robot-other") == "lab"
    with pytest.raises(UsageError, match="bad robot name"):
        entry_for_answer(store, "bad name", MANAGER, "r")


def test_the_entry_with_this_room_and_manager_is_updated() -> None:
    store = RobotStore(robots=(BENCH, LAB))
    assert entry_for_answer(store, None, "192.168.22.32/", "robot-menlo-0001") == "lab"


def test_another_managers_answer_never_takes_a_saved_room_over() -> None:
    store = RobotStore(robots=(LAB,))
    with pytest.raises(UsageError) as raised:
        entry_for_answer(store, None, "http://10.6.6.6", "robot-menlo-0001")
    assert str(raised.value) == (
        "the manager at http://10.6.6.6 answered room 'robot-menlo-0001', which is saved as "
        "robot 'lab' for the manager at http://192.168.22.32; it was not changed: name the "
        "robot to update it, or give this one a new name"
    )


def test_a_new_room_from_a_known_manager_updates_its_entry_else_a_name_from_the_room() -> None:
    store = RobotStore(robots=(LAB,))
    assert entry_for_answer(store, None, MANAGER, "robot-menlo-0002") == "lab"
    assert entry_for_answer(store, None, "http://10.0.0.7", "robot-menlo-0003") == "menlo-0003"
    assert entry_for_answer(RobotStore(), None, "http://m.example:80", "robot-") == "m.example"
    assert entry_for_answer(RobotStore(), None, "http://h", "robot-a b/\x1b") == "a-b"


def test_a_name_from_the_room_taken_by_another_manager_is_refused() -> None:
    taken = SavedRobot("menlo-0003", "livekit", None, "http://10.0.0.8", "c")
    with pytest.raises(UsageError, match="a robot named 'menlo-0003' is already saved for"):
        entry_for_answer(RobotStore(robots=(taken,)), None, "http://10.0.0.7", "robot-menlo-0003")
