"""`UdpRobotEndpoint`: the robot's side of the UDP lane, as the edge speaks it on its LAN.

The edge listens for bare `RobotCommand` datagrams on its command port (8850)
and sends one bare `RobotState` per datagram to the one address set as its
`udp-state-host`, on the state port (8851). No envelope, no acks, no sign-in:
UDP is unauthenticated, so every datagram that arrives, from any address, is
handed to the robot (which reads it by the SDK protocol's rules) with its
sender, so a log can say who commanded it.

State leaves from the command socket, so its source address is the one bound
(a client drops datagrams from any other host). Sending never blocks: while
asyncio's buffer is over its high-water mark (64 KiB: the socket could not
take what was sent) a frame is dropped rather than queued, and so is one whose send fails (an
ICMP "port unreachable" from a host with nobody listening is not the edge's
concern). The SDK protocol has no system events: `send_event` drops them.

Standard library only: the UDP-only simulator never loads LiveKit.
"""

from __future__ import annotations

import asyncio
import ipaddress
import logging
import socket
from typing import Any

from asimov_cli.session.errors import LinkError
from asimov_cli.session.transport import CommandHandler, RobotEndpoint
from asimov_cli.wire.codec import now_us
from asimov_cli.wire.udp_lane import COMMAND_PORT, STATE_PORT

log = logging.getLogger(__name__)


def bind_family(bind: str) -> socket.AddressFamily:
    """The address family of `bind`, an IP address; ValueError for anything else."""
    try:
        address = ipaddress.ip_address(bind)
    except ValueError:
        raise ValueError(f"wants an IP address to listen on, got {bind!r}") from None
    return socket.AF_INET6 if address.version == 6 else socket.AF_INET


def resolve_state_address(
    host: str, port: int, family: socket.AddressFamily = socket.AF_INET
) -> tuple[Any, ...]:
    """`host:port` as a socket address of `family` (IPv4 as mapped for IPv6); ValueError."""
    flags = socket.AI_V4MAPPED if family == socket.AF_INET6 else 0
    try:
        found = socket.getaddrinfo(host, port, family, socket.SOCK_DGRAM, 0, flags)
    except (OSError, UnicodeError) as error:
        reason = getattr(error, "strerror", None) or str(error)
        raise ValueError(f"cannot resolve {host!r}: {reason}") from None
    if not found:
        raise ValueError(f"cannot resolve {host!r}")
    return tuple(found[0][4])


def hostport(address: tuple[Any, ...]) -> str:
    """`ip:port` (IPv6 as `[ip]:port`) of a socket address."""
    host, port = str(address[0]), int(address[1])
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


class UdpRobotEndpoint(RobotEndpoint):
    """Listens on `bind:command_port` and sends state to `state_host:state_port`.

    `state_host` is resolved once, when opened. Counters: `commands_received`,
    `frames_sent`, `frames_refused` (the socket's buffer was full) and
    `send_errors`; `last_sender` is the source of the latest command.
    """

    def __init__(
        self,
        *,
        bind: str = "0.0.0.0",
        command_port: int = COMMAND_PORT,
        state_host: str,
        state_port: int = STATE_PORT,
    ) -> None:
        self.bind = bind
        self.command_port = command_port
        self.state_host = state_host
        self.state_port = state_port
        self.state_address: tuple[Any, ...] | None = None
        self.commands_received = 0
        self.frames_sent = 0
        self.frames_refused = 0
        self.send_errors = 0
        self.last_send_error = ""
        self.last_sender = ""
        self._transport: asyncio.DatagramTransport | None = None
        self._on_command: CommandHandler | None = None
        self._paused = False

    @property
    def listening(self) -> tuple[str, int]:
        """The (address, port) the command socket is bound to; RuntimeError before `open`."""
        if self._transport is None:
            raise RuntimeError("the UDP endpoint is not open")
        bound = self._transport.get_extra_info("sockname")
        return str(bound[0]), int(bound[1])

    async def open(self, on_command: CommandHandler) -> None:
        try:
            family = bind_family(self.bind)
            self.state_address = await asyncio.to_thread(
                resolve_state_address, self.state_host, self.state_port, family
            )
        except ValueError as error:
            raise LinkError(f"the UDP state host: {error}") from None
        self._on_command = on_command
        loop = asyncio.get_running_loop()
        try:
            transport, _ = await loop.create_datagram_endpoint(
                lambda: _Protocol(self), local_addr=(self.bind, self.command_port), family=family
            )
        except OSError as error:
            self._on_command = None
            where = hostport((self.bind, self.command_port))
            raise LinkError(
                f"cannot listen for commands on UDP {where}: {error.strerror or error}"
            ) from None
        self._transport = transport

    def push_telemetry(self, payload: bytes) -> bool:
        transport, address = self._transport, self.state_address
        if transport is None or address is None or transport.is_closing():
            self.frames_refused += 1
            return False
        if self._paused:
            self.frames_refused += 1
            return False
        errors = self.send_errors
        # asyncio reports a failing sendto to the protocol's error_received, at once.
        transport.sendto(bytes(payload), address)
        if self.send_errors != errors:
            return False
        self.frames_sent += 1
        return True

    async def send_event(self, payload: bytes) -> None:
        """The SDK protocol has no system events: nothing is sent."""

    async def close(self) -> None:
        self._on_command = None
        transport, self._transport = self._transport, None
        if transport is not None:
            transport.close()

    # ------------------------------------------------------ from the protocol
    def _received(self, data: bytes, address: tuple[Any, ...]) -> None:
        sender = hostport(address)
        self.commands_received += 1
        self.last_sender = sender
        if self._on_command is not None:
            self._on_command(data, now_us(), sender=sender)

    def _send_failed(self, error: Exception) -> None:
        self.send_errors += 1
        self.last_send_error = str(getattr(error, "strerror", None) or error)
        if self.send_errors == 1:
            log.info("UDP state to %s failed: %s", self.state_host, self.last_send_error)

    def _pause(self, paused: bool) -> None:
        self._paused = paused


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, endpoint: UdpRobotEndpoint) -> None:
        self._endpoint = endpoint

    def datagram_received(self, data: bytes, addr: tuple[Any, ...]) -> None:
        self._endpoint._received(data, addr)

    def error_received(self, exc: Exception) -> None:
        self._endpoint._send_failed(exc)

    def pause_writing(self) -> None:
        self._endpoint._pause(True)

    def resume_writing(self) -> None:
        self._endpoint._pause(False)
