"""Where the robot is: connection options from flags, the environment and profiles.

Every setting is looked up flag first, then environment, then the selected
profile in `profiles.toml`; the first one set wins (an empty environment
variable counts as unset). Nothing here touches typer, rich or the network:
`resolve_connection` is a pure function of what it is given, so every
precedence case has a unit test. The profile file itself is read and checked
by asimov_cli.profiles. `--sim` and `--replay` (a recording as the robot)
take no room, credentials or profile.

    [profiles.lab]
    url = "wss://lab.example.com"
    room = "robot-0042"
    api_key = "APIxxxx"
    api_secret = "..."        # a secret: the file must then be chmod 600
    identity = "robot-0042"   # the robot's participant identity (optional)
    protocol = "auto"         # auto (from the robot's track), cloud or sdk (optional)

    default = "lab"           # used when neither --profile nor ASIMOV_PROFILE is set
"""

from __future__ import annotations

import dataclasses
import math
import urllib.parse
from collections.abc import Mapping
from dataclasses import dataclass, field

from asimov_cli.profiles import (
    PROFILE_KEYS,
    TEXT_KEYS,
    ProfileFile,
    check_profile_permissions,
)
from asimov_cli.session.errors import UsageError
from asimov_cli.wire.protocols import PROTOCOL_CHOICES, WireProtocol
from asimov_cli.wire.udp_lane import COMMAND_PORT, STATE_PORT

DEFAULT_CONNECT_TIMEOUT_S = 10.0
DEFAULT_DISCOVERY_TIMEOUT_S = 10.0
DEFAULT_REJOIN_TIMEOUT_S = 10.0
MIN_TIMEOUT_S = 0.1
MIN_REPLAY_SPEED = 0.01
MAX_REPLAY_SPEED = 1000.0
MAX_TIMEOUT_S = 86_400.0
MAX_RECORD_CAMERA_FPS = 120.0

ENV_URL = "LIVEKIT_URL"
ENV_TOKEN = "LIVEKIT_TOKEN"
ENV_API_KEY = "LIVEKIT_API_KEY"
ENV_API_SECRET = "LIVEKIT_API_SECRET"
ENV_ROOM = "ASIMOV_ROOM"
ENV_IDENTITY = "ASIMOV_IDENTITY"
ENV_PROFILE = "ASIMOV_PROFILE"
ENV_PROTOCOL = "ASIMOV_PROTOCOL"

_ENV_BY_KEY = {
    "url": ENV_URL,
    "token": ENV_TOKEN,
    "api_key": ENV_API_KEY,
    "api_secret": ENV_API_SECRET,
    "room": ENV_ROOM,
    "identity": ENV_IDENTITY,
}
_FLAG_BY_KEY = {key: "--" + key.replace("_", "-") for key in PROFILE_KEYS}

# Precedence levels, highest wins.
_FLAG, _ENV, _PROFILE, _UNSET = 3, 2, 1, 0


@dataclass(frozen=True)
class ConnectionFlags:
    """The global connection options as given on the command line (None: not given)."""

    sim: bool = False
    url: str | None = None
    room: str | None = None
    token: str | None = None
    api_key: str | None = None
    api_secret: str | None = None
    identity: str | None = None
    robot: str | None = None  # a saved robot's name (asimov_cli.access.store)
    manager: str | None = None
    credential: str | None = field(default=None, repr=False)
    label: str | None = None
    profile: str | None = None
    connect_timeout: float | None = None
    discovery_timeout: float | None = None
    rejoin_timeout: float | None = None
    sim_settings: tuple[str, ...] = ()
    replay: str | None = None
    replay_speed: str | None = None
    replay_loop: bool = False
    record: str | None = None
    record_camera_fps: float | None = None  # None: not given (5 with --record)
    record_audio: bool = True
    protocol: str | None = None
    allow_version_skew: bool = False
    udp: str | None = None  # the robot's address on its LAN (the UDP lane)
    mode: str | None = None  # udp, hybrid or livekit (asimov_cli.access.lanes)
    udp_command_port: int | None = None
    udp_state_port: int | None = None
    allow_unsupported_robot: bool = False


