"""Opening the one robot session every command uses, from resolved ConnectionOptions.

`--sim` runs the simulated robot in this process, joined to the session by an
in-process link; `--replay` plays a recording; anything else is a LiveKit room.
`--record` adds a recorder to any of them (with the camera and microphone
when the link carries them). The simulator, the recorder and
LiveKit are imported only here, inside `open_session`, so `asimov --help`
loads none of them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import types
import typing
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import TYPE_CHECKING

from asimov_cli.config import ConnectionOptions, validate_connection
from asimov_cli.session.errors import UsageError
from asimov_cli.wire.protocols import WireProtocol

if TYPE_CHECKING:
    from asimov_cli.recording.media import MediaRecorder
    from asimov_cli.recording.writer import Recorder
    from asimov_cli.session.session import RobotSession
    from asimov_cli.session.transport import Transport
    from asimov_cli.sim import SimConfig, SimRobot

SIM_OBSERVERS: list[Callable[[SimRobot], None]] = []
"""Called with each simulated robot `--sim` starts: how tests see what it was sent."""


@contextlib.asynccontextmanager
async def open_session(options: ConnectionOptions) -> AsyncIterator[RobotSession]:
    """An open RobotSession to the robot `options` name; closed (and the sim stopped) on exit.

    Raises UsageError for options that cannot reach a robot, before connecting,
    and RecordingFailed when `--record`'s file cannot be created. With a
    recording the session's taps write to it; it is finished (its summary
    written) after the session closed, so the last command sent is in it.
    A session that never opened (no server, no robot) leaves no file.
    Waiting for the first telemetry is the caller's job.
    """
    from asimov_cli.session.session import RobotSession  # asyncio and protobuf: not for --help

    validate_connection(options)
    recorder = _recorder(options.record) if options.record else None
    async with contextlib.AsyncExitStack() as stack:
        if recorder is not None:
            await stack.enter_async_context(recorder)
        try:
            transport, sim_settings = await _transport(options, stack)
            session = RobotSession(
                transport,
                taps=[recorder] if recorder is not None else [],
                allow_version_skew=options.allow_version_skew,
            )
            await stack.enter_async_context(session)
            _check_protocol(options, transport)
        except BaseException:
            if recorder is not None:
                recorder.discard()  # nothing was recorded: the name is free to try again
            raise
        if recorder is not None:
            recorder.on_failure = session.report_fault
            _describe_recording(recorder, transport, sim_settings)
            await stack.enter_async_context(_media_recorder(recorder, transport, options))
        yield session


async def _transport(
    options: ConnectionOptions, stack: contextlib.AsyncExitStack
) -> tuple[Transport, dict[str, str] | None]:
    """The transport `options` name (a running simulator joins `stack`), and the sim settings."""
    if options.replay:
        from asimov_cli.transports.replay import ReplayTransport

        speed, loop = options.replay_speed, options.replay_loop
        return ReplayTransport(Path(options.replay), speed=speed, loop=loop), None
    if options.sim:
        from asimov_cli.sim import SimRobot, SimRunner
        from asimov_cli.transports.inprocess import InProcessLink

        config = _with_protocol(sim_config(options.sim_settings), options)
        sdk = config.protocol is WireProtocol.SDK
        link = InProcessLink(config.protocol, commands_track=sdk and config.commands_track)
        robot = SimRobot(config)
        if sdk:
            link.system_info = robot.system_info
        for observe in SIM_OBSERVERS:
            observe(robot)
        await stack.enter_async_context(SimRunner(robot, link.robot))
        settings = {f.name: str(getattr(config, f.name)) for f in dataclasses.fields(config)}
        return link.client, settings

    if options.mode in ("udp", "hybrid"):
        return await _udp_lane(options), None

    from asimov_cli.transports.livekit import LiveKitTransport, default_identity, mint_token

    if options.manager:
        return await _through_manager(options), None
    assert options.url is not None  # validate_connection checked it
    token = options.token
    if not token:
        assert options.api_key and options.api_secret
        room = options.room or await find_room(options)
        token = mint_token(options.api_key, options.api_secret, room, default_identity())
    transport = LiveKitTransport(
        options.url,
        token,
        robot_identity=options.identity,
        connect_timeout=options.connect_timeout,
        discovery_timeout=options.discovery_timeout,
        rejoin_timeout=options.rejoin_timeout,
        protocol=options.protocol,
    )
    return transport, None


async def _udp_lane(options: ConnectionOptions) -> Transport:
    """The robot on its LAN: UDP alone, or (hybrid) UDP with its room through the manager.

    The address must resolve (else UsageError, exit 2); the transport then asks
    the robot's version before any socket opens. In hybrid the manager's role
    covers the room only: UDP is unauthenticated, so an observe credential
    still drives (its room is then watched only).
    """
    import asyncio
    import socket

    from asimov_cli.transports.udp import UdpTransport

    assert options.udp_host is not None  # choose_lane checked it
    try:
        await asyncio.get_running_loop().getaddrinfo(
            options.udp_host, None, family=socket.AF_INET, type=socket.SOCK_DGRAM
        )
    except OSError as error:
        reason = error.strerror or str(error)
        raise UsageError(
            f"cannot resolve the robot's address {options.udp_host!r} ({reason}); nothing was sent"
        ) from None
    udp = UdpTransport(
        options.udp_host,
        command_port=options.udp_command_port,
        state_port=options.udp_state_port,
        version_timeout=options.connect_timeout,
        discovery_timeout=options.discovery_timeout,
        allow_unsupported=options.allow_unsupported_robot,
        receives_state=options.needs_state,
    )
    if options.mode == "udp":
        return udp
    from asimov_cli.transports.hybrid import HybridTransport

    async def sign_in() -> Transport:  # once UDP is open: the version gate comes first
        return await _through_manager(options, room_only=True)

    return HybridTransport(udp, sign_in=sign_in)


async def _through_manager(options: ConnectionOptions, *, room_only: bool = False) -> Transport:
    """A LiveKit transport signed in through the robot's manager: a fresh token every join.

    The first token comes before anything else, so an observe credential given
    to a verb that drives is refused (ObserveOnly, exit 3) before the join,
    unless the room is `room_only` (hybrid: the commands go over UDP).
    """
    from asimov_cli.access.manager import Role, TokenSource
    from asimov_cli.session.errors import ObserveOnly
    from asimov_cli.transports.livekit import LiveKitTransport

    assert options.manager and options.credential and options.label
    source = TokenSource(options.manager, options.credential, options.label)
    grant = await source()
    if grant.role is Role.OBSERVE and options.sends_commands and not room_only:
        raise ObserveOnly(
            f"the credential for {options.target} has the observe role: it watches only, and "
            "this command drives; nothing was sent (a control credential can)"
        )
    if options.saved_robot and grant.room != options.room:  # the room resolve read is current
        _remember_room(options, grant.room)

    async def fresh_token() -> tuple[str, str]:
        again = await source()
        return again.url, again.token

    return LiveKitTransport(
        grant.url,
        grant.token,
        robot_identity=options.identity,
        connect_timeout=options.connect_timeout,
        discovery_timeout=options.discovery_timeout,
        rejoin_timeout=options.rejoin_timeout,
        protocol=options.protocol,
        token_source=fresh_token,
        watch_only=grant.role is Role.OBSERVE,
    )


def _remember_room(options: ConnectionOptions, room: str) -> None:
    """Keep the room the manager answered as the saved robot's last (a warning if not)."""
    import os

    from asimov_cli.access.rooms import remember_room
    from asimov_cli.access.store import store_path
    from asimov_cli.commands.output import warn

    assert options.saved_robot and options.manager
    warning = remember_room(
        store_path(os.environ),
        options.saved_robot,
        named=options.saved_by_name,
        manager_url=options.manager,
        room=room,
    )
    if warning:
        warn(warning)


