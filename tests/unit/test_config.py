"""Connection option precedence (flag > environment > profile), profiles and validation."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from asimov_cli.config import (
    ConnectionFlags,
    ConnectionOptions,
    parse_replay_speed,
    resolve_connection,
    validate_connection,
)
from asimov_cli.profiles import ProfileFile, load_profile_file, parse_profile_file, profile_path
from asimov_cli.session.errors import UsageError

PATH = Path("/home/user/.config/asimov/profiles.toml")
# Every text setting: its flag field, its environment variable, and three distinct values.
SETTINGS = [
    ("url", "LIVEKIT_URL"),
    ("room", "ASIMOV_ROOM"),
    ("token", "LIVEKIT_TOKEN"),
    ("api_key", "LIVEKIT_API_KEY"),
    ("api_secret", "LIVEKIT_API_SECRET"),
    ("identity", "ASIMOV_IDENTITY"),
]


def profiles(
    mode: int = 0o600, default: str | None = None, **tables: dict[str, object]
) -> ProfileFile:
    return parse_profile_file(
        PATH, mode, {"profiles": tables, **({"default": default} if default else {})}
    )


def resolve(
    flags: ConnectionFlags | None = None,
    env: dict[str, str] | None = None,
    profile_file: ProfileFile | None = None,
) -> ConnectionOptions:
    return resolve_connection(flags or ConnectionFlags(), env or {}, profile_file, validate=False)


@pytest.mark.parametrize(("key", "env_name"), SETTINGS)
def test_flag_beats_environment_beats_profile(key: str, env_name: str) -> None:
    lab = profiles(lab={key: "from-profile"})
    flags = ConnectionFlags(profile="lab", **{key: "from-flag"})  # type: ignore[arg-type]
    env = {env_name: "from-env"}
    assert getattr(resolve(flags, env, lab), key) == "from-flag"
    assert getattr(resolve(ConnectionFlags(profile="lab"), env, lab), key) == "from-env"
    assert getattr(resolve(ConnectionFlags(profile="lab"), {}, lab), key) == "from-profile"
    assert getattr(resolve(ConnectionFlags(), {}, None), key) is None


@pytest.mark.parametrize(("key", "env_name"), SETTINGS)
def test_empty_environment_variable_counts_as_unset(key: str, env_name: str) -> None:
    lab = profiles(lab={key: "from-profile"})
    assert (
        getattr(resolve(ConnectionFlags(profile="lab"), {env_name: ""}, lab), key) == "from-profile"
    )


def test_profile_chosen_by_flag_then_environment_then_default() -> None:
    file = profiles(default="a", a={"room": "A"}, b={"room": "B"}, c={"room": "C"})
    env = {"ASIMOV_PROFILE": "b"}
    assert resolve(ConnectionFlags(profile="c"), env, file).room == "C"
    assert resolve(ConnectionFlags(), env, file).room == "B"
    chosen = resolve(ConnectionFlags(), {}, file)
    assert (chosen.room, chosen.profile) == ("A", "a")


def test_without_a_selected_profile_nothing_comes_from_the_file() -> None:
    options = resolve(ConnectionFlags(), {}, profiles(lab={"room": "A"}))
    assert (options.room, options.profile) == (None, None)


def test_unknown_profile_names_the_known_ones() -> None:
    with pytest.raises(
        UsageError, match=r"profile 'nope' is not in .*profiles.toml \(known: a, b\)"
    ):
        resolve(ConnectionFlags(profile="nope"), {}, profiles(a={}, b={}))
    with pytest.raises(UsageError, match="there is no profile file"):
        resolve(ConnectionFlags(), {"ASIMOV_PROFILE": "lab"}, None)


def test_default_must_name_a_defined_profile() -> None:
    with pytest.raises(UsageError, match="default profile 'lab' is not defined"):
        profiles(default="lab", other={})


def test_timeouts_flag_then_profile_then_ten_seconds() -> None:
    lab = profiles(lab={"connect_timeout": 3, "discovery_timeout": 4.5})
    assert (
        resolve(ConnectionFlags(profile="lab", connect_timeout=1.0), {}, lab).connect_timeout == 1.0
    )
    from_profile = resolve(ConnectionFlags(profile="lab"), {}, lab)
    assert (from_profile.connect_timeout, from_profile.discovery_timeout) == (3.0, 4.5)
    plain = resolve()
    assert (plain.connect_timeout, plain.discovery_timeout) == (10.0, 10.0)


def test_token_from_a_lower_level_than_key_and_secret_is_dropped() -> None:
    lab = profiles(lab={"token": "profile-jwt"})
    env = {"LIVEKIT_API_KEY": "k", "LIVEKIT_API_SECRET": "s"}
    assert resolve(ConnectionFlags(profile="lab"), env, lab).token is None
    # Only one of the pair above the token: the token stays.
    assert (
        resolve(ConnectionFlags(profile="lab"), {"LIVEKIT_API_KEY": "k"}, lab).token
        == "profile-jwt"
    )
    # A token at the same level as the key and secret is used as given.
    same = resolve(ConnectionFlags(), {**env, "LIVEKIT_TOKEN": "env-jwt"}, None)
    assert same.token == "env-jwt"
    flag_token = resolve(ConnectionFlags(token="flag-jwt"), env, None)
    assert flag_token.token == "flag-jwt"


def test_sim_ignores_environment_and_profiles() -> None:
    env = {"LIVEKIT_URL": "wss://x", "ASIMOV_PROFILE": "missing", "LIVEKIT_TOKEN": "t"}
    options = resolve_connection(ConnectionFlags(sim=True), env, None)
    assert options == ConnectionOptions(sim=True)
    assert options.target == "the built-in simulated robot"


@pytest.mark.parametrize(
    ("flags", "flag"),
    [
        (ConnectionFlags(sim=True, url="wss://x"), "--url"),
        (ConnectionFlags(sim=True, api_secret="s"), "--api-secret"),
        (ConnectionFlags(sim=True, profile="lab"), "--profile"),
    ],
)
def test_sim_refuses_other_connection_flags(flags: ConnectionFlags, flag: str) -> None:
    with pytest.raises(UsageError, match=f"cannot be used with {flag}$"):
        resolve_connection(flags, {}, None)


def test_replay_ignores_environment_and_profiles_and_keeps_its_pace() -> None:
    env = {"LIVEKIT_URL": "wss://x", "ASIMOV_PROFILE": "missing", "LIVEKIT_TOKEN": "t"}
    flags = ConnectionFlags(replay="fall.mcap", replay_speed="MAX", replay_loop=True)
    options = resolve_connection(flags, env, None)
    assert options == ConnectionOptions(replay="fall.mcap", replay_speed=math.inf, replay_loop=True)
    assert options.target == "the recording fall.mcap"
    assert resolve_connection(ConnectionFlags(replay="f.mcap"), {}, None).replay_speed == 1.0


@pytest.mark.parametrize(
    ("text", "speed"), [("1", 1.0), ("0.25", 0.25), (" max ", math.inf), ("1000", 1000.0)]
)
def test_replay_speed_is_a_factor_or_max(text: str, speed: float) -> None:
    assert parse_replay_speed(text) == speed


@pytest.mark.parametrize("text", ["0", "-1", "0.001", "1001", "inf", "nan", "fast", ""])
def test_a_replay_speed_out_of_range_is_refused(text: str) -> None:
    with pytest.raises(UsageError, match=r"--replay-speed must be a number from 0\.01 to 1000"):
        parse_replay_speed(text)


def test_record_goes_with_any_live_source_but_not_with_a_replay() -> None:
    sim = resolve_connection(ConnectionFlags(sim=True, record="r.mcap"), {}, None)
    assert sim.record == "r.mcap" and sim.sim
    with pytest.raises(UsageError, match="--record cannot be used with --replay"):
        resolve_connection(ConnectionFlags(replay="a.mcap", record="b.mcap"), {}, None)


def test_sim_settings_need_sim() -> None:
    with pytest.raises(UsageError, match="--sim-set only applies with --sim"):
        resolve_connection(ConnectionFlags(sim_settings=("seed=1",)), {}, None)
    sim = resolve_connection(ConnectionFlags(sim=True, sim_settings=("seed=1",)), {}, None)
    assert sim.sim_settings == ("seed=1",)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            ConnectionOptions(),
            r"^no robot to talk to: pass --sim, --robot NAME \(a saved robot: `asimov setup`\), "
            r"--manager URL, or --url/LIVEKIT_URL \(or a --profile\)$",
        ),
        (ConnectionOptions(url="robot.local"), "--url must start with ws://"),
        (ConnectionOptions(url="wss://x"), "^no credentials for wss://x: pass --token"),
        (ConnectionOptions(url="wss://x", api_key="k"), "^--api-key needs --api-secret"),
        (ConnectionOptions(url="wss://x", api_secret="s"), "^--api-secret needs --api-key"),
        (
            ConnectionOptions(url="wss://x", api_key="k", api_secret="s"),
            "needs a room: pass --room",
        ),
        (ConnectionOptions(sim=True, connect_timeout=0), "--connect-timeout must be a positive"),
        (
            ConnectionOptions(sim=True, discovery_timeout=-1),
            "--discovery-timeout must be a positive",
        ),
        (ConnectionOptions(sim=True, rejoin_timeout=float("inf")), "--rejoin-timeout must be"),
        (ConnectionOptions(url="ws://[::1", token="t"), "is not a valid URL"),
        (ConnectionOptions(url="ws://host:99999", token="t"), "is not a valid URL"),
        (ConnectionOptions(url="wss://", token="t"), "names no host"),
        (ConnectionOptions(sim=True, connect_timeout=float("nan")), "--connect-timeout must be"),
        (ConnectionOptions(sim=True, connect_timeout=1e-9), r"\(0\.1 to 86400\), got 1e-09"),
    ],
)
def test_validation_says_what_is_missing(options: ConnectionOptions, message: str) -> None:
    with pytest.raises(UsageError, match=message):
        validate_connection(options)


@pytest.mark.parametrize(
    "options",
    [
        ConnectionOptions(sim=True),
        ConnectionOptions(url="wss://x", token="jwt"),
        ConnectionOptions(url="ws://10.0.0.1:7880", api_key="k", api_secret="s", room="robot-1"),
    ],
)
def test_reachable_options_validate(options: ConnectionOptions) -> None:
    validate_connection(options)


def test_resolve_validates_by_default() -> None:
    with pytest.raises(UsageError, match="no robot to talk to"):
        resolve_connection(ConnectionFlags(), {}, None)
    options = resolve_connection(
        ConnectionFlags(), {"LIVEKIT_URL": "wss://x", "LIVEKIT_TOKEN": "t"}, None
    )
    assert (options.url, options.token) == ("wss://x", "t")


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o660])
@pytest.mark.parametrize("secret", ["api_secret", "token"])
def test_a_secret_readable_by_others_is_refused(mode: int, secret: str) -> None:
    file = profiles(mode=mode, lab={secret: "shh"})
    with pytest.raises(UsageError, match=f"other users can read it; run: chmod 600 {PATH}$"):
        resolve(ConnectionFlags(url="wss://x", token="t"), {}, file)


def test_a_private_file_with_secrets_is_used_quietly() -> None:
    options = resolve(
        ConnectionFlags(profile="lab"), {}, profiles(mode=0o600, lab={"api_secret": "s"})
    )
    assert (options.api_secret, options.warnings) == ("s", ())


def test_a_loose_file_without_secrets_only_warns() -> None:
    options = resolve(ConnectionFlags(profile="lab"), {}, profiles(mode=0o644, lab={"room": "r"}))
    assert options.room == "r"
    assert options.warnings == (
        f"{PATH} is readable by other users (mode 644); consider chmod 600",
    )


def test_profile_path_follows_asimov_config_dir(tmp_path: Path) -> None:
    assert profile_path({"ASIMOV_CONFIG_DIR": str(tmp_path)}) == tmp_path / "profiles.toml"
    assert profile_path({}).name == "profiles.toml"
    assert profile_path({}).parent.name == "asimov"


def test_load_profile_file_reads_toml_and_mode(tmp_path: Path) -> None:
    path = tmp_path / "profiles.toml"
    assert load_profile_file(path) is None
    path.write_text('default = "lab"\n[profiles.lab]\nurl = "wss://lab"\nconnect_timeout = 2\n')
    os.chmod(path, 0o640)
    loaded = load_profile_file(path)
    assert loaded == ProfileFile(
        path, 0o640, {"lab": {"url": "wss://lab", "connect_timeout": 2.0}}, "lab"
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[profiles.lab\n", "is not valid TOML"),
        ('[profiles.lab]\napi-secret = "s"\n', "profile 'lab' has unknown key 'api-secret'"),
        ("[profiles.lab]\nurl = 3\n", r"profiles.lab.url must be a string"),
        ('[profiles.lab]\nconnect_timeout = "3"\n', "must be a number of seconds"),
        ('colour = "red"\n', "unknown top-level key 'colour'"),
        ('profiles = "lab"\n', "'profiles' must be a table"),
        ("default = 1\n", "'default' must be a profile name"),
    ],
)
def test_a_malformed_profile_file_is_refused(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "profiles.toml"
    path.write_text(text)
    with pytest.raises(UsageError, match=message):
        load_profile_file(path)


# ---------------------------------------------------------------- protocol
def test_protocol_flag_beats_environment_beats_profile_and_auto_is_none() -> None:
    lab = profiles(lab={"protocol": "cloud"})
    env = {"ASIMOV_PROTOCOL": "sdk"}
    assert resolve(ConnectionFlags(profile="lab", protocol="cloud"), env, lab).protocol == "cloud"
    assert resolve(ConnectionFlags(profile="lab"), env, lab).protocol == "sdk"
    assert resolve(ConnectionFlags(profile="lab"), {}, lab).protocol == "cloud"
    assert resolve(ConnectionFlags(), {}, None).protocol is None
    assert resolve(ConnectionFlags(protocol="AUTO"), env, None).protocol is None


def test_the_simulator_and_a_replay_take_the_protocol_flag_only() -> None:
    env = {"ASIMOV_PROTOCOL": "sdk"}
    assert resolve(ConnectionFlags(sim=True), env, None).protocol is None
    assert resolve(ConnectionFlags(sim=True, protocol="sdk"), {}, None).protocol == "sdk"
    assert resolve(ConnectionFlags(replay="x.mcap"), env, None).protocol is None


@pytest.mark.parametrize("bad", ["edge", "", "sdk2"])
def test_an_unknown_protocol_is_a_usage_error(bad: str) -> None:
    with pytest.raises(UsageError, match=r"^--protocol must be one of auto, cloud, sdk"):
        resolve(ConnectionFlags(protocol=bad or " "), {}, None)
    wanted = r"profiles\.lab\.protocol must be one of auto, cloud, sdk"
    with pytest.raises(UsageError, match=wanted):
        profiles(lab={"protocol": bad})


def test_allow_version_skew_is_carried_through() -> None:
    assert resolve(ConnectionFlags(sim=True, allow_version_skew=True), {}, None).allow_version_skew
    assert not resolve(ConnectionFlags(sim=True), {}, None).allow_version_skew


def test_a_robot_identity_alone_can_stand_in_for_the_room() -> None:
    # The room is then looked up through the server API (connection.find_room).
    validate_connection(ConnectionOptions(url="wss://x", api_key="k", api_secret="s", identity="r"))