@dataclass(frozen=True)
class ConnectionOptions:
    """Resolved connection settings: the simulator, or a LiveKit room and credentials.

    `warnings` are notes for stderr (e.g. a world-readable profile file).
    `sim_settings` are raw `KEY=VALUE` overrides of the simulator's SimConfig.
    `replay` is a recording to play as the robot (`replay_speed`: its pace, `math.inf`
    as fast as possible; `replay_loop`: start over at its end); `record` is an MCAP
    file to record this session to, its camera at `record_camera_fps` (None: 5; 0: none)
    and its microphone if `record_audio`; `camera` is the video track a verb's
    `--camera` named (the recorder's too). `protocol` is the one the robot must speak
    (None: whichever its track says); `allow_version_skew` lets commands go to
    an SDK robot that reports another protocol version.

    Through a robot's manager (`manager` set), `credential` is swapped for the
    URL, room and token at every join (asimov_cli.access.manager), as `label`.
    `saved_robot` names the saved robot these came from, `limits` its soft
    velocity limits (vx, vy, vyaw), and `source` says which row of the
    precedence table (asimov_cli.access.resolve) chose the robot.
    `sends_commands` is set by a verb that drives: an observe credential is
    then refused before anything is sent.

    `mode` is how the robot is reached (asimov_cli.access.lanes): `livekit`
    (a room), `udp` (commands to `udp_host`:`udp_command_port`, state on this
    machine's `udp_state_port`) or `hybrid` (UDP for control, the manager's
    room for the rest). `needs_state` is cleared by a verb that only sends
    (`asimov stop`): on the UDP lane it then leaves the state port to whoever
    holds it.
    """

    sim: bool = False
    url: str | None = None
    room: str | None = None
    token: str | None = field(default=None, repr=False)
    api_key: str | None = None
    api_secret: str | None = field(default=None, repr=False)
    identity: str | None = None
    profile: str | None = None
    manager: str | None = None
    credential: str | None = field(default=None, repr=False)
    label: str | None = None
    saved_robot: str | None = None
    saved_by_name: bool = False  # --robot or MENLO_ROBOT, not the store's default
    limits: tuple[float, float, float] | None = None
    source: str = ""
    sends_commands: bool = False
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT_S
    discovery_timeout: float = DEFAULT_DISCOVERY_TIMEOUT_S
    rejoin_timeout: float = DEFAULT_REJOIN_TIMEOUT_S
    sim_settings: tuple[str, ...] = ()
    replay: str | None = None
    replay_speed: float = 1.0
    replay_loop: bool = False
    record: str | None = None
    record_camera_fps: float | None = None
    record_audio: bool = True
    camera: str | None = None
    protocol: WireProtocol | None = None
    allow_version_skew: bool = False
    mode: str = "livekit"
    udp_host: str | None = None
    udp_command_port: int = COMMAND_PORT
    udp_state_port: int = STATE_PORT
    allow_unsupported_robot: bool = False
    needs_state: bool = True
    warnings: tuple[str, ...] = field(default=(), compare=False)

    @property
    def target(self) -> str:
        """Where these options lead, for messages."""
        if self.sim:
            return "the built-in simulated robot"
        if self.replay:
            return f"the recording {self.replay}"
        if self.mode in ("udp", "hybrid"):
            robot = f"robot {self.saved_robot}" if self.saved_robot else "the robot"
            return f"{robot} at {self.udp_host} over UDP"
        if self.manager:
            robot = f"robot {self.saved_robot}" if self.saved_robot else "the robot"
            return f"{robot} through its manager at {self.manager}"
        room = f"room {self.room} at " if self.room else ""
        return f"{room}{self.url}"


def resolve_connection(
    flags: ConnectionFlags,
    env: Mapping[str, str],
    profile_file: ProfileFile | None,
    *,
    validate: bool = True,
) -> ConnectionOptions:
    """Merge flags > environment > profile into ConnectionOptions (see the module docstring).

    `--sim` ignores the environment and profiles (the file is not consulted) and
    refuses the other connection flags. A token is used as given; otherwise one
    is minted from the API key and secret, and a token from a lower level than
    both of them (say a profile's token under LIVEKIT_API_KEY/SECRET) is dropped.
    With `validate`, a UsageError says what is missing (see `validate_connection`).
    """
    check_recording_flags(flags)
    if flags.replay is not None:
        options = _resolve_replay(flags)
    elif flags.sim:
        options = _resolve_sim(flags)
    else:
        if flags.sim_settings:
            raise UsageError("--sim-set only applies with --sim")
        options = _resolve_livekit(flags, env, profile_file)
    if flags.record is not None:
        options = dataclasses.replace(options, record=flags.record)
    options = dataclasses.replace(
        options,
        allow_version_skew=flags.allow_version_skew,
        record_camera_fps=flags.record_camera_fps,
        record_audio=flags.record_audio,
    )
    if validate:
        validate_connection(options)
    return options


