"""The global connection options, shared by every command through `ctx.obj`.

The root callback turns them into a `ConnectionOptions` (asimov_cli.config)
in `ctx.obj`; each command reads it back with `connection_options(ctx)`, which
also raises any error the options had (deferred so `--help` always works).
Reachability is checked later, by `open_session`, so a command's own input
errors come first. The resolution (asimov_cli.config, the profile file) loads
when the root callback runs: `asimov --help` only needs the option tables.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.output import user_errors
from asimov_cli.session.errors import AsimovError, ReadOnlySource

if TYPE_CHECKING:
    from asimov_cli.config import ConnectionFlags, ConnectionOptions

_DEFERRED_ERROR = "asimov.connection_error"
CONNECTION = "Connection"
SIMULATOR = "Simulator"
RECORDING = "Recording and replay"

Sim = Annotated[
    bool,
    typer.Option(
        "--sim",
        help="Talk to the built-in simulated robot (no network, no credentials). "
        "The environment and profiles are then ignored.",
        rich_help_panel=SIMULATOR,
    ),
]
SimSet = Annotated[
    list[str] | None,
    typer.Option(
        "--sim-set",
        metavar="KEY=VALUE",
        help="Override one simulator setting, e.g. time_scale=20, error_every_s=2, "
        "stop_telemetry_after_s=3 (repeatable; for demos and tests).",
        rich_help_panel=SIMULATOR,
    ),
]
Record = Annotated[
    str | None,
    typer.Option(
        "--record",
        metavar="FILE.mcap",
        help="Also record this command's session (telemetry, events and the commands it "
        "sends) to a new MCAP file; it opens in Foxglove.",
        rich_help_panel=RECORDING,
    ),
]
RecordCameraFps = Annotated[
    float | None,
    typer.Option(
        "--record-camera-fps",
        metavar="N",
        help="With --record: the robot's camera at most N frames a second, as JPEGs "
        "(0: no camera). Default: 5.",
        rich_help_panel=RECORDING,
    ),
]
NoRecordAudio = Annotated[
    bool,
    typer.Option(
        "--no-record-audio",
        help="With --record: leave the robot's microphone out of the recording.",
        rich_help_panel=RECORDING,
    ),
]
Replay = Annotated[
    str | None,
    typer.Option(
        "--replay",
        metavar="FILE.mcap",
        help="Play a recording as the robot, instead of --sim or a room: for tail, alerts, "
        "diag, stats and the dashboard. Commands are refused.",
        rich_help_panel=RECORDING,
    ),
]
ReplaySpeed = Annotated[
    str | None,
    typer.Option(
        "--replay-speed",
        metavar="X|max",
        help="Replay at X times the recorded pace, or max: as fast as possible. Default: 1.",
        rich_help_panel=RECORDING,
    ),
]
Loop = Annotated[
    bool,
    typer.Option(
        "--loop",
        help="Start the replay over when the recording ends (default: the streams end).",
        rich_help_panel=RECORDING,
    ),
]
Url = Annotated[
    str | None,
    typer.Option(
        "--url",
        metavar="URL",
        help="LiveKit server, e.g. wss://example.livekit.cloud. (env: LIVEKIT_URL)",
        rich_help_panel=CONNECTION,
    ),
]
Room = Annotated[
    str | None,
    typer.Option(
        "--room",
        metavar="ROOM",
        help="Room the robot is in, e.g. robot-<serial>; needed to mint a token "
        "(no default). (env: ASIMOV_ROOM)",
        rich_help_panel=CONNECTION,
    ),
]
Token = Annotated[
    str | None,
    typer.Option(
        "--token",
        metavar="JWT",
        help="Access token to join with (used as given). (env: LIVEKIT_TOKEN)",
        rich_help_panel=CONNECTION,
    ),
]
ApiKey = Annotated[
    str | None,
    typer.Option(
        "--api-key",
        metavar="KEY",
        help="API key to mint a token with (with --api-secret and --room). (env: LIVEKIT_API_KEY)",
        rich_help_panel=CONNECTION,
    ),
]
ApiSecret = Annotated[
    str | None,
    typer.Option(
        "--api-secret",
        metavar="SECRET",
        help="API secret to mint a token with. (env: LIVEKIT_API_SECRET)",
        rich_help_panel=CONNECTION,
    ),
]
Identity = Annotated[
    str | None,
    typer.Option(
        "--identity",
        metavar="IDENTITY",
        help="The robot's participant identity (default: whoever publishes the "
        "telemetry or state track). (env: ASIMOV_IDENTITY)",
        rich_help_panel=CONNECTION,
    ),
]
Robot = Annotated[
    str | None,
    typer.Option(
        "--robot",
        "-r",
        metavar="NAME",
        help="A saved robot, from the robots.toml asimov shares with the maker's `menlo` "
        "(default: its `default`, else its only robot). (env: MENLO_ROBOT)",
        rich_help_panel=CONNECTION,
    ),
]
Manager = Annotated[
    str | None,
    typer.Option(
        "--manager",
        metavar="URL",
        help="The robot's manager, e.g. http://192.168.22.32: it swaps --credential for the "
        "room and a token. (env: MENLO_MANAGER_URL)",
        rich_help_panel=CONNECTION,
    ),
]
Credential = Annotated[
    str | None,
    typer.Option(
        "--credential",
        metavar="C",
        help="The SDK credential from the manager's Developer page. Other local users can "
        "see a flag: prefer MENLO_CREDENTIAL or a saved robot. (env: MENLO_CREDENTIAL)",
        rich_help_panel=CONNECTION,
    ),
]
Udp = Annotated[
    str | None,
    typer.Option(
        "--udp",
        metavar="HOST",
        help="The robot's address on its LAN: commands over UDP to HOST:8850, state on this "
        "machine's port 8851 at 200 Hz. With --manager: hybrid. (env: MENLO_UDP_HOST)",
        rich_help_panel=CONNECTION,
    ),
]
Mode = Annotated[
    str | None,
    typer.Option(
        "--mode",
        metavar="udp|hybrid|livekit",
        help="How to reach the robot: udp (its LAN alone), hybrid (UDP for control, its "
        "room for the rest) or livekit (its room). Default: what the address and manager "
        "given imply. (env: MENLO_MODE)",
        rich_help_panel=CONNECTION,
    ),
]
UdpCommandPort = Annotated[
    int | None,
    typer.Option(
        "--udp-command-port",
        metavar="PORT",
        help="The robot's UDP port for commands. Default: 8850.",
        rich_help_panel=CONNECTION,
    ),
]
UdpStatePort = Annotated[
    int | None,
    typer.Option(
        "--udp-state-port",
        metavar="PORT",
        help="This machine's UDP port the robot sends state to. Default: 8851.",
        rich_help_panel=CONNECTION,
    ),
]
AllowUnsupportedRobot = Annotated[
    bool,
    typer.Option(
        "--allow-unsupported-robot",
        help="Drive over UDP a robot whose /api/version names another model or Robot OS "
        "line than asimov_1 on 0.2.3 or later (at your own risk).",
        rich_help_panel=CONNECTION,
    ),
]
Label = Annotated[
    str | None,
    typer.Option(
        "--label",
        metavar="LABEL",
        help="This session's label at the manager, part of its identity in the room "
        "(default: <host>-<6 hex>, new per run). (env: ASIMOV_LABEL)",
        rich_help_panel=CONNECTION,
    ),
]
Profile = Annotated[
    str | None,
    typer.Option(
        "--profile",
        "-p",
        metavar="NAME",
        help="Profile from profiles.toml in the config dir (flags and environment "
        "override its values; default: its `default` key). (env: ASIMOV_PROFILE)",
        rich_help_panel=CONNECTION,
    ),
]
ConnectTimeout = Annotated[
    float | None,
    typer.Option(
        "--connect-timeout",
        metavar="S",
        help="Seconds to wait for the server (on the UDP lane: for the robot's /api/version). "
        "Default: 10.",
        rich_help_panel=CONNECTION,
    ),
]
DiscoveryTimeout = Annotated[
    float | None,
    typer.Option(
        "--discovery-timeout",
        metavar="S",
        help="Seconds to wait for the robot to appear in the room (on the UDP lane: for its "
        "first state). Default: 10.",
        rich_help_panel=CONNECTION,
    ),
]


RejoinTimeout = Annotated[
    float | None,
    typer.Option(
        "--rejoin-timeout",
        metavar="S",
        help="Seconds to wait for a robot that left the room (a restart) to come back "
        "before giving up. Default: 10.",
        rich_help_panel=CONNECTION,
    ),
]


ProtocolChoice = Annotated[
    str | None,
    typer.Option(
        "--protocol",
        metavar="NAME",
        help="The robot's protocol: auto (its data track says), cloud or sdk. "
        "(env: ASIMOV_PROTOCOL)",
        rich_help_panel=CONNECTION,
    ),
]
AllowVersionSkew = Annotated[
    bool,
    typer.Option(
        "--allow-version-skew",
        help="Command an sdk robot reporting another protocol_version.",
        rich_help_panel=CONNECTION,
    ),
]

Camera = Annotated[
    str | None,
    typer.Option(
        "--camera",
        metavar="NAME",
        help="Which of the robot's cameras, by its video track's name (default: the first "
        "it published); a name it does not have lists those it has.",
    ),
]


def saved_limits(ctx: typer.Context) -> tuple[float, float, float] | None:
    """The soft limits (vx, vy, vyaw) the chosen saved robot has, if any, without raising.

    A verb checks its own input against them before it asks for the
    connection (whose errors come after the verb's own).
    """
    from asimov_cli.config import ConnectionOptions

    options = ctx.find_root().obj
    return options.limits if isinstance(options, ConnectionOptions) else None


def build_connection_options(flags: ConnectionFlags) -> ConnectionOptions:
    """Resolve `flags` against the environment, the profiles and the saved robots (unvalidated).

    The precedence is asimov_cli.access.resolve's; the saved robots are read
    only when a row of it needs them.
    """
    from asimov_cli.access.resolve import resolve
    from asimov_cli.access.store import load_store, store_path
    from asimov_cli.profiles import load_profile_file, profile_path

    env = dict(os.environ)
    uses_profiles = not flags.sim and flags.replay is None
    profile_file = load_profile_file(profile_path(env)) if uses_profiles else None
    return resolve(flags, env, profile_file, lambda: load_store(store_path(env)))


def defer_error(ctx: typer.Context, error: AsimovError) -> None:
    """Keep a connection-option error for `connection_options` to raise."""
    ctx.meta[_DEFERRED_ERROR] = error


def connection_options(
    ctx: typer.Context,
    *,
    sends_commands: bool = False,
    needs_state: bool = True,
    camera: str | None = None,
) -> ConnectionOptions:
    """The ConnectionOptions the root callback stored for this invocation.

    A bad option (an unknown profile, `--sim` with `--url`, ...) ends the command
    here with its one-line error and exit code 2, as does a command that
    `sends_commands` given a recording (`--replay`) as its robot. A command
    that only sends (`asimov stop`) clears `needs_state`: on the UDP lane it
    then leaves the state port to whoever holds it. `camera` is the verb's
    `--camera`: `--record` then records that video track too.
    """
    from asimov_cli.config import ConnectionOptions

    error = ctx.meta.get(_DEFERRED_ERROR)
    if isinstance(error, AsimovError):
        with user_errors():
            raise error
    options = ctx.find_root().obj
    if not isinstance(options, ConnectionOptions):
        raise RuntimeError("the root callback did not run")  # a wiring bug, not user input
    if sends_commands and options.replay:
        with user_errors():
            raise ReadOnlySource(
                f"`asimov {ctx.info_name}` sends commands and {options.target} "
                "cannot take any; nothing was sent"
            )
    if sends_commands or not needs_state or camera is not None:
        import dataclasses

        # An observe credential is refused once the manager says so, before the join.
        options = dataclasses.replace(
            options, sends_commands=sends_commands, needs_state=needs_state, camera=camera
        )
    return options
