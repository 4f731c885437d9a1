"""The UDP lane: bare RobotCommands to the edge, bare RobotStates from it, on the robot's LAN.

    transport = UdpTransport("10.0.0.5")
    async with RobotSession(transport) as robot:
        ...

`open` resolves HOST once (IPv4), asks its version (robot_version.py) before
any UDP socket exists, then binds the state port (8851; `LaneBusy` when
another process holds it), makes the command socket and waits for the first
RobotState of 25 joints from HOST (`RobotNotFound` when none comes within the
discovery timeout: the edge sends state to one address only, its
`udp-state-host`). A send-only transport (`receives_state=False`, `asimov
stop` beside a running dashboard) binds nothing and waits for nothing.

Commands go out on a second socket, connected to HOST's command port: its
source port is any, since the edge sends state to the state port whoever
commands it, and the kernel's choice of its local address is "this machine's
address toward HOST", the one the user sets as `udp-state-host`. A datagram
from any address but HOST's is dropped (counted in `dropped_wrong_source`)
before anything reads it; everything else goes to the session, which drops
what does not decode, wrong joint counts, old and duplicate frames. UDP is
unauthenticated: anyone on the LAN can command the robot.

A stop notice (`asimov stop`) has no room to go to on this lane, and the one
asimov that may be driving from this machine is the one holding the state
port. So a send-only transport sends the notice as a datagram to this
machine's state port (`NOTICE_PREFIX`, the topic, the payload), and the
holder takes it as a notice when it comes from a loopback address. Only the
stop topic is read; anything else is any other datagram (from HOST or not).
"""

from __future__ import annotations

import asyncio
import errno
import ipaddress
import logging
import socket
from typing import Any

from asimov_cli.model.waits import wait_for
from asimov_cli.session import sdk
from asimov_cli.session.errors import LaneBusy, LinkError, RobotNotFound
from asimov_cli.session.notices import MAX_NOTICE_BYTES, STOP_TOPIC
from asimov_cli.session.transport import Transport, TransportSink
from asimov_cli.transports.robot_version import (
    RobotVersion,
    check_supported,
    fetch_robot_version,
)
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire.protocols import WireProtocol
from asimov_cli.wire.udp_lane import COMMAND_PORT, STATE_PORT, VERSION_PORT

log = logging.getLogger(__name__)

NOTICE_PREFIX = b"asimov.notice\n"
"""How a notice on the state port starts: never a RobotState (whose field 12 is not fixed64)."""
NOTICE_SENDER = "asimov stop on this machine"


