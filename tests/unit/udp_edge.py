"""A small robot edge for the UDP lane's tests: real sockets on 127.0.0.1, never 8850/8851.

Import as `import udp_edge` from tests in this folder (pytest puts it on the path).

- `version_server(answer)`: the edge's HTTP endpoint, an asyncio server on a free
  port that answers every request with the raw bytes `answer` (or trickles them).
- `FakeEdge`: the edge's command socket (records every datagram, read back with
  the maker's RobotCommand) and a state sender bound to 127.0.0.1 (or another
  loopback address, for a datagram from the wrong source).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import socket
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import Any

from asimov_protocol.v1 import asimov_command_pb2 as vendor_command
from asimov_protocol.v1 import asimov_common_pb2 as vendor_common
from asimov_protocol.v1 import asimov_state_pb2 as vendor_state

HOST = "127.0.0.1"
OTHER_HOST = "127.0.0.2"  # Linux routes all of 127/8 to lo: a second source address
EPOCH = 0x1234_5678_9ABC
FIRST_STATE_SEQUENCE = 7000
TIMEOUT = 10.0


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nothing held a moment ago (never the lane's own)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((HOST, 0))
        return int(sock.getsockname()[1])


def bound_elsewhere(address: str, avoid: int) -> socket.socket:
    """A UDP socket bound on `address` to any port but `avoid`.

    `avoid` is the client's state port, found free a moment ago: the kernel may
    hand it out again to the edge's own sockets before the client binds it, and
    the client then fails with LaneBusy (it did so once in a CI run).
    """
    held: list[socket.socket] = []
    try:
        while True:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind((address, 0))
            if sock.getsockname()[1] != avoid:
                return sock
            held.append(sock)  # kept while the next bind takes another port
    finally:
        for sock in held:
            sock.close()


def document(model: str = "asimov_1", os_version: str = "0.2.3", **extra: Any) -> bytes:
    """A version answer's body."""
    return json.dumps({"robot_model": model, "robot_os_version": os_version, **extra}).encode()


def http_answer(
    body: bytes, status: str = "200 OK", *, length: bool = True, headers: str = ""
) -> bytes:
    """A whole HTTP/1.1 answer; without `length`, the body ends at the close."""
    head = f"HTTP/1.1 {status}\r\nContent-Type: application/json\r\n{headers}"
    if length:
        head += f"Content-Length: {len(body)}\r\n"
    return f"{head}Connection: close\r\n\r\n".encode() + body


def chunked_answer(body: bytes, chunk: int = 1000) -> bytes:
    """A 200 answer with a chunked body."""
    parts = b"".join(
        b"%x\r\n%s\r\n" % (len(body[i : i + chunk]), body[i : i + chunk])
        for i in range(0, len(body), chunk)
    )
    return (
        b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
        + parts
        + b"0\r\n\r\n"
    )


@dataclass
class VersionServer:
    """What the endpoint answers and what it was asked."""

    answer: bytes
    trickle: bool = False  # one byte every 50 ms, never the end
    port: int = 0
    requests: list[bytes] = field(default_factory=list)

    async def handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            self.requests.append(await reader.readuntil(b"\r\n\r\n"))
            if self.trickle:
                for byte in self.answer:
                    writer.write(bytes([byte]))
                    await writer.drain()
                    await asyncio.sleep(0.05)
            else:
                writer.write(self.answer)
                await writer.drain()
        except (OSError, asyncio.IncompleteReadError):
            pass
        finally:
            writer.close()
            with contextlib.suppress(OSError):
                await writer.wait_closed()


@asynccontextmanager
async def version_server(
    answer: bytes | None = None, *, trickle: bool = False
) -> AsyncIterator[VersionServer]:
    """The edge's `/api/version` on 127.0.0.1, a free port; a supported answer by default."""
    server = VersionServer(answer if answer is not None else http_answer(document()), trickle)
    listening = await asyncio.start_server(server.handle, HOST, 0)
    server.port = listening.sockets[0].getsockname()[1]
    try:
        yield server
    finally:
        listening.close()
        await listening.wait_closed()


