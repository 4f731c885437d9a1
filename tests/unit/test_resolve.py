"""The precedence table (asimov_cli.access.resolve): which row wins, and what it refuses."""

from __future__ import annotations

import pytest

from asimov_cli.access.precedence import PRECEDENCE, precedence_text
from asimov_cli.access.resolve import resolve
from asimov_cli.access.saved_robot import RobotLimits, SavedRobot
from asimov_cli.access.store import RobotStore
from asimov_cli.config import ConnectionFlags, ConnectionOptions
from asimov_cli.profiles import ProfileFile
from asimov_cli.session.errors import UsageError

LAB = SavedRobot(
    name="lab",
    mode="livekit",
    manager_url="http://10.0.0.5",
    credential="lab-secret",
    room="robot-menlo-0001",
    limits=RobotLimits(0.2, 0.1, 0.3),
)
SHOP = SavedRobot(name="shop", mode="livekit", manager_url="http://10.0.0.6", credential="s2")
STORE = RobotStore(default="lab", robots=(LAB, SHOP))
PROFILES = ProfileFile(
    path=__import__("pathlib").Path("/p/profiles.toml"),
    mode=0o600,
    profiles={"dev": {"url": "ws://127.0.0.1:7880", "token": "t"}},
    default="dev",
)


def no_store() -> RobotStore:
    raise AssertionError("the store was read although a higher row won")


def of(
    flags: ConnectionFlags | None = None,
    env: dict[str, str] | None = None,
    store: RobotStore | None = None,
    profiles: ProfileFile | None = None,
) -> ConnectionOptions:
    return resolve(
        flags or ConnectionFlags(),
        env or {},
        profiles,
        (lambda: store) if store is not None else no_store,
    )


def test_the_table_is_what_help_shows() -> None:
    text = precedence_text()
    assert text.splitlines()[0] == "1. --sim, --replay: the built-in simulator, or a recording."
    assert len(text.splitlines()) == len(PRECEDENCE) + 1 == 10
    assert text.splitlines()[-1].startswith("Then --mode")


def test_a_manager_by_flags_takes_the_credential_from_the_flag_or_the_environment() -> None:
    options = of(ConnectionFlags(manager="10.0.0.9", credential="c1"))
    assert (options.manager, options.credential, options.source) == (
        "http://10.0.0.9",
        "c1",
        "--manager",
    )
    assert options.label and options.url is None
    assert "c1" not in repr(options)
    from_env = of(ConnectionFlags(manager="http://m"), {"MENLO_CREDENTIAL": "c2"})
    assert from_env.credential == "c2"
    with pytest.raises(UsageError, match="--manager needs a credential"):
        of(ConnectionFlags(manager="http://m"))
    with pytest.raises(UsageError, match="--credential goes with --manager"):
        of(ConnectionFlags(credential="c"))


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (ConnectionFlags(manager="http://m", credential="c", url="ws://x"), "--manager and --url"),
        (ConnectionFlags(robot="lab", manager="http://m", credential="c"), "--manager and --robot"),
        (ConnectionFlags(robot="lab", token="t"), "--robot and --token"),
        (ConnectionFlags(robot="lab", profile="dev"), "--robot and --profile"),
    ],
)
def test_two_flag_rows_at_once_are_refused(flags: ConnectionFlags, message: str) -> None:
    with pytest.raises(UsageError, match=f"^{message} name two ways to the robot"):
        of(flags, store=STORE)


def test_a_saved_robot_gives_its_manager_credential_and_limits() -> None:
    options = of(ConnectionFlags(robot="lab"), store=STORE)
    assert options.manager == "http://10.0.0.5" and options.credential == "lab-secret"
    assert options.saved_robot == "lab" and options.limits == (0.2, 0.1, 0.3)
    assert options.source == "saved robot lab (--robot)"
    assert options.target == "robot lab through its manager at http://10.0.0.5"
    with pytest.raises(UsageError, match="saved: lab, shop"):
        of(ConnectionFlags(robot="nope"), store=STORE)


def test_the_environment_rows_in_order() -> None:
    manager_env = {"MENLO_MANAGER_URL": "http://m", "MENLO_CREDENTIAL": "c"}
    # Row 5 over rows 6 and 7.
    both = manager_env | {"MENLO_ROBOT": "shop", "LIVEKIT_URL": "ws://x", "LIVEKIT_TOKEN": "t"}
    assert of(env=both).source == "MENLO_MANAGER_URL"
    # Row 6 over row 7.
    robot_env = {"MENLO_ROBOT": "shop", "LIVEKIT_URL": "ws://x", "LIVEKIT_TOKEN": "t"}
    assert of(env=robot_env, store=STORE).saved_robot == "shop"
    # Row 7 over the store's default (row 8): the store is not even read.
    livekit = of(env={"LIVEKIT_URL": "ws://x", "LIVEKIT_TOKEN": "t"})
    assert (livekit.url, livekit.token, livekit.manager) == ("ws://x", "t", None)