class UdpTransport(Transport):
    """The client side of the UDP lane to the robot at `host` (see the module docstring)."""

    def __init__(
        self,
        host: str,
        *,
        command_port: int = COMMAND_PORT,
        state_port: int = STATE_PORT,
        state_bind: str = "0.0.0.0",
        version_port: int = VERSION_PORT,
        version_timeout: float = 5.0,
        discovery_timeout: float = 5.0,
        allow_unsupported: bool = False,
        receives_state: bool = True,
    ) -> None:
        self.host = host
        self.command_port = command_port
        self.state_port = state_port
        self.state_bind = state_bind
        self.version_port = version_port
        self.version_timeout = version_timeout
        self.discovery_timeout = discovery_timeout
        self.allow_unsupported = allow_unsupported
        self._receives_state = receives_state
        self.address: str | None = None  # HOST's IPv4 address, resolved once in open
        self.version: RobotVersion | None = None
        self.dropped_wrong_source = 0
        self.state_datagrams = 0  # from HOST, before the session reads them
        self._sink: TransportSink | None = None
        self._state: asyncio.DatagramTransport | None = None
        self._command: socket.socket | None = None
        self._first_state = asyncio.Event()

    # ------------------------------------------------------------ lifecycle
    async def open(self, sink: TransportSink) -> None:
        """Resolve, pass the version gate, open the sockets, wait for the first state."""
        self._first_state = asyncio.Event()
        self.address = await self._resolve()
        self.version = await fetch_robot_version(
            self.host, self.version_port, timeout=self.version_timeout, address=self.address
        )
        check_supported(self.version, allow_unsupported=self.allow_unsupported)
        self._sink = sink
        try:
            if self._receives_state:
                await self._bind_state()
            self._command = self._command_socket(self.address)
            if self._receives_state:
                await self._wait_for_first_state()
        except BaseException:
            await self.close()
            raise

    async def _resolve(self) -> str:
        loop = asyncio.get_running_loop()
        try:
            infos = await loop.getaddrinfo(
                self.host, None, family=socket.AF_INET, type=socket.SOCK_DGRAM
            )
        except OSError as exc:
            raise LinkError(
                f"cannot resolve {self.host} to an IPv4 address ({exc.strerror or exc}): "
                "nothing was sent"
            ) from None
        return str(infos[0][4][0])

    async def _bind_state(self) -> None:
        loop = asyncio.get_running_loop()
        try:
            self._state, _ = await loop.create_datagram_endpoint(
                lambda: _StateProtocol(self),
                local_addr=(self.state_bind, self.state_port),
                family=socket.AF_INET,
            )
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise LaneBusy(
                    f"UDP port {self.state_port} on this machine is held by another process "
                    f"(another asimov or the vendor SDK receiving {self.host}'s state): only one "
                    "receives the robot's state; `asimov stop` works beside it"
                ) from None
            raise LinkError(
                f"cannot receive state on UDP {self.state_bind}:{self.state_port} "
                f"({exc.strerror or exc}): nothing was sent"
            ) from None

    def _command_socket(self, address: str) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.setblocking(False)
            sock.connect((address, self.command_port))  # no packet: it picks the route
        except OSError as exc:
            sock.close()
            raise LinkError(
                f"cannot reach {self.host} over UDP ({exc.strerror or exc}): nothing was sent"
            ) from None
        return sock

    async def _wait_for_first_state(self) -> None:
        try:
            await wait_for(self._first_state.wait(), self.discovery_timeout)
        except TimeoutError:
            raise RobotNotFound(self._silence()) from None

    def _silence(self) -> str:
        """Why no state came, and what the user sets in the manager: one line."""
        heard = ""
        if self.state_datagrams:
            heard = (
                f" ({self.state_datagrams} datagram(s) from it were not RobotStates of 25 joints)"
            )
        elif self.dropped_wrong_source:
            heard = (
                f" ({self.dropped_wrong_source} datagram(s) from other addresses were dropped:"
                f" state must come from {self.address})"
            )
        return (
            f"no state from {self.host} within {self.discovery_timeout:g} s{heard}; the edge "
            "sends state only to its udp-state-host: set it to "
            f"{self.local_address() or 'this machine'} (port {self.state_port}) in the "
            "manager's Edge parameters, and check udp-control is on"
        )

    def local_address(self) -> str | None:
        """This machine's address toward HOST (the kernel's choice), once open made its socket."""
        if self._command is None:
            return None
        try:
            return str(self._command.getsockname()[0])
        except OSError:
            return None

    async def close(self) -> None:
        """Close both sockets; safe to call twice and after a failed open."""
        self._sink = None
        state, self._state = self._state, None
        if state is not None:
            closed = state.get_protocol()
            state.close()
            if isinstance(closed, _StateProtocol):
                await closed.wait_closed()  # the socket closes a loop turn later: then it is free
        command, self._command = self._command, None
        if command is not None:
            command.close()

    # -------------------------------------------------------------- traffic
    def on_datagram(self, data: bytes, source: str, received_us: int) -> None:
        """One datagram on the state port: dropped unless from HOST, else to the session.

        A stop notice from this machine (see the module docstring) goes to the
        session as a notice.
        """
        if data.startswith(NOTICE_PREFIX) and _is_loopback(source):
            topic, _, payload = data[len(NOTICE_PREFIX) :].partition(b"\n")
            if topic == STOP_TOPIC.encode() and len(payload) <= MAX_NOTICE_BYTES:
                if self._sink is not None:
                    self._sink.on_notice(STOP_TOPIC, payload, NOTICE_SENDER)
                return
        if source != self.address:
            self.dropped_wrong_source += 1
            return
        self.state_datagrams += 1
        if not self._first_state.is_set() and _is_robot_state(data):
            self._first_state.set()
        if self._sink is not None:
            self._sink.on_telemetry(data, received_us)

    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        """Send one RobotCommand as one datagram; LinkError when the kernel refuses it."""
        sock = self._command
        if sock is None:
            raise LinkError(f"not connected to {self.description}")
        try:
            await asyncio.get_running_loop().sock_sendall(sock, payload)
        except ConnectionRefusedError:
            raise LinkError(
                f"{self.host} refused UDP commands on port {self.command_port} (nothing listens "
                "there): check udp-control is on in the manager's Edge parameters"
            ) from None
        except OSError as exc:
            raise LinkError(
                f"cannot send to {self.host}:{self.command_port} over UDP ({exc.strerror or exc})"
            ) from None

    async def send_notice(self, topic: str, payload: bytes) -> bool:
        """A stop notice to the asimov holding this machine's state port; False when none does.

        Only a send-only transport sends one (the holder is another process);
        the port is held when it cannot be bound here.
        """
        if self._receives_state or topic != STOP_TOPIC or _port_is_free(self.state_port):
            return False
        datagram = NOTICE_PREFIX + topic.encode() + b"\n" + payload
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            try:
                sock.sendto(datagram, ("127.0.0.1", self.state_port))
            except OSError as exc:
                log.info("stop notice to 127.0.0.1:%d not sent: %s", self.state_port, exc)
                return False
        return True

    # ----------------------------------------------------------- properties
    @property
    def description(self) -> str:
        return f"robot at {self.host} over UDP"

    def metadata(self) -> dict[str, str]:
        """The robot's host, ports and version answer (what the gate read)."""
        about = {
            "source": "udp",
            "host": self.host,
            "command_port": str(self.command_port),
        }
        if self.address is not None:
            about["address"] = self.address
        if self._receives_state:
            about["state_port"] = str(self.state_port)
        if self.version is not None:
            about["robot_model"] = self.version.model
            about["robot_os_version"] = self.version.os_version
        return about

    @property
    def protocol(self) -> WireProtocol:
        return WireProtocol.SDK

    @property
    def receives_state(self) -> bool:
        return self._receives_state

    async def system_info(self) -> str | None:
        """The version answer the gate read (robot_model, robot_os_version), None before open."""
        return None if self.version is None else self.version.document


