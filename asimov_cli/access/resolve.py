"""Where the robot is: the one precedence table, and the ConnectionOptions it gives.

The first row that applies wins and nothing is merged across rows: a saved
robot's credential never meets an environment's manager URL. Within a LiveKit
row each setting is still looked up flag, then environment, then profile
(asimov_cli.config, as before saved robots existed). Two flag rows at once
(`--manager` and `--url`, say) are a usage error: the user typed both and
only one can be meant. In the environment, the higher row wins. The limits
of `MENLO_LIMITS` replace those of whichever row won, as in the maker's SDK.
`resolve` is a pure function of what it is given; the store is read only
when a row needs it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

from asimov_cli.access.lanes import check_host, choose_lane
from asimov_cli.access.precedence import PRECEDENCE  # noqa: F401  (the table this follows)
from asimov_cli.config import (
    DEFAULT_CONNECT_TIMEOUT_S,
    DEFAULT_DISCOVERY_TIMEOUT_S,
    DEFAULT_REJOIN_TIMEOUT_S,
    ENV_IDENTITY,
    ENV_PROFILE,
    ENV_PROTOCOL,
    ENV_TOKEN,
    ENV_URL,
    ConnectionFlags,
    ConnectionOptions,
    check_recording_flags,
    or_default,
    parse_protocol,
    resolve_connection,
)
from asimov_cli.profiles import ProfileFile
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.access.store import RobotStore, SavedRobot

ENV_MANAGER = "MENLO_MANAGER_URL"
ENV_CREDENTIAL = "MENLO_CREDENTIAL"
ENV_ROBOT = "MENLO_ROBOT"
ENV_MODE = "MENLO_MODE"
ENV_LIMITS = "MENLO_LIMITS"
ENV_LABEL = "ASIMOV_LABEL"
ENV_UDP_HOST = "MENLO_UDP_HOST"
ENV_OLD_ROBOT = "ASIMOV_ROBOT"  # the participant identity before `--identity`

_LIVEKIT_FLAGS = ("url", "token", "api_key", "api_secret", "profile")


def resolve(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    profile_file: ProfileFile | None,
    load_store: Callable[[], RobotStore],
) -> ConnectionOptions:
    """The ConnectionOptions `flags`, `env`, the profiles and the saved robots give (unvalidated).

    UsageError (exit 2) for two flag rows at once, a manager URL without a
    credential (or the reverse), a saved robot that cannot be used, and what
    asimov_cli.config refuses.
    """
    warnings: list[str] = []
    if env.get(ENV_OLD_ROBOT) and not env.get(ENV_IDENTITY):
        warnings.append(f"{ENV_OLD_ROBOT} is now ASIMOV_IDENTITY (--identity); it was ignored")
    options, saved = _resolve(flags, env, profile_file, load_store)
    options = choose_lane(
        options,
        flags,
        wanted=flags.mode or env.get(ENV_MODE) or None,
        wanted_from="--mode" if flags.mode else ENV_MODE,
        saved=saved,
    )
    if flags.label is not None and not options.manager:
        raise UsageError("--label names a session at a robot's manager: use it with --manager")
    options = _with_env_overrides(options, env)
    if warnings:
        options = dataclasses.replace(options, warnings=(*options.warnings, *warnings))
    return options


Found = tuple[ConnectionOptions, "SavedRobot | None"]


def _resolve(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    profile_file: ProfileFile | None,
    load_store: Callable[[], RobotStore],
) -> Found:
    """The winning row's options (its address in `udp_host`) and its saved robot, if any."""
    if flags.sim or flags.replay is not None:
        _refuse_with_sim_or_replay(flags)
        return resolve_connection(flags, env, None, validate=False), None
    check_recording_flags(flags)
    if flags.credential is not None and flags.manager is None:
        raise UsageError("--credential goes with --manager URL (a saved robot keeps its own)")
    livekit_flags = [f"--{k.replace('_', '-')}" for k in _LIVEKIT_FLAGS if getattr(flags, k)]
    address = "--manager" if flags.manager is not None else "--udp" if flags.udp else None
    rows = [name for name in (address, "--robot" if flags.robot else None) if name]
    rows += livekit_flags[:1]
    if len(rows) > 1:
        raise UsageError(f"{rows[0]} and {rows[1]} name two ways to the robot: give one")
    if address is not None:
        host = check_host(flags.udp, "--udp") if flags.udp else None
        if flags.manager is None:
            return _udp_only(flags, env, host, "--udp"), None
        credential = flags.credential or env.get(ENV_CREDENTIAL) or ""
        if not credential:
            raise UsageError(f"--manager needs a credential: --credential or {ENV_CREDENTIAL}")
        found = _through_manager(flags, env, flags.manager, credential, "--manager")
        return dataclasses.replace(found, udp_host=host), None
    if flags.robot is not None:
        return _saved(flags, env, load_store(), flags.robot, "--robot")
    if livekit_flags:
        return _livekit(flags, env, profile_file), None
    manager, credential = env.get(ENV_MANAGER) or "", env.get(ENV_CREDENTIAL) or ""
    host = check_host(env[ENV_UDP_HOST], ENV_UDP_HOST) if env.get(ENV_UDP_HOST) else None
    if manager or credential:
        if not (manager and credential):
            given, missing = (
                (ENV_MANAGER, ENV_CREDENTIAL) if manager else (ENV_CREDENTIAL, ENV_MANAGER)
            )
            raise UsageError(f"{given} is set but {missing} is not: set both, or neither")
        found = _through_manager(flags, env, manager, credential, ENV_MANAGER)
        return dataclasses.replace(found, udp_host=host), None
    if host:
        return _udp_only(flags, env, host, ENV_UDP_HOST), None
    if env.get(ENV_ROBOT):
        return _saved(flags, env, load_store(), env[ENV_ROBOT], ENV_ROBOT)
    if any(env.get(name) for name in (ENV_URL, ENV_TOKEN, ENV_PROFILE)):
        return _livekit(flags, env, profile_file), None
    store = load_store()
    if store.robots:
        return _saved(flags, env, store, None, "saved robots")
    return _livekit(flags, env, profile_file), None  # profiles.toml's default, or "no robot"