def parse_protocol(text: str | None) -> WireProtocol | None:
    """`--protocol` (or ASIMOV_PROTOCOL, or a profile's `protocol`): None for auto."""
    if text is None or text.strip().lower() == "auto":
        return None
    value = text.strip().lower()
    if value not in PROTOCOL_CHOICES:
        raise UsageError(f"--protocol must be one of {', '.join(PROTOCOL_CHOICES)}, got {text!r}")
    return WireProtocol(value)


def check_recording_flags(flags: ConnectionFlags) -> None:
    """UsageError for replay and simulator flags that do not go together."""
    if flags.replay is None:
        if flags.replay_speed is not None:
            raise UsageError("--replay-speed only applies with --replay")
        if flags.replay_loop:
            raise UsageError("--loop only applies with --replay")
        return
    if not flags.replay:
        raise UsageError("--replay needs the path of an MCAP recording")
    if flags.record is not None:
        raise UsageError("--record cannot be used with --replay: the recording is already one")
    if flags.sim:
        raise UsageError("--replay plays a recording; it cannot be used with --sim")
    if flags.sim_settings:
        raise UsageError("--sim-set only applies with --sim")


def parse_replay_speed(text: str | None) -> float:
    """`--replay-speed`: a positive factor of the recorded pace, or `max` (math.inf)."""
    if text is None:
        return 1.0
    if text.strip().lower() == "max":
        return math.inf
    try:
        speed = float(text)
    except ValueError:
        speed = math.nan
    if not MIN_REPLAY_SPEED <= speed <= MAX_REPLAY_SPEED:
        raise UsageError(
            f"--replay-speed must be a number from {MIN_REPLAY_SPEED:g} to "
            f"{MAX_REPLAY_SPEED:g}, or max; got {text!r}"
        )
    return speed


def _resolve_replay(flags: ConnectionFlags) -> ConnectionOptions:
    given = [_FLAG_BY_KEY[key] for key in TEXT_KEYS if getattr(flags, key) is not None]
    if flags.profile is not None:
        given.append("--profile")
    if given:
        raise UsageError(f"--replay plays a recording; it cannot be used with {given[0]}")
    return ConnectionOptions(
        replay=flags.replay,
        replay_speed=parse_replay_speed(flags.replay_speed),
        replay_loop=flags.replay_loop,
        protocol=parse_protocol(flags.protocol),  # a recording takes no environment or profile
    )


def _resolve_sim(flags: ConnectionFlags) -> ConnectionOptions:
    given = [_FLAG_BY_KEY[key] for key in TEXT_KEYS if getattr(flags, key) is not None]
    if flags.profile is not None:
        given.append("--profile")
    if given:
        raise UsageError(
            f"--sim talks to the built-in simulator; it cannot be used with {given[0]}"
        )
    return ConnectionOptions(
        sim=True,
        connect_timeout=or_default(flags.connect_timeout, DEFAULT_CONNECT_TIMEOUT_S),
        discovery_timeout=or_default(flags.discovery_timeout, DEFAULT_DISCOVERY_TIMEOUT_S),
        rejoin_timeout=or_default(flags.rejoin_timeout, DEFAULT_REJOIN_TIMEOUT_S),
        sim_settings=flags.sim_settings,
        protocol=parse_protocol(flags.protocol),  # the simulator takes no environment or profile
    )


def _resolve_livekit(
    flags: ConnectionFlags, env: Mapping[str, str], profile_file: ProfileFile | None
) -> ConnectionOptions:
    warnings: list[str] = []
    profile_name = flags.profile or env.get(ENV_PROFILE) or None
    if profile_file is not None:
        warning = check_profile_permissions(profile_file)
        if warning:
            warnings.append(warning)
        profile_name = profile_name or profile_file.default
    profile = _select_profile(profile_name, profile_file)

    def pick(key: str) -> tuple[str | None, int]:
        value = getattr(flags, key)
        if value:
            return value, _FLAG
        value = env.get(_ENV_BY_KEY[key])
        if value:
            return value, _ENV
        value = profile.get(key)
        if value:
            return str(value), _PROFILE
        return None, _UNSET

    picked = {key: pick(key) for key in TEXT_KEYS}
    token, token_level = picked["token"]
    key_level = min(picked["api_key"][1], picked["api_secret"][1])
    if token is not None and token_level < key_level:
        token = None

    def seconds(key: str, default: float) -> float:
        value = getattr(flags, key)
        if value is not None:
            return float(value)
        return float(profile.get(key, default))

    return ConnectionOptions(
        sim=False,
        url=picked["url"][0],
        room=picked["room"][0],
        token=token,
        api_key=picked["api_key"][0],
        api_secret=picked["api_secret"][0],
        identity=picked["identity"][0],
        profile=profile_name,
        connect_timeout=seconds("connect_timeout", DEFAULT_CONNECT_TIMEOUT_S),
        discovery_timeout=seconds("discovery_timeout", DEFAULT_DISCOVERY_TIMEOUT_S),
        rejoin_timeout=seconds("rejoin_timeout", DEFAULT_REJOIN_TIMEOUT_S),
        protocol=parse_protocol(
            flags.protocol or env.get(ENV_PROTOCOL) or _text(profile.get("protocol"))
        ),
        warnings=tuple(warnings),
    )


