"""Listing a LiveKit project's rooms and their participants through the server API.

This is what `asimov robots` reads: livekit-api's RoomService (`ListRooms`, which
needs the roomList grant, and `ListParticipants`, which needs roomAdmin for the
room), called over HTTP(S) at the server's URL; livekit-api turns a ws(s):// URL
into its http(s):// form itself. With an API key and secret the SDK signs a
token with the right grant for each call; a given token is sent as it is.

The server's answers are returned as they came (protobuf `Room`s and
`ParticipantInfo`s); which participants are robots is the caller's business.
Failures become one clear AsimovError: a missing grant names it.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import warnings
from collections.abc import Awaitable, Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Protocol, TypeVar

import aiohttp
from livekit import api

from asimov_cli.session.errors import AuthError, LinkError, ServerUnreachable

T = TypeVar("T")

CONCURRENT_ROOMS = 8
"""How many rooms' participants are asked for at once."""


@dataclass(frozen=True)
class ServerAccess:
    """Where the server is and how to sign in: a token (used as given), or an API key and secret."""

    url: str
    api_key: str | None = None
    api_secret: str | None = None
    token: str | None = None
    timeout_s: float = 10.0


@dataclass(frozen=True)
class RoomParticipants:
    """One room's name and the participants the server listed in it."""

    room: str
    participants: Sequence[api.ParticipantInfo]


class RoomLister(Protocol):
    """The two RoomService calls this module makes (livekit-api's, or a test's fake)."""

    async def list_rooms(self, list: api.ListRoomsRequest) -> api.ListRoomsResponse: ...

    async def list_participants(
        self,
        list: api.ListParticipantsRequest,
    ) -> api.ListParticipantsResponse: ...


async def list_room_participants(
    access: ServerAccess, room: str | None = None
) -> list[RoomParticipants]:
    """Every open room's participants, sorted by room (only `room`'s, when given).

    Raises AuthError for refused credentials or a missing grant, ServerUnreachable
    when the server does not answer within `access.timeout_s`, LinkError otherwise.
    """
    with _server_errors(access.url, access.timeout_s):
        if access.token:
            client = api.LiveKitAPI.with_token(access.token, access.url)
        else:
            client = api.LiveKitAPI(access.url, access.api_key, access.api_secret)
        async with client:
            with warnings.catch_warnings():
                # Each call signs a token: PyJWT warns about HMAC keys under 32 bytes
                # (`livekit-server --dev`'s is 6). Whether a secret is strong is the server's call.
                warnings.filterwarnings("ignore", message="The HMAC key is")
                return await fetch_room_participants(client.room, access, room)


async def fetch_room_participants(
    service: RoomLister, access: ServerAccess, room: str | None = None
) -> list[RoomParticipants]:
    """`list_room_participants` over an open RoomService (see there); `access` for its URL
    and the time each call may take.

    With `room` only ListParticipants is asked, so a key (or token) with roomAdmin
    for that one room is enough. A room that closed between the two calls is left out.
    """
    if room is not None:
        names = [room]
    else:
        listed = await _call(
            access, "the roomList grant", lambda: service.list_rooms(api.ListRoomsRequest())
        )
        names = sorted({r.name for r in listed.rooms})
    limit = asyncio.Semaphore(CONCURRENT_ROOMS)

    async def participants(name: str) -> RoomParticipants | None:
        request = api.ListParticipantsRequest(room=name)
        async with limit:
            try:
                answer = await _call(
                    access,
                    f"the roomAdmin grant for room {name}",
                    lambda: service.list_participants(request),
                )
            except _RoomGone:
                return None
        return RoomParticipants(name, list(answer.participants))

    try:
        async with asyncio.TaskGroup() as group:  # the first failure cancels the rest
            tasks = [group.create_task(participants(name)) for name in names]
    except BaseExceptionGroup as failed:
        raise failed.exceptions[0] from None
    return [entry for task in tasks if (entry := task.result()) is not None]


class _RoomGone(Exception):
    """The room closed between ListRooms and ListParticipants."""


async def _call(access: ServerAccess, needs: str, request: Callable[[], Awaitable[T]]) -> T:
    """`request()` within the timeout; the server's refusals as AsimovErrors naming `needs`."""
    try:
        # Bounded here: livekit-api 1.2 hands aiohttp `timeout=None` per request,
        # which overrides the session's timeout with none at all.
        async with asyncio.timeout(access.timeout_s):
            return await request()
    except api.ServerError as error:
        raise _refusal(error, access.url, needs) from None


def _refusal(error: api.ServerError, url: str, needs: str) -> Exception:
    code, message = error.code, error.message
    if code == api.ServerErrorCode.NOT_FOUND:
        return _RoomGone()
    # livekit-server answers a missing grant with 401 "permissions denied"; a
    # key it does not know or a bad signature with a bare 401.
    if code == api.ServerErrorCode.PERMISSION_DENIED or "permission" in message.lower():
        return AuthError(
            f"the credentials for {url} lack {needs}: `asimov robots` needs an "
            "API key and secret, or a token with roomList and roomAdmin"
        )
    if error.status in (401, 403) or code == api.ServerErrorCode.UNAUTHENTICATED:
        return AuthError(f"the LiveKit server at {url} refused the API key, secret or token")
    detail = f"{code}: {message}" if message else code
    return LinkError(f"the LiveKit server at {url} answered HTTP {error.status} ({detail})")


@contextlib.contextmanager
def _server_errors(url: str, timeout_s: float) -> Iterator[None]:
    """Network failures as ServerUnreachable, in one line."""
    try:
        yield
    except TimeoutError:
        raise ServerUnreachable(
            f"the LiveKit server at {url} did not answer within {timeout_s:g} s"
        ) from None
    except aiohttp.ClientConnectorError as error:
        code = error.os_error.errno
        reason = os.strerror(code) if code else str(error.os_error)
        raise ServerUnreachable(f"cannot reach the LiveKit server at {url}: {reason}") from None
    except aiohttp.ClientError as error:
        raise ServerUnreachable(
            f"cannot reach the LiveKit server at {url}: {error or type(error).__name__}"
        ) from None
