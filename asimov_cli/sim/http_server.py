"""`OneRequestServer`: the simulator's HTTP listeners, one request and one answer a connection.

The simulated manager (`sim.manager`) and the edge's version endpoint
(`sim.version_http`) both serve this way: a connection brings one request
(`manager_http` reads it strictly), gets one whole answer with
`Connection: close`, and ends. This module owns what they share: listening,
a deadline on each connection, ending every connection on close, and the
polite end of a connection whose input was not all read.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Awaitable, Callable
from types import TracebackType
from typing import Self

from asimov_cli.sim import manager_http as http

Serve = Callable[[asyncio.StreamReader, asyncio.StreamWriter], Awaitable[tuple[bytes, bool]]]
"""Reads one request; returns the whole answer, and whether input may be left unread."""

DISCARD_LIMIT = 1024 * 1024
"""The most bytes read and dropped after an early answer (see `_discard`)."""


class OneRequestServer:
    """Listens on `host:port` and answers each connection once with `serve`.

    A connection that has not had its answer within `timeout_s` is dropped.
    `start` listens, `close` (or leaving `async with`) stops listening and ends
    every connection still open. A server of one endpoint subclasses it.
    """

    def __init__(self, serve: Serve, *, timeout_s: float) -> None:
        self._answer_one = serve
        self.timeout_s = timeout_s
        self._server: asyncio.Server | None = None
        self._connections: set[asyncio.Task[None]] = set()
        self._closing = False

    async def start(self, host: str, port: int) -> tuple[str, int]:
        """Listen on `host:port` (port 0: any free one); the address really bound.

        OSError (e.g. the port is in use) as asyncio raises it.
        """
        self._server = await asyncio.start_server(self._connection, host, port, limit=http.MAX_LINE)
        return self.address

    @property
    def address(self) -> tuple[str, int]:
        """The (host, port) listened on; RuntimeError before `start`."""
        if self._server is None:
            raise RuntimeError("the server is not listening")
        bound = self._server.sockets[0].getsockname()
        return str(bound[0]), int(bound[1])

    async def close(self) -> None:
        """Stop listening and end every connection still open."""
        self._closing = True
        if self._server is not None:
            self._server.close()
        for task in list(self._connections):
            task.cancel()
        await asyncio.gather(*self._connections, return_exceptions=True)
        if self._server is not None:
            await self._server.wait_closed()
            self._server = None

    async def __aenter__(self) -> Self:
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.close()

    async def _connection(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        assert task is not None
        self._connections.add(task)
        try:
            async with asyncio.timeout(self.timeout_s):
                answer, unread = await self._answer_one(reader, writer)
                writer.write(answer)
                await writer.drain()
                if unread:
                    await _discard(reader, writer)
        except (TimeoutError, ConnectionError):
            pass
        except asyncio.CancelledError:
            # Ended by close(). Re-raised, it would be logged by asyncio's stream protocol
            # as an error in a connection callback.
            if not self._closing:
                raise
        finally:
            self._connections.discard(task)
            writer.close()
            with contextlib.suppress(ConnectionError):
                await writer.wait_closed()


async def _discard(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
    """Drop what the client still sends after an answer given before its body was read.

    Closing a socket with unread input makes the kernel reset the connection,
    and the reset can reach the client before it has read the answer. So the
    server says it is done (EOF) and reads what follows, up to a bound.
    """
    if writer.can_write_eof():
        writer.write_eof()
    dropped = 0
    while dropped < DISCARD_LIMIT:
        chunk = await reader.read(64 * 1024)
        if not chunk:
            return
        dropped += len(chunk)
