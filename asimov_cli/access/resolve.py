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
    options = _resolve(flags, env, profile_file, load_store)
    if flags.label is not None and not options.manager:
        raise UsageError("--label names a session at a robot's manager: use it with --manager")
    options = _with_env_overrides(options, env)
    if warnings:
        options = dataclasses.replace(options, warnings=(*options.warnings, *warnings))
    return options


def _resolve(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    profile_file: ProfileFile | None,
    load_store: Callable[[], RobotStore],
) -> ConnectionOptions:
    if flags.sim or flags.replay is not None:
        _refuse_with_sim_or_replay(flags)
        return resolve_connection(flags, env, None, validate=False)
    check_recording_flags(flags)
    if flags.credential is not None and flags.manager is None:
        raise UsageError("--credential goes with --manager URL (a saved robot keeps its own)")
    livekit_flags = [f"--{k.replace('_', '-')}" for k in _LIVEKIT_FLAGS if getattr(flags, k)]
    named = (("--manager", flags.manager), ("--robot", flags.robot))
    rows = [name for name, value in named if value is not None] + livekit_flags[:1]
    if len(rows) > 1:
        raise UsageError(f"{rows[0]} and {rows[1]} name two ways to the robot: give one")
    if flags.manager is not None:
        credential = flags.credential or env.get(ENV_CREDENTIAL) or ""
        if not credential:
            raise UsageError(f"--manager needs a credential: --credential or {ENV_CREDENTIAL}")
        return _through_manager(flags, env, flags.manager, credential, "--manager")
    if flags.robot is not None:
        return _saved(flags, env, load_store(), flags.robot, "--robot")
    if livekit_flags:
        return _livekit(flags, env, profile_file)
    manager, credential = env.get(ENV_MANAGER) or "", env.get(ENV_CREDENTIAL) or ""
    if manager or credential:
        if not (manager and credential):
            given, missing = (
                (ENV_MANAGER, ENV_CREDENTIAL) if manager else (ENV_CREDENTIAL, ENV_MANAGER)
            )
            raise UsageError(f"{given} is set but {missing} is not: set both, or neither")
        return _through_manager(flags, env, manager, credential, ENV_MANAGER)
    if env.get(ENV_ROBOT):
        return _saved(flags, env, load_store(), env[ENV_ROBOT], ENV_ROBOT)
    if any(env.get(name) for name in (ENV_URL, ENV_TOKEN, ENV_PROFILE)):
        return _livekit(flags, env, profile_file)
    store = load_store()
    if store.robots:
        return _saved(flags, env, store, None, "saved robots")
    return _livekit(flags, env, profile_file)  # profiles.toml's default, or "no robot"


def _refuse_with_sim_or_replay(flags: ConnectionFlags) -> None:
    which = "--sim" if flags.sim else "--replay"
    for name, value in (
        ("--robot", flags.robot),
        ("--manager", flags.manager),
        ("--credential", flags.credential),
        ("--label", flags.label),
    ):
        if value is not None:
            raise UsageError(f"{which} cannot be used with {name}")


def _livekit(
    flags: ConnectionFlags, env: Mapping[str, str], profile_file: ProfileFile | None
) -> ConnectionOptions:
    options = resolve_connection(flags, env, profile_file, validate=False)
    return dataclasses.replace(options, source="LiveKit options")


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
    limits = None
    if saved is not None and saved.limits is not None:
        limits = (saved.limits.vx, saved.limits.vy, saved.limits.vyaw)
    return ConnectionOptions(
        manager=manager_base_url(manager),
        credential=check_credential(credential),
        label=label,
        identity=flags.identity or env.get(ENV_IDENTITY) or None,
        saved_robot=saved.name if saved is not None else None,
        room=saved.room if saved is not None else None,
        limits=limits,
        source=source,
        connect_timeout=or_default(flags.connect_timeout, DEFAULT_CONNECT_TIMEOUT_S),
        discovery_timeout=or_default(flags.discovery_timeout, DEFAULT_DISCOVERY_TIMEOUT_S),
        rejoin_timeout=or_default(flags.rejoin_timeout, DEFAULT_REJOIN_TIMEOUT_S),
        record=flags.record,
        protocol=parse_protocol(flags.protocol or env.get(ENV_PROTOCOL)),
        allow_version_skew=flags.allow_version_skew,
    )


def _saved(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    store: RobotStore,
    name: str | None,
    source: str,
) -> ConnectionOptions:
    from asimov_cli.access.store import select_robot

    try:
        robot = select_robot(store, name)
    except UsageError as error:
        if source != "--robot":
            raise
        # `--robot` named the robot's participant identity before saved robots.
        raise UsageError(f"{error} (a participant identity is --identity now)") from None
    mode = env.get(ENV_MODE) or robot.mode or _implied_mode(robot)
    if mode != "livekit":
        raise UsageError(
            f"saved robot {robot.name} uses mode {mode} (commands over UDP on its LAN), "
            "which asimov cannot drive yet; `asimov robots add "
            f"{robot.name} --mode livekit` uses its manager instead"
        )
    if not robot.manager_url or not robot.credential:
        raise UsageError(
            f"saved robot {robot.name} has no manager URL or credential: "
            f"`asimov robots add {robot.name} --manager URL --credential C` saves them"
        )
    where = f"saved robot {robot.name}" + (f" ({source})" if source != "saved robots" else "")
    options = _through_manager(flags, env, robot.manager_url, robot.credential, where, saved=robot)
    return dataclasses.replace(options, warnings=store.warnings, saved_by_name=name is not None)


def _implied_mode(robot: SavedRobot) -> str:
    """The mode an entry without one implies, as the maker's SDK connects it.

    Not `SavedRobot.effective_mode`, which is None when several modes fit (the
    maker's CLI then asks): connecting, the SDK takes an address and a manager
    together as hybrid.
    """
    if robot.udp_host and robot.manager_url:
        return "hybrid"
    return "udp" if robot.udp_host else "livekit"


def _with_env_overrides(options: ConnectionOptions, env: Mapping[str, str]) -> ConnectionOptions:
    from asimov_cli.access.saved_robot import MODES

    mode = env.get(ENV_MODE)
    if mode and not (options.sim or options.replay):
        if mode not in MODES:
            raise UsageError(f"{ENV_MODE} must be one of {', '.join(MODES)}, got {mode!r}")
        if mode != "livekit" and not options.saved_robot:
            raise UsageError(
                f"{ENV_MODE}={mode}: asimov cannot drive over UDP yet; unset it or set livekit"
            )
    text = env.get(ENV_LIMITS)
    if text and not (options.sim or options.replay):
        from asimov_cli.access.saved_robot import parse_limits

        limits = parse_limits(text, ENV_LIMITS)
        options = dataclasses.replace(options, limits=(limits.vx, limits.vy, limits.vyaw))
    return options