@pytest.mark.parametrize(
    ("env", "message"),
    [
        ({"MENLO_MANAGER_URL": "http://m"}, "MENLO_MANAGER_URL is set but MENLO_CREDENTIAL is not"),
        ({"MENLO_CREDENTIAL": "c"}, "MENLO_CREDENTIAL is set but MENLO_MANAGER_URL is not"),
    ],
)
def test_one_half_of_the_manager_environment_is_refused(env: dict[str, str], message: str) -> None:
    with pytest.raises(UsageError, match=message):
        of(env=env)


def test_the_stores_default_then_its_only_robot_then_profiles() -> None:
    assert of(store=STORE).saved_robot == "lab"
    assert of(store=RobotStore(robots=(SHOP,))).saved_robot == "shop"
    with pytest.raises(UsageError, match="lab, shop"):
        of(store=RobotStore(robots=(LAB, SHOP)))
    # No saved robot: profiles.toml's default, as before saved robots existed.
    options = of(store=RobotStore(), profiles=PROFILES)
    assert (options.url, options.profile, options.manager) == ("ws://127.0.0.1:7880", "dev", None)


def test_saved_robots_that_lack_what_their_mode_needs_are_refused_with_one_line() -> None:
    bare = SavedRobot(name="b", mode="livekit", manager_url="http://x")
    with pytest.raises(UsageError, match="saved robot b uses mode livekit, which needs credential"):
        of(store=RobotStore(robots=(bare,)))
    with pytest.raises(UsageError, match="saved robot lab uses mode udp, which needs udp_host"):
        of(env={"MENLO_MODE": "udp"}, store=STORE)  # MENLO_MODE overrides the saved mode
    with pytest.raises(UsageError, match="mode udp needs the robot's address"):
        of(env={"MENLO_MODE": "udp", "LIVEKIT_URL": "ws://x", "LIVEKIT_TOKEN": "t"})


def test_menlo_limits_replace_the_winners() -> None:
    options = of(ConnectionFlags(robot="lab"), {"MENLO_LIMITS": "0.1,0.1,0.2"}, STORE)
    assert options.limits == (0.1, 0.1, 0.2)
    with pytest.raises(UsageError, match="MENLO_LIMITS"):
        of(ConnectionFlags(robot="lab"), {"MENLO_LIMITS": "fast"}, STORE)


def test_what_a_manager_sign_in_refuses() -> None:
    with pytest.raises(UsageError, match="--room does not apply through a manager"):
        of(ConnectionFlags(manager="http://m", credential="c", room="r"))
    with pytest.raises(UsageError, match="--label names a session at a robot's manager"):
        of(ConnectionFlags(label="x"), {"LIVEKIT_URL": "ws://x", "LIVEKIT_TOKEN": "t"})
    with pytest.raises(UsageError):
        of(ConnectionFlags(manager="http://m", credential="c", label="bad label!"))
    with pytest.raises(UsageError, match="http"):
        of(ConnectionFlags(manager="ftp://m", credential="c"))
    labelled = of(ConnectionFlags(manager="http://m", credential="c", label="bench-1"))
    assert labelled.label == "bench-1"


def test_sim_and_replay_take_none_of_it() -> None:
    for name, flags in (
        ("--robot", ConnectionFlags(sim=True, robot="lab")),
        ("--manager", ConnectionFlags(sim=True, manager="http://m")),
        ("--label", ConnectionFlags(replay="x.mcap", label="x")),
    ):
        with pytest.raises(UsageError, match=f"cannot be used with {name}"):
            of(flags)


def test_the_old_identity_variable_is_named() -> None:
    options = of(env={"ASIMOV_ROBOT": "r1", "LIVEKIT_URL": "ws://x", "LIVEKIT_TOKEN": "t"})
    assert options.identity is None
    assert any("ASIMOV_ROBOT is now ASIMOV_IDENTITY" in w for w in options.warnings)


def test_an_unknown_robot_name_hints_at_the_identity_option_it_used_to_be() -> None:
    with pytest.raises(UsageError, match=r"\(a participant identity is --identity now\)$"):
        of(ConnectionFlags(robot="sdk-bot"), store=RobotStore())
