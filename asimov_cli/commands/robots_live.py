"""`asimov robots live`: the robots in a LiveKit project, found through the server API.

It asks the server (asimov_cli.transports.livekit_rooms) for every room's
participants, the way `lk room list` lists rooms, and shows those that publish
a robot's data track (asimov_cli.commands.robots_view). It needs the server's
URL and credentials, never a room or a robot: the connection options' room
(the global --room, ASIMOV_ROOM, a profile's) and robot are not used; the
verb's own `--room` limits the listing to one room. As for every verb, a token
is used as given when there is one; otherwise the API key and secret sign each
call.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import run_async, user_errors
from asimov_cli.config import validate_connection
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.config import ConnectionOptions
    from asimov_cli.transports.livekit_rooms import RoomParticipants


def live(
    ctx: typer.Context,
    room: Annotated[
        str | None, typer.Option("--room", metavar="ROOM", help="List only this room.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object per robot.")] = False,
) -> None:
    """List the robots in the LiveKit project: room, identity, protocol, since when.

    Needs --url and an API key and secret (or a token) with the roomList and
    roomAdmin grants; no room. A robot publishes the telemetry track (cloud
    protocol) or the state track (sdk).
    """
    options = connection_options(ctx)
    with user_errors():
        check_credentials(options)
        if room is not None and not room.strip():
            raise UsageError("--room needs a room name")
    rooms = run_async(_list(options, room))

    import time

    from asimov_cli.commands.robots_view import find_robots, searched_rooms, show_robots

    searched = f"room {room}" if room is not None else searched_rooms(len(rooms))
    show_robots(find_robots(rooms), searched, as_json=as_json, now_ms=time.time_ns() // 1_000_000)


def check_credentials(options: ConnectionOptions) -> None:
    """UsageError unless `options` name a LiveKit server and a way to sign in to its API."""
    if options.sim or options.replay:
        given = "--sim" if options.sim else "--replay"
        raise UsageError(
            f"`asimov robots live` asks a LiveKit server for its rooms; {given} has none"
        )
    if options.record:
        raise UsageError(
            "`asimov robots live` opens no robot session: there is nothing to --record"
        )
    if not options.url:
        raise UsageError(
            "`asimov robots live` needs the LiveKit server: pass --url (LIVEKIT_URL) or a --profile"
        )
    # The URL and the timeouts only (a stand-in token skips the room checks); credentials next.
    validate_connection(dataclasses.replace(options, token="-"))
    if options.token:
        return
    if bool(options.api_key) != bool(options.api_secret):
        missing = (
            "--api-secret (LIVEKIT_API_SECRET)"
            if options.api_key
            else "--api-key (LIVEKIT_API_KEY)"
        )
        raise UsageError(f"`asimov robots live` needs {missing} too")
    if not options.api_key:
        raise UsageError(
            f"no credentials for {options.url}: pass --api-key and --api-secret "
            "(LIVEKIT_API_KEY, LIVEKIT_API_SECRET), or --token (LIVEKIT_TOKEN)"
        )


async def _list(options: ConnectionOptions, room: str | None) -> list[RoomParticipants]:
    from asimov_cli.transports.livekit_rooms import ServerAccess, list_room_participants

    assert options.url is not None  # check_credentials made sure
    access = ServerAccess(
        url=options.url,
        api_key=options.api_key,
        api_secret=options.api_secret,
        token=options.token,
        timeout_s=options.connect_timeout,
    )
    return await list_room_participants(access, room)
