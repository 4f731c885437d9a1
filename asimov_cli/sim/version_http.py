"""The edge's `GET /api/version`, as `asimov sim --udp` serves it on port 3000.

Before a client of the UDP lane opens a socket it asks the robot which model
and Robot OS it is (facts §7); the answer is a small JSON object,
`{"robot_model": ..., "robot_os_version": ...}`. The simulator answers what it
was told (`--model`, `--os-version`), so a client's version gate can be tested
against an unsupported robot as well as a supported one.

The HTTP is the simulator's strict one (`manager_http`): 200 for `GET` (or
`HEAD`) on the path, 404 for another path, 405 for another method on it, 400
for a malformed request; a request head is at most 8 KiB a line and 64 lines,
a connection that has not sent it within `REQUEST_TIMEOUT_S` is dropped, and
every answer has a Content-Length and `Connection: close`.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from asimov_cli.sim import manager_http as http
from asimov_cli.sim.http_server import OneRequestServer
from asimov_cli.wire.udp_lane import VERSION_PATH

REQUEST_TIMEOUT_S = 5.0
"""How long one connection may take to send its request before it is dropped."""


class VersionEndpoint(OneRequestServer):
    """Answers `GET /api/version` with `model` and `os_version`; `asked` counts the answers.

    `start(host, port)` listens (OSError if it cannot), `close` stops.
    """

    def __init__(self, model: str, os_version: str) -> None:
        self.body = {"robot_model": model, "robot_os_version": os_version}
        self.asked = 0
        super().__init__(self._serve, timeout_s=REQUEST_TIMEOUT_S)

    async def _serve(
        self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter
    ) -> tuple[bytes, bool]:
        try:
            head = await http.read_head(reader)
        except http.HttpError as error:
            return http.answer_bytes(error.status, {"error": error.message}), True
        unread = head.content_length > 0
        if head.path != VERSION_PATH:
            return http.answer_bytes(404, {"error": "not found"}), unread
        if head.method not in ("GET", "HEAD"):
            allow = {"Allow": "GET, HEAD"}
            return http.answer_bytes(405, {"error": f"use GET on {VERSION_PATH}"}, allow), unread
        self.asked += 1
        answer = http.answer_bytes(200, self.body)
        if head.method == "HEAD":
            answer = answer[: answer.index(b"\r\n\r\n") + 4]
        return answer, unread


@asynccontextmanager
async def serve_version(
    bind: str, port: int, model: str, os_version: str
) -> AsyncIterator[VersionEndpoint]:
    """Serve `/api/version` on `bind:port` for the block (OSError if it cannot listen)."""
    endpoint = VersionEndpoint(model, os_version)
    try:
        await endpoint.start(bind, port)
        yield endpoint
    finally:
        await endpoint.close()
