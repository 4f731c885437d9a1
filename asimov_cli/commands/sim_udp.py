"""`asimov sim --udp`: the simulated robot as an edge on its LAN (the UDP lane).

It listens for bare RobotCommand datagrams on `--bind ADDR` port 8850, sends a
bare RobotState datagram at 200 Hz to `--state-host HOST` port 8851 (the one
address a real edge sends to: its `udp-state-host`), and answers
`GET /api/version` on port 3000 with `--model` and `--os-version`, so a
client's version gate can be tried both ways. It speaks the SDK protocol with
the edge's holds on this lane: a velocity is zeroed 2 s after the last one,
a trajectory session DAMPs 2 s after its last setpoint (`--set` may change
either). UDP is unauthenticated: anyone who reaches the port commands it, and
`--record` names each command's sender.

Without LiveKit options it is a UDP-only edge (LiveKit is not loaded). With
them (`--url` and keys, or a token; `--manager` too), the same robot is also
in its room, as for hybrid: commands from either lane, state on the room's
`state` track at 10 Hz, and edge.getSystemInfo answering what /api/version does.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import AsyncIterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.sim_run import close_record, open_record, recorder, say, serve_until
from asimov_cli.session.errors import AsimovError, LinkError, UsageError
from asimov_cli.wire.udp_lane import (
    COMMAND_PORT,
    STATE_HZ,
    STATE_PORT,
    TRAJECTORY_HOLD_S,
    VELOCITY_HOLD_S,
    VERSION_PATH,
    VERSION_PORT,
)

if TYPE_CHECKING:
    from asimov_cli.config import ConnectionFlags
    from asimov_cli.sim import SimConfig
    from asimov_cli.sim.version_http import VersionEndpoint
    from asimov_cli.transports.udp_robot import UdpRobotEndpoint

UDP = "UDP lane"
ROOM_STATE_HZ = 10.0
"""How often the room's `state` track carries state when the robot is on both lanes."""

Udp = Annotated[
    bool,
    typer.Option(
        "--udp",
        help="Be an edge on the UDP lane: RobotCommand datagrams in, RobotState datagrams "
        "out at 200 Hz to --state-host, /api/version over HTTP. With LiveKit options, also "
        "in the room (hybrid); without them, UDP only.",
        rich_help_panel=UDP,
    ),
]
Bind = Annotated[
    str | None,
    typer.Option(
        "--bind",
        metavar="ADDR",
        help="The IP address the UDP command socket and /api/version listen on "
        "(default 0.0.0.0); state is sent from it.",
        rich_help_panel=UDP,
    ),
]
StateHost = Annotated[
    str | None,
    typer.Option(
        "--state-host",
        metavar="HOST",
        help="Where RobotState goes: the edge's udp-state-host, the client's address "
        "(required with --udp).",
        rich_help_panel=UDP,
    ),
]
CommandPort = Annotated[
    int | None,
    typer.Option(
        "--udp-command-port",
        metavar="PORT",
        help=f"The UDP port commands arrive on (default {COMMAND_PORT}).",
        rich_help_panel=UDP,
    ),
]
StatePort = Annotated[
    int | None,
    typer.Option(
        "--udp-state-port",
        metavar="PORT",
        help=f"The UDP port of --state-host that state goes to (default {STATE_PORT}).",
        rich_help_panel=UDP,
    ),
]
VersionPort = Annotated[
    int | None,
    typer.Option(
        "--version-port",
        metavar="PORT",
        help=f"The HTTP port of GET {VERSION_PATH} (default {VERSION_PORT}).",
        rich_help_panel=UDP,
    ),
]
OsVersion = Annotated[
    str | None,
    typer.Option(
        "--os-version",
        metavar="VERSION",
        help=f"The robot_os_version {VERSION_PATH} and edge.getSystemInfo answer "
        "(default 0.2.3; another tries a client's version gate).",
        rich_help_panel=UDP,
    ),
]
Model = Annotated[
    str | None,
    typer.Option(
        "--model",
        metavar="MODEL",
        help=f"The robot_model {VERSION_PATH} and edge.getSystemInfo answer (default asimov_1).",
        rich_help_panel=UDP,
    ),
]

UDP_SETTINGS = (
    "protocol=sdk",
    f"telemetry_hz={STATE_HZ:g}",
    f"velocity_timeout_s={VELOCITY_HOLD_S:g}",
    f"trajectory_timeout_s={TRAJECTORY_HOLD_S:g}",
)
"""The SimConfig of an edge on this lane, before the user's own settings (`--set` wins)."""

_LIVEKIT_ENV = ("LIVEKIT_URL", "LIVEKIT_TOKEN", "ASIMOV_PROFILE")


@dataclass(frozen=True)
class UdpLane:
    """Where the edge listens and sends, checked before anything opens."""

    bind: str
    command_port: int
    state_host: str
    state_port: int
    version_port: int


def udp_lane(
    *,
    udp: bool,
    bind: str | None,
    state_host: str | None,
    command_port: int | None,
    state_port: int | None,
    version_port: int | None,
) -> UdpLane | None:
    """The lane `--udp` and its options ask for (None without `--udp`); UsageError if bad."""
    from asimov_cli.transports.udp_robot import bind_family, resolve_state_address

    if not udp:
        given = [
            name
            for name, value in (
                ("--bind", bind),
                ("--state-host", state_host),
                ("--udp-command-port", command_port),
                ("--udp-state-port", state_port),
                ("--version-port", version_port),
            )
            if value is not None
        ]
        if given:
            raise UsageError(f"{given[0]} is for the UDP lane: give --udp too")
        return None
    ports = [
        _port(flag, value, default)
        for flag, value, default in (
            ("--udp-command-port", command_port, COMMAND_PORT),
            ("--udp-state-port", state_port, STATE_PORT),
            ("--version-port", version_port, VERSION_PORT),
        )
    ]
    address = "0.0.0.0" if bind is None else bind.strip()
    try:
        family = bind_family(address)
    except ValueError as error:
        raise UsageError(f"--bind {error}") from None
    if not state_host or not state_host.strip():
        raise UsageError("--udp needs --state-host HOST: the one address the edge sends state to")
    try:
        resolve_state_address(state_host.strip(), ports[1], family)
    except ValueError as error:
        raise UsageError(f"--state-host {error}") from None
    return UdpLane(address, ports[0], state_host.strip(), ports[1], ports[2])


