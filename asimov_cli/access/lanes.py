"""How a robot that resolve found is reached: over LiveKit, over UDP, or both (hybrid).

The row of the precedence table that won gives an address (`--udp HOST`,
`MENLO_UDP_HOST`, a saved `udp_host`), a manager, a LiveKit room, or an
address and a manager together. The mode is then `--mode`, else
`MENLO_MODE`, else the saved robot's `mode`, else what the row gave implies:
an address alone is `udp`, an address with a manager `hybrid`, anything else
`livekit` (as the maker's SDK connects). A mode drops what it does not use
(`udp` never signs in at the manager); a mode whose parts are missing is a
usage error that names the missing part, and for a saved robot the entry and
its field.
"""

from __future__ import annotations

import dataclasses
import re
from typing import TYPE_CHECKING

from asimov_cli.access.saved_robot import MODES, SAVE_FLAGS, Mode
from asimov_cli.config import ConnectionFlags, ConnectionOptions
from asimov_cli.session.errors import UsageError
from asimov_cli.wire.protocols import WireProtocol

if TYPE_CHECKING:
    from asimov_cli.access.saved_robot import SavedRobot

PORT_FLAGS = (("udp_command_port", "--udp-command-port"), ("udp_state_port", "--udp-state-port"))
# A host name's labels, or an IPv4 address: anything else is refused before a lookup.
_HOST = re.compile(
    r"(?=.{1,253}$)[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
    r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*\.?"
)


def check_host(text: str, source: str) -> str:
    """`text` as a host name or IPv4 address (stripped); UsageError naming `source` if not one."""
    host = text.strip()
    if not _HOST.fullmatch(host):
        raise UsageError(f"{source}: {host!r} is not a host name or IPv4 address")
    return host


def choose_lane(
    options: ConnectionOptions,
    flags: ConnectionFlags,
    *,
    wanted: str | None,
    wanted_from: str,
    saved: SavedRobot | None = None,
) -> ConnectionOptions:
    """`options` on the lane `wanted` (from `wanted_from`) or the one the row implies.

    `options.udp_host` is the address the winning row gave (None: none). For
    the simulator and a recording the lane flags are refused.
    """
    if options.sim or options.replay:
        _refuse_lane_flags(flags, "--sim" if options.sim else "--replay")
        return options
    host = options.udp_host
    saved_mode = saved.mode if saved is not None else None
    mode = wanted or saved_mode or implied_mode(host, options.manager)
    if mode not in MODES:
        raise UsageError(f"{wanted_from} must be one of {', '.join(MODES)}, got {mode!r}")
    if saved is not None:
        _check_saved(saved, mode)
    if mode == "livekit":
        if host and not (options.manager or options.url or options.token):
            raise UsageError(
                f"mode livekit needs a manager or a LiveKit room, and {options.source} gives "
                f"only an address ({host}): add --manager URL, or use --mode udp"
            )
        _refuse_lane_flags(flags, "mode livekit", address_too=False)
        return dataclasses.replace(options, mode="livekit", udp_host=None)
    if not host:
        raise UsageError(
            f"mode {mode} needs the robot's address on its LAN: --udp HOST (or MENLO_UDP_HOST)"
        )
    if mode == "hybrid" and not options.manager:
        raise UsageError(
            "mode hybrid needs the robot's manager for its room: --manager URL with "
            "--credential or MENLO_CREDENTIAL (or MENLO_MANAGER_URL)"
        )
    if options.protocol is WireProtocol.CLOUD:
        raise UsageError(f"mode {mode} speaks the sdk protocol, not cloud as --protocol says")
    command_port = _port(flags.udp_command_port, "--udp-command-port")
    state_port = _port(flags.udp_state_port, "--udp-state-port")
    lane = dataclasses.replace(
        options,
        mode=mode,
        udp_host=host,
        udp_command_port=command_port or options.udp_command_port,
        udp_state_port=state_port or options.udp_state_port,
        allow_unsupported_robot=flags.allow_unsupported_robot,
    )
    if mode == "udp":  # nothing signs in: the manager and any room are not used
        lane = dataclasses.replace(lane, manager=None, credential=None, label=None, room=None)
    return lane


def implied_mode(udp_host: str | None, manager: str | None) -> Mode:
    """The mode an address and a manager imply: the address alone udp, both hybrid, else livekit."""
    if udp_host:
        return "hybrid" if manager else "udp"
    return "livekit"


def _check_saved(saved: SavedRobot, mode: str) -> None:
    missing = saved.missing(mode)  # type: ignore[arg-type]  # one of MODES, checked
    if missing:
        field = missing[0]
        raise UsageError(
            f"saved robot {saved.name} uses mode {mode}, which needs {field}, and the entry "
            f"has none: `asimov robots add {saved.name} {SAVE_FLAGS[field]}` saves it"
        )


def check_port(value: int, flag: str) -> int:
    """`value` when it is a port number (1 to 65535); UsageError naming `flag` when not."""
    if not 1 <= value <= 65535:
        raise UsageError(f"{flag} must be a port from 1 to 65535, got {value}")
    return value


def _port(value: int | None, flag: str) -> int | None:
    return None if value is None else check_port(value, flag)


def _refuse_lane_flags(flags: ConnectionFlags, where: str, *, address_too: bool = True) -> None:
    lane_flags = ((("udp", "--udp"), ("mode", "--mode")) if address_too else ()) + PORT_FLAGS
    given = [flag for name, flag in lane_flags if getattr(flags, name) is not None]
    if flags.allow_unsupported_robot:
        given.append("--allow-unsupported-robot")
    if given:
        raise UsageError(f"{where} cannot be used with {given[0]}: it is for the UDP lane")
