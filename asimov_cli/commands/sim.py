"""`asimov sim`: run the simulated robot as a participant in a LiveKit room.

This is how to develop against a local server with no robot:

    livekit-server --dev
    asimov sim --url ws://localhost:7880 --api-key devkey --api-secret secret --room robot-1
    asimov --url ws://localhost:7880 --api-key devkey --api-secret secret --room robot-1 \\
        tail telemetry

It is the same model as `--sim`, speaking the real robot's wire in either of
its protocols. `--protocol cloud` (the default): the `telemetry` data track at
10 Hz, system events on `system`, CloudCommands from `commands`.
`--protocol sdk`: the `state` data track at 10 Hz, no events, RobotCommands from
`commands` (and from the lossy `commands` data track of any participant), the
RPC edge.getSystemInfo, and the attribute asimov.commands_track="1".

`--manager [HOST:]PORT` also serves the robot's manager for the room: a client
swaps a control or observe credential for the LiveKit URL, room and a token at
`POST /api/livekit/token`, as with a real robot's manager.

`--udp --state-host HOST` makes it an edge on the UDP lane (`sim_udp`): alone
without LiveKit options, and in its room as well with them (hybrid).
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import IO, TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands import options, sim_run, sim_udp
from asimov_cli.commands.connection import sim_config
from asimov_cli.commands.output import run_async, user_errors
from asimov_cli.commands.sim_manager import ManagerPlan, manager_plan, serve_manager
from asimov_cli.commands.sim_run import close_record, open_record, recorder, say, serve_until
from asimov_cli.config import ConnectionFlags, ConnectionOptions, validate_connection
from asimov_cli.session.errors import LinkError, UsageError

if TYPE_CHECKING:
    from asimov_cli.session.transport import RobotEndpoint
    from asimov_cli.sim import SimConfig

ROBOT = "Robot"
MANAGER = "Manager"
DEFAULT_IDENTITY = "asimov-sim"
_CLIENT_ONLY = (
    "robot", "manager", "credential", "label", "udp", "mode",
    "udp_command_port", "udp_state_port", "allow_unsupported_robot",
)  # fmt: skip
"""The root options that reach a robot: refused before `sim`, which is one."""


def register(app: typer.Typer) -> None:
    """Add `sim` to the root app."""
    app.command("sim")(sim)


def sim(
    ctx: typer.Context,
    url: options.Url = None,
    room: options.Room = None,
    token: options.Token = None,
    api_key: options.ApiKey = None,
    api_secret: options.ApiSecret = None,
    profile: options.Profile = None,
    connect_timeout: options.ConnectTimeout = None,
    identity: Annotated[
        str,
        typer.Option(
            "--identity",
            metavar="ID",
            help="The robot's participant identity when minting a token "
            "(a --token carries its own).",
            rich_help_panel=ROBOT,
        ),
    ] = DEFAULT_IDENTITY,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed for every random choice.", rich_help_panel=ROBOT)
    ] = 0,
    time_scale: Annotated[
        float,
        typer.Option(
            "--time-scale", min=0.001, help="Sim seconds per real second.", rich_help_panel=ROBOT
        ),
    ] = 1.0,
    start_mode: Annotated[
        str,
        typer.Option(
            "--start-mode", metavar="MODE", help="DAMP, STAND or MOVE.", rich_help_panel=ROBOT
        ),
    ] = "STAND",
    protocol: Annotated[
        str | None,
        typer.Option(
            "--protocol",
            metavar="cloud|sdk",
            help="The protocol the robot speaks: cloud (CloudCommand, EdgeTelemetry on "
            "`telemetry`) or sdk (RobotCommand, RobotState on `state`). Default: cloud.",
            rich_help_panel=ROBOT,
        ),
    ] = None,
    settings: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            metavar="KEY=VALUE",
            help="Any other simulator setting or fault knob, e.g. drop_fraction=0.2, "
            "stale_fw_ms=800, stop_telemetry_after_s=5, error_every_s=2 (repeatable).",
            rich_help_panel=ROBOT,
        ),
    ] = None,
    record: Annotated[
        Path | None,
        typer.Option(
            "--record",
            metavar="FILE",
            help="Append every command received, decoded, as one JSON line (- for stdout); "
            "sdk: with its mode, control, version, epoch, sequence, arm, path, any rejection "
            "and, on the UDP lane, the sender's address.",
            rich_help_panel=ROBOT,
        ),
    ] = None,
    speaker_log: sim_run.SpeakerLogFile = None,
    duration: Annotated[
        float | None,
        typer.Option(
            "--duration",
            min=0.001,
            metavar="S",
            help="Leave after S seconds (default: run until Ctrl-C).",
            rich_help_panel=ROBOT,
        ),
    ] = None,
    manager: Annotated[
        str | None,
        typer.Option(
            "--manager",
            metavar="[HOST:]PORT",
            help="Also serve the robot's manager (POST /api/livekit/token) on HOST:PORT; "
            "HOST defaults to the LiveKit URL's host if it is an IP address, else 127.0.0.1. "
            "Needs --api-key and --api-secret.",
            rich_help_panel=MANAGER,
        ),
    ] = None,
    control_credential: Annotated[
        str | None,
        typer.Option(
            "--control-credential",
            metavar="C",
            help="The manager's control credential (its tokens drive). "
            "Default: generated and printed once. (env: ASIMOV_SIM_CONTROL_CREDENTIAL)",
            rich_help_panel=MANAGER,
        ),
    ] = None,
    observe_credential: Annotated[
        str | None,
        typer.Option(
            "--observe-credential",
            metavar="C",
            help="The manager's observe credential (its tokens only watch). "
            "Default: generated and printed once. (env: ASIMOV_SIM_OBSERVE_CREDENTIAL)",
            rich_help_panel=MANAGER,
        ),
    ] = None,
    token_ttl: Annotated[
        float | None,
        typer.Option(
            "--token-ttl",
            min=1.0,
            metavar="S",
            help="How long the manager's tokens are valid, in seconds (default: 6 hours).",
            rich_help_panel=MANAGER,
        ),
    ] = None,
    udp: sim_udp.Udp = False,
    bind: sim_udp.Bind = None,
    state_host: sim_udp.StateHost = None,
    udp_command_port: sim_udp.CommandPort = None,
    udp_state_port: sim_udp.StatePort = None,
    version_port: sim_udp.VersionPort = None,
    os_version: sim_udp.OsVersion = None,
    model: sim_udp.Model = None,
) -> None:
    """Run the simulated robot in a LiveKit room, or on its UDP lane (--udp), until Ctrl-C."""
    with user_errors():
        parent = ctx.parent.params if ctx.parent is not None else {}
        if parent.get("sim"):
            raise UsageError("`asimov sim` joins a LiveKit room; --sim is for the in-process robot")
        if parent.get("sim_set"):
            raise UsageError("--sim-set is for --sim; give `asimov sim` its settings with --set")
        if parent.get("identity"):
            raise UsageError(
                "--identity before `sim` names the robot to talk to; "
                "give the simulator its own with `asimov sim --identity`"
            )
        for name in _CLIENT_ONLY:
            if parent.get(name):
                flag = "--" + name.replace("_", "-")
                raise UsageError(
                    f"{flag} is for reaching a robot; `asimov sim` is one"
                    + (" (`asimov sim --udp` is an edge on the UDP lane)" if "udp" in name else "")
                )
        if parent.get("replay"):
            raise UsageError("`asimov sim` is a robot; --replay plays a recording instead of one")
        if parent.get("record"):
            raise UsageError(
                "--record records a client's session; `asimov sim --record FILE` logs the "
                "commands the simulated robot receives"
            )
        lane = sim_udp.udp_lane(
            udp=udp,
            bind=bind,
            state_host=state_host,
            command_port=udp_command_port,
            state_port=udp_state_port,
            version_port=version_port,
        )
        flags = ConnectionFlags(
            url=url or parent.get("url"),
            room=room or parent.get("room"),
            token=token or parent.get("token"),
            api_key=api_key or parent.get("api_key"),
            api_secret=api_secret or parent.get("api_secret"),
            profile=profile or parent.get("profile"),
            connect_timeout=connect_timeout or parent.get("connect_timeout"),
        )
        livekit = lane is None or sim_udp.wants_livekit(flags)
        resolved = options.build_connection_options(flags) if livekit else None
        if resolved is not None:
            validate_connection(resolved)
        from asimov_cli.model.modes import parse_mode  # protobuf: not for --help

        try:
            parse_mode(start_mode)
        except ValueError as error:
            raise UsageError(f"--start-mode: {error}") from None
        explicit = (
            *(sim_udp.UDP_SETTINGS if lane is not None else ()),
            f"seed={seed}",
            f"time_scale={time_scale}",
            f"start_mode={start_mode}",
            f"armed={start_mode.strip().upper() != 'DAMP'}",
            *_protocol_setting(protocol, parent.get("protocol")),
            *sim_udp.identity_settings(model, os_version),
        )
        config = sim_config((*explicit, *(settings or ())))
        if lane is not None:
            sim_udp.check_sdk(config)
        if resolved is None:
            assert lane is not None
            if speaker_log is not None:
                raise UsageError(
                    "--speaker-log hears audio tracks in the robot's LiveKit room: give --udp "
                    "the LiveKit options too (--url with --api-key and --api-secret)"
                )
            manager_options = (manager, control_credential, observe_credential, token_ttl)
            if any(value is not None for value in manager_options):
                raise UsageError(
                    "--manager serves the robot's LiveKit room: give --udp the LiveKit "
                    "options too (--url with --api-key and --api-secret)"
                )
            run_async(sim_udp.serve_udp_edge(lane, config, record, duration))
            return
        assert resolved.url is not None  # validate_connection checked it
        plan = manager_plan(
            manager,
            sfu_url=resolved.url,
            api_key=resolved.api_key,
            api_secret=resolved.api_secret,
            control=control_credential,
            observe=observe_credential,
            token_ttl=token_ttl,
        )
        speaker_sink = open_record(speaker_log, "--speaker-log")  # last: nothing else can fail
    try:
        run_async(_serve(resolved, identity, config, record, duration, plan, lane, speaker_sink))
    finally:
        close_record(speaker_sink)


def _protocol_setting(own: str | None, root: object) -> tuple[str, ...]:
    """`protocol=...` for SimConfig from `asimov sim --protocol` (or the root's, unless auto)."""
    chosen = own
    if chosen is None and isinstance(root, str) and root.strip().lower() != "auto":
        chosen = root
    if chosen is None:
        return ()
    if chosen.strip().lower() not in ("cloud", "sdk"):
        raise UsageError(f"--protocol must be cloud or sdk for the robot, got {chosen!r}")
    return (f"protocol={chosen.strip().lower()}",)


async def _serve(
    conn: ConnectionOptions,
    identity: str,
    config: SimConfig,
    record: Path | None,
    duration: float | None,
    plan: ManagerPlan | None = None,
    lane: sim_udp.UdpLane | None = None,
    speaker_sink: IO[str] | None = None,
) -> None:
    async with contextlib.AsyncExitStack() as stack:
        # Listening before the robot joins: a port in use fails before anything is sent.
        if lane is not None:
            await stack.enter_async_context(sim_udp.serve_version(lane, config))
        if plan is not None:
            from asimov_cli.transports.livekit_token import read_claims

            room = conn.room if not conn.token else read_claims(conn.token).room
            assert conn.url is not None and room
            await stack.enter_async_context(serve_manager(plan, sfu_url=conn.url, room=room))
        await _serve_robot(conn, identity, config, record, duration, lane, speaker_sink)


async def _serve_robot(
    conn: ConnectionOptions,
    identity: str,
    config: SimConfig,
    record: Path | None,
    duration: float | None,
    lane: sim_udp.UdpLane | None = None,
    speaker_sink: IO[str] | None = None,
) -> None:
    from asimov_cli.sim import SimRobot, SimRunner
    from asimov_cli.transports.edge_lanes import BothLanes
    from asimov_cli.transports.livekit import LiveKitRobotEndpoint, mint_token
    from asimov_cli.wire.protocols import COMMANDS_TRACK_ATTRIBUTE, WireProtocol

    assert conn.url is not None  # validate_connection checked it
    sdk = config.protocol is WireProtocol.SDK
    commands_track = sdk and config.commands_track
    token = conn.token
    if not token:
        assert conn.api_key and conn.api_secret and conn.room
        attributes = {COMMANDS_TRACK_ATTRIBUTE: "1"} if commands_track else None
        token = mint_token(
            conn.api_key, conn.api_secret, conn.room, identity, robot=True, attributes=attributes
        )
    robot = SimRobot(config)
    room = LiveKitRobotEndpoint(
        conn.url,
        token,
        connect_timeout=conn.connect_timeout,
        protocol=config.protocol,
        commands_track=commands_track,
        system_info=robot.system_info if sdk else None,
    )
    udp = None if lane is None else sim_udp.udp_endpoint(lane)
    endpoint: RobotEndpoint = room
    if udp is not None:
        endpoint = BothLanes(udp, room, room_every=sim_udp.room_every(config))
    sink = open_record(record)
    runner = SimRunner(robot, endpoint, on_received=recorder(sink), speaker_sink=speaker_sink)
    joined = False
    try:
        async with runner:
            joined = True
            if lane is not None and udp is not None:
                say(sim_udp.udp_line(lane, udp, config))
            say(
                f"asimov sim: robot {room.identity} in room {room.room_name} at {conn.url}"
                f" (seed {config.seed}, {config.start_mode}, time scale {config.time_scale:g})"
                f" speaking the {_speaks(config, both=udp is not None)}; Ctrl-C to leave"
            )
            await serve_until(duration, room.lost.wait(), runner.wait_stopped())
            if room.lost.is_set():
                raise LinkError(
                    f"robot {room.identity} was disconnected from room {room.room_name} "
                    f"({room.lost_reason})"
                )
            if runner.failure is not None:
                raise LinkError(f"the simulated robot stopped: {runner.failure}")
    finally:
        close_record(sink)
        if joined:
            lanes = "" if udp is None else f"; {sim_udp.udp_left_line(udp)}"
            say(
                f"asimov sim: left after {len(robot.commands)} commands, "
                f"{runner.frames_pushed} frames sent, {runner.frames_refused} refused by the link"
                f"{lanes}"
            )


def _speaks(config: SimConfig, *, both: bool = False) -> str:
    """Which protocol the robot speaks, for its start-up line (`both`: on UDP too)."""
    from asimov_cli.wire.protocols import WireProtocol

    if config.protocol is WireProtocol.CLOUD:
        return "cloud protocol (CloudCommand in, EdgeTelemetry on `telemetry`, events on `system`)"
    track = " and the lossy `commands` track" if config.commands_track else ""
    return (
        f"sdk protocol (RobotCommand in on `commands`{track}, RobotState out on `state`"
        f"{' at 10 Hz' if both else ''}, protocol_version {config.protocol_version})"
    )