def _port(flag: str, value: int | None, default: int) -> int:
    from asimov_cli.access.lanes import check_port

    return default if value is None else check_port(value, flag)


def identity_settings(model: str | None, os_version: str | None) -> tuple[str, ...]:
    """`robot_model=...` and `robot_os_version=...` for SimConfig from `--model`, `--os-version`."""
    given = (("--model", "robot_model", model), ("--os-version", "robot_os_version", os_version))
    for flag, _, value in given:
        if value is not None and (not value or len(value) > 256 or not value.isprintable()):
            raise UsageError(f"{flag} must be printable text of 1 to 256 characters")
    return tuple(f"{key}={value}" for _, key, value in given if value is not None)


def wants_livekit(flags: ConnectionFlags, env: Mapping[str, str] | None = None) -> bool:
    """True when LiveKit options are given (flags, or their environment): the room lane too."""
    env = os.environ if env is None else env
    given = (flags.url, flags.token, flags.api_key, flags.api_secret, flags.profile)
    return any(given) or any(env.get(name) for name in _LIVEKIT_ENV)


def check_sdk(config: SimConfig) -> None:
    """UsageError unless the robot speaks the SDK protocol: the UDP lane carries no other."""
    from asimov_cli.wire.protocols import WireProtocol

    if config.protocol is not WireProtocol.SDK:
        raise UsageError("--udp carries the SDK protocol (RobotCommand, RobotState): not cloud")


def udp_endpoint(lane: UdpLane) -> UdpRobotEndpoint:
    """The robot's UDP endpoint of `lane` (not yet open)."""
    from asimov_cli.transports.udp_robot import UdpRobotEndpoint

    return UdpRobotEndpoint(
        bind=lane.bind,
        command_port=lane.command_port,
        state_host=lane.state_host,
        state_port=lane.state_port,
    )


def room_every(config: SimConfig) -> int:
    """One frame in how many goes to the room, so that it gets about 10 Hz."""
    return max(1, round(config.telemetry_hz / ROOM_STATE_HZ))


@contextlib.asynccontextmanager
async def serve_version(lane: UdpLane, config: SimConfig) -> AsyncIterator[VersionEndpoint]:
    """`/api/version` for the block, answering the robot's model and OS; one line if it cannot."""
    from asimov_cli.sim.version_http import VersionEndpoint

    endpoint = VersionEndpoint(config.robot_model, config.robot_os_version)
    try:
        try:
            await endpoint.start(lane.bind, lane.version_port)
        except OSError as error:
            raise AsimovError(
                f"--version-port cannot listen on {_hostport(lane.bind, lane.version_port)}: "
                f"{error.strerror or error}"
            ) from None
        yield endpoint
    finally:
        await endpoint.close()


def udp_line(lane: UdpLane, endpoint: UdpRobotEndpoint, config: SimConfig) -> str:
    """The start-up line: where it listens and sends, what it answers, and the warning."""
    from asimov_cli.model.text import escape_control

    bind, port = endpoint.listening
    state = endpoint.state_address or (lane.state_host,)
    return (
        f"asimov sim: UDP edge listening for RobotCommand on {_hostport(bind, port)}, "
        f"sending RobotState at {config.telemetry_hz:g} Hz to "
        f"{_hostport(str(state[0]), lane.state_port)}, "
        f"GET {VERSION_PATH} on {_hostport(lane.bind, lane.version_port)} answers "
        f"{escape_control(config.robot_model)} {escape_control(config.robot_os_version)}; "
        "UDP is unauthenticated: anyone who reaches the port can command this robot"
    )


def udp_left_line(endpoint: UdpRobotEndpoint) -> str:
    """What the UDP lane did, for the leaving line."""
    return (
        f"UDP: {endpoint.commands_received} datagrams in, {endpoint.frames_sent} states sent, "
        f"{endpoint.frames_refused} refused, {endpoint.send_errors} send errors"
    )


async def serve_udp_edge(
    lane: UdpLane, config: SimConfig, record: Path | None, duration: float | None
) -> None:
    """Run the robot on the UDP lane alone until `duration` ends (or Ctrl-C)."""
    from asimov_cli.sim import SimRobot, SimRunner

    robot = SimRobot(config)
    endpoint = udp_endpoint(lane)
    sink = open_record(record)
    runner = SimRunner(robot, endpoint, on_received=recorder(sink))
    started = False
    try:
        async with serve_version(lane, config), runner:
            started = True
            say(
                f"{udp_line(lane, endpoint, config)} (seed {config.seed}, {config.start_mode}, "
                f"time scale {config.time_scale:g}); Ctrl-C to leave"
            )
            await serve_until(duration, runner.wait_stopped())
            if runner.failure is not None:
                raise LinkError(f"the simulated robot stopped: {runner.failure}")
    finally:
        close_record(sink)
        if started:
            say(f"asimov sim: left after {len(robot.commands)} commands; {udp_left_line(endpoint)}")


def _hostport(host: str, port: int) -> str:
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