async def find_room(options: ConnectionOptions) -> str:
    """The room `--identity` is in, asked of the server (the key needs roomList).

    RobotNotFound (exit 3) when it is in none; UsageError when it is in several.
    """
    from asimov_cli.session.errors import RobotNotFound
    from asimov_cli.transports.livekit_rooms import ServerAccess, list_room_participants

    assert options.url is not None and options.identity is not None
    access = ServerAccess(
        options.url, options.api_key, options.api_secret, timeout_s=options.connect_timeout
    )
    listed = await list_room_participants(access)
    rooms = [
        entry.room
        for entry in listed
        if any(p.identity == options.identity for p in entry.participants)
    ]
    if not rooms:
        raise RobotNotFound(
            f"robot {options.identity} is in none of the {len(listed)} rooms at {options.url}"
        )
    if len(rooms) > 1:
        raise UsageError(
            f"robot {options.identity} is in {len(rooms)} rooms ({', '.join(rooms)}): pass --room"
        )
    return rooms[0]


def _check_protocol(options: ConnectionOptions, transport: Transport) -> None:
    """UsageError when `--protocol` names another protocol than the robot speaks.

    A LiveKit transport refuses such a robot as it finds it; the simulator and
    a recording know theirs once open. Either way nothing has been sent.
    """
    wanted = options.protocol
    if wanted is not None and transport.protocol is not wanted:
        raise UsageError(
            f"{transport.description} speaks the {transport.protocol} protocol, not {wanted} "
            "as --protocol says; nothing was sent"
        )