def _refuse_with_sim_or_replay(flags: ConnectionFlags) -> None:
    which = "--sim" if flags.sim else "--replay"
    for name, value in (
        ("--robot", flags.robot),
        ("--manager", flags.manager),
        ("--credential", flags.credential),
        ("--label", flags.label),
        ("--udp", flags.udp),
        ("--mode", flags.mode),
    ):
        if value is not None:
            raise UsageError(f"{which} cannot be used with {name}")


def _livekit(
    flags: ConnectionFlags, env: Mapping[str, str], profile_file: ProfileFile | None
) -> ConnectionOptions:
    options = resolve_connection(flags, env, profile_file, validate=False)
    return dataclasses.replace(options, source="LiveKit options")


def _udp_only(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    host: str | None,
    source: str,
    *,
    saved: SavedRobot | None = None,
) -> ConnectionOptions:
    """A robot reached at `host` on its LAN alone: nothing signs in (asimov_cli.access.lanes)."""
    if flags.room is not None:
        raise UsageError("--room names a LiveKit room; the UDP lane has none")
    return dataclasses.replace(_owners(flags, env, source, saved), udp_host=host, mode="udp")


def _owners(
    flags: ConnectionFlags, env: Mapping[str, str], source: str, saved: SavedRobot | None
) -> ConnectionOptions:
    """What the owner's rows (a manager, an address, a saved robot) share: flags and timeouts."""
    limits = None
    if saved is not None and saved.limits is not None:
        limits = (saved.limits.vx, saved.limits.vy, saved.limits.vyaw)
    return ConnectionOptions(
        identity=flags.identity or env.get(ENV_IDENTITY) or None,
        saved_robot=saved.name if saved is not None else None,
        limits=limits,
        source=source,
        connect_timeout=or_default(flags.connect_timeout, DEFAULT_CONNECT_TIMEOUT_S),
        discovery_timeout=or_default(flags.discovery_timeout, DEFAULT_DISCOVERY_TIMEOUT_S),
        rejoin_timeout=or_default(flags.rejoin_timeout, DEFAULT_REJOIN_TIMEOUT_S),
        record=flags.record,
        record_camera_fps=flags.record_camera_fps,
        record_audio=flags.record_audio,
        protocol=parse_protocol(flags.protocol or env.get(ENV_PROTOCOL)),
        allow_version_skew=flags.allow_version_skew,
    )


def _through_manager(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    manager: str,
    credential: str,
    source: str,
    *,
    saved: SavedRobot | None = None,
) -> ConnectionOptions:
    from asimov_cli.access.manager import (
        check_credential,
        check_label,
        default_label,
        manager_base_url,
    )

    if flags.room is not None:
        raise UsageError("--room does not apply through a manager: the manager names the room")
    label_text = flags.label if flags.label is not None else env.get(ENV_LABEL)
    label = check_label(label_text) if label_text else default_label()
    return dataclasses.replace(
        _owners(flags, env, source, saved),
        manager=manager_base_url(manager),
        credential=check_credential(credential),
        label=label,
        room=saved.room if saved is not None else None,
    )


def _saved(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    store: RobotStore,
    name: str | None,
    source: str,
) -> Found:
    from asimov_cli.access.store import select_robot

    try:
        robot = select_robot(store, name)
    except UsageError as error:
        if source != "--robot":
            raise
        # `--robot` named the robot's participant identity before saved robots.
        raise UsageError(f"{error} (a participant identity is --identity now)") from None
    where = f"saved robot {robot.name}" + (f" ({source})" if source != "saved robots" else "")
    host = check_host(robot.udp_host, f"{where}: udp_host") if robot.udp_host else None
    if robot.manager_url and robot.credential:
        options = _through_manager(
            flags, env, robot.manager_url, robot.credential, where, saved=robot
        )
        options = dataclasses.replace(options, udp_host=host)
    else:  # an address alone, or nothing: choose_lane names what the mode lacks
        options = _udp_only(flags, env, host, where, saved=robot)
    options = dataclasses.replace(options, warnings=store.warnings, saved_by_name=name is not None)
    return options, robot


def _with_env_overrides(options: ConnectionOptions, env: Mapping[str, str]) -> ConnectionOptions:
    text = env.get(ENV_LIMITS)
    if text and not (options.sim or options.replay):
        from asimov_cli.access.saved_robot import parse_limits

        limits = parse_limits(text, ENV_LIMITS)
        options = dataclasses.replace(options, limits=(limits.vx, limits.vy, limits.vyaw))
    return options