def _is_loopback(source: str) -> bool:
    try:
        return ipaddress.ip_address(source).is_loopback
    except ValueError:
        return False


def _port_is_free(port: int) -> bool:
    """True when nothing on this machine holds UDP `port` (it can be bound here)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def _is_robot_state(data: bytes) -> bool:
    """True when `data` is a RobotState of this robot's 25 joints (the discovery wait's test)."""
    state = robot_io.decode_state(data, codec.DecodeStats())
    return state is not None and not sdk.joint_count_problem(state)


class _StateProtocol(asyncio.DatagramProtocol):
    """Hands each datagram on the state port to the transport, stamped on arrival."""

    def __init__(self, owner: UdpTransport) -> None:
        self._owner = owner
        self._closed = asyncio.get_running_loop().create_future()

    async def wait_closed(self) -> None:
        """Until the socket is closed (a transport closes it on a later loop turn)."""
        await asyncio.shield(self._closed)

    def connection_lost(self, exc: Exception | None) -> None:
        if not self._closed.done():
            self._closed.set_result(None)

    def datagram_received(self, data: bytes, addr: tuple[str | Any, int]) -> None:
        self._owner.on_datagram(data, str(addr[0]), codec.now_us())

    def error_received(self, exc: Exception) -> None:
        # State is lossy: an ICMP error on the receiving socket is not the session's concern.
        log.debug("UDP state socket: %s", exc)