def _with_protocol(config: SimConfig, options: ConnectionOptions) -> SimConfig:
    """`config` speaking `--protocol` when given; UsageError when --sim-set says otherwise."""
    wanted = options.protocol
    if wanted is None or wanted is config.protocol:
        return config
    if any(s.partition("=")[0].strip() == "protocol" for s in options.sim_settings):
        raise UsageError(
            f"--protocol {wanted} but --sim-set protocol={config.protocol}: "
            "the simulated robot speaks one of them"
        )
    return dataclasses.replace(config, protocol=wanted)


def _recorder(path: str) -> Recorder:
    from asimov_cli.recording.writer import Recorder

    # The robot's protocol is known once the transport opened: _describe_recording tells it.
    return Recorder.create(Path(path), protocol=None)


def _media_recorder(
    recorder: Recorder, transport: Transport, options: ConnectionOptions
) -> MediaRecorder:
    """The camera and microphone for the recording, in the background (never waited for)."""
    from asimov_cli.recording.media import DEFAULT_CAMERA_FPS, MediaRecorder

    fps = options.record_camera_fps
    return MediaRecorder(
        recorder,
        transport.media,
        camera=options.camera,
        camera_fps=DEFAULT_CAMERA_FPS if fps is None else fps,
        audio=options.record_audio,
    )


def _describe_recording(
    recorder: Recorder, transport: Transport, sim_settings: dict[str, str] | None
) -> None:
    """Who was recorded, and in which protocol, as the recording's metadata (never a secret).

    Called once the session opened, when the transport knows the protocol: the
    recorder then registers that protocol's channels and writes what it held.
    """
    import datetime

    from asimov_cli import __version__
    from asimov_cli.recording.format import ASIMOV_METADATA, PROTOCOL_KEY, SIM_METADATA

    recorder.set_protocol(transport.protocol)
    started = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    about = {
        **transport.metadata(),
        PROTOCOL_KEY: str(transport.protocol),
        "asimov_version": __version__,
        "started_utc": started,
    }
    recorder.add_metadata(ASIMOV_METADATA, about)
    if sim_settings is not None:
        recorder.add_metadata(SIM_METADATA, sim_settings)


def sim_config(settings: tuple[str, ...]) -> SimConfig:
    """A SimConfig with `KEY=VALUE` overrides (from `--sim-set`); UsageError names a bad one."""
    from asimov_cli.sim import SimConfig

    hints = typing.get_type_hints(SimConfig)
    known = [f.name for f in dataclasses.fields(SimConfig)]
    values: dict[str, object] = {}
    for setting in settings:
        key, sep, text = setting.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or key not in known:
            raise UsageError(
                f"--sim-set wants KEY=VALUE with KEY one of: {', '.join(known)}; got {setting!r}"
            )
        try:
            values[key] = _coerce(text.strip(), hints[key])
        except ValueError:
            wanted = getattr(hints[key], "__name__", str(hints[key]))
            raise UsageError(f"--sim-set {key}: cannot read {text!r} as {wanted}") from None
    try:
        return SimConfig(**values)  # type: ignore[arg-type]
    except ValueError as error:
        raise UsageError(f"--sim-set: {error}") from None


_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


def _coerce(text: str, hint: object) -> object:
    """`text` as a value of type `hint` (bool, int, float, str, an Enum, or `X | None`)."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        options = [arg for arg in typing.get_args(hint) if arg is not type(None)]
        if text.lower() in ("none", "null", ""):
            return None
        return _coerce(text, options[0])
    if hint is bool:
        if text.lower() in _TRUE:
            return True
        if text.lower() in _FALSE:
            return False
        raise ValueError(text)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        for member in hint:
            if text.upper() in (member.name, str(member.value).upper()):
                return member
        raise ValueError(text)
    if hint in (int, float, str):
        return hint(text)
    raise ValueError(text)