class _Recorder(asyncio.DatagramProtocol):
    def __init__(self, into: list[bytes]) -> None:
        self.into = into

    def datagram_received(self, data: bytes, addr: tuple[str | Any, int]) -> None:
        self.into.append(data)


class FakeEdge:
    """The robot's side of the UDP lane: a command socket, a state sender, the version server."""

    def __init__(self, version: VersionServer, state_port: int) -> None:
        self.version = version
        self.state_port = state_port
        self.command_port = 0
        self.payloads: list[bytes] = []
        self.epoch = EPOCH
        self.sequence = FIRST_STATE_SEQUENCE - 1
        self.clock_us = 5_000_000_000
        self._commands: asyncio.DatagramTransport | None = None
        self._senders: dict[str, socket.socket] = {}

    async def start(self) -> None:
        loop = asyncio.get_running_loop()
        self._commands, _ = await loop.create_datagram_endpoint(
            lambda: _Recorder(self.payloads), sock=bound_elsewhere(HOST, self.state_port)
        )
        self.command_port = self._commands.get_extra_info("sockname")[1]

    def close(self) -> None:
        if self._commands is not None:
            self._commands.close()
        for sock in self._senders.values():
            sock.close()

    def commands(self) -> list[vendor_command.RobotCommand]:
        return [vendor_command.RobotCommand.FromString(p) for p in self.payloads]

    def state(self, **fields: Any) -> vendor_state.RobotState:
        """The next RobotState (sequence + 1, clock + 5 ms), built with the maker's class."""
        self.sequence = fields.pop("sequence", self.sequence + 1)
        self.clock_us = fields.pop("timestamp_us", self.clock_us + 5_000)
        return standing_state(self.sequence, self.clock_us, self.epoch, **fields)

    def send_raw(self, payload: bytes, source: str = HOST) -> None:
        """One datagram to the client's state port, from `source`."""
        sender = self._senders.get(source)
        if sender is None:
            sender = bound_elsewhere(source, self.state_port)
            self._senders[source] = sender
        sender.sendto(payload, (HOST, self.state_port))

    def send_state(self, source: str = HOST, **fields: Any) -> vendor_state.RobotState:
        state = self.state(**fields)
        self.send_raw(state.SerializeToString(), source)
        return state

    async def keep_sending(self, period_s: float = 0.01) -> None:
        """States at 100 Hz until cancelled (the lane's 200 Hz, without loading the machine)."""
        while True:
            self.send_state()
            await asyncio.sleep(period_s)


@asynccontextmanager
async def running_edge(
    answer: bytes | None = None, *, state_port: int | None = None
) -> AsyncIterator[FakeEdge]:
    """A running FakeEdge (its version server answers `answer`, supported by default)."""
    async with version_server(answer) as server:
        edge = FakeEdge(server, state_port or free_udp_port())
        await edge.start()
        try:
            yield edge
        finally:
            edge.close()


async def until(predicate: Any) -> None:
    """Wait (up to TIMEOUT) until `predicate()` is true."""
    async with asyncio.timeout(TIMEOUT):
        while not predicate():
            await asyncio.sleep(0.005)


def standing_state(
    sequence: int, clock_us: int, epoch: int, **fields: Any
) -> vendor_state.RobotState:
    """A RobotState of a standing, upright robot of 25 joints (the maker's class); `fields` win."""
    values: dict[str, Any] = {
        "current_mode": vendor_common.CONTROL_MODE_STAND,
        "protocol_version": 1,
        "firmware_epoch_id": epoch,
        "joint_pos": [0.0] * 25,
        "base_quat": [1.0, 0.0, 0.0, 0.0],
        "projected_gravity": [0.0, 0.0, -1.0],
    }
    return vendor_state.RobotState(sequence=sequence, timestamp_us=clock_us, **(values | fields))