def _select_profile(
    name: str | None, profile_file: ProfileFile | None
) -> Mapping[str, str | float]:
    if name is None:
        return {}
    if profile_file is None:
        raise UsageError(f"profile {name!r} not found: there is no profile file")
    if name not in profile_file.profiles:
        known = ", ".join(sorted(profile_file.profiles)) or "none"
        raise UsageError(f"profile {name!r} is not in {profile_file.path} (known: {known})")
    return profile_file.profiles[name]


def validate_connection(options: ConnectionOptions) -> None:
    """Raise a UsageError when `options` cannot reach a robot; nothing is sent before this."""
    for name, value in (
        ("--connect-timeout", options.connect_timeout),
        ("--discovery-timeout", options.discovery_timeout),
        ("--rejoin-timeout", options.rejoin_timeout),
    ):
        # `not ... <= value <= ...` also refuses NaN; infinity would wait forever.
        if not MIN_TIMEOUT_S <= value <= MAX_TIMEOUT_S:
            raise UsageError(
                f"{name} must be a positive number of seconds "
                f"({MIN_TIMEOUT_S:g} to {MAX_TIMEOUT_S:g}), got {value:g}"
            )
    fps = options.record_camera_fps
    if fps is not None and not 0 <= fps <= MAX_RECORD_CAMERA_FPS:
        raise UsageError(f"--record-camera-fps must be 0 to {MAX_RECORD_CAMERA_FPS:g}, got {fps:g}")
    if not options.record and (fps is not None or not options.record_audio):
        given = "--record-camera-fps" if fps is not None else "--no-record-audio"
        raise UsageError(f"{given} only applies with --record (or `asimov record`)")
    if options.sim or options.replay or options.manager or options.mode == "udp":
        return  # a manager's answer is checked when it comes (asimov_cli.access.manager)
    if not options.url:
        raise UsageError(
            "no robot to talk to: pass --sim, --robot NAME (a saved robot: `asimov setup`), "
            "--manager URL, or --url/LIVEKIT_URL (or a --profile)"
        )
    scheme = options.url.split("://", 1)[0].lower() if "://" in options.url else ""
    if scheme not in ("ws", "wss", "http", "https"):
        raise UsageError(
            f"--url must start with ws://, wss://, http:// or https://, got {options.url!r}"
        )
    try:
        parts = urllib.parse.urlsplit(options.url)
        host, _port = parts.hostname, parts.port  # .port raises for a bad port
    except ValueError as error:
        raise UsageError(f"--url {options.url!r} is not a valid URL: {error}") from None
    if not host:
        raise UsageError(f"--url {options.url!r} names no host")
    if options.token:
        return
    if options.api_key and not options.api_secret:
        raise UsageError("--api-key needs --api-secret (LIVEKIT_API_SECRET) to mint a token")
    if options.api_secret and not options.api_key:
        raise UsageError("--api-secret needs --api-key (LIVEKIT_API_KEY) to mint a token")
    if not options.api_key:
        raise UsageError(
            f"no credentials for {options.url}: pass --token (LIVEKIT_TOKEN), "
            "or --api-key and --api-secret (LIVEKIT_API_KEY, LIVEKIT_API_SECRET) with --room"
        )
    if not options.room and not options.identity:
        raise UsageError(
            "minting a token needs a room: pass --room (ASIMOV_ROOM), or --identity to find "
            "the robot's room (the key then needs the roomList grant)"
        )


def _text(value: str | float | None) -> str | None:
    return None if value is None else str(value)


def or_default(value: float | None, default: float) -> float:
    """`value` as a float, or `default` when it is None."""
    return default if value is None else float(value)
