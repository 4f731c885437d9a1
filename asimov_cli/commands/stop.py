"""`asimov stop`: a zero velocity at once, and a stop notice to every asimov client in the room.

For a second terminal while something else drives. It does not wait for
telemetry (the robot may be frozen or its frames stale) and does not change
the mode. Order: a zero velocity to the robot; the `asimov.stop` notice to the
room, which every asimov motion obeys at once (walk sends its own zero, a
trajectory STAND, each exits 4 naming who stopped it); then, after one walk
period and a little more, a second zero, so that the last velocity the robot
got from any asimov client that was still re-sending is a zero.
"""

from __future__ import annotations

import json
from typing import Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import write_line
from asimov_cli.commands.signals import run_motion
from asimov_cli.config import ConnectionOptions

SECOND_ZERO_AFTER_S = 0.3


def register(app: typer.Typer) -> None:
    """Add `stop` to the root app."""
    app.command("stop")(stop)


def stop(
    ctx: typer.Context,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print what was sent as one JSON object.")
    ] = False,
) -> None:
    """Stop the robot's motion now: a zero velocity, and a stop to every asimov client in the room.

    Works when telemetry is stale or not yet seen. Every asimov walk or
    trajectory in the room stops at once and exits 4 ("stopped by <you>").
    It does not change the mode: use `asimov damp` to go limp.
    """
    conn = connection_options(ctx, sends_commands=True, needs_state=False)
    run_motion(_stop(conn, as_json))


async def _stop(conn: ConnectionOptions, as_json: bool) -> None:
    import asyncio  # asyncio loads when a command runs, not for `asimov --help`

    from asimov_cli.wire import codec

    async with open_session(conn) as robot:
        first = await robot.send(codec.zero_velocity())
        told = await robot.broadcast_stop(first.sequence)
        await asyncio.sleep(SECOND_ZERO_AFTER_S)
        second = await robot.send(codec.zero_velocity())
        where = robot.transport.description
        protocol = str(robot.protocol)
    sequences = [first.sequence, second.sequence]
    if as_json:
        result = {
            "sent": "zero_velocity",
            "sequences": sequences,
            "notice_sent": told,
            "protocol": protocol,
        }
        write_line(json.dumps(result, separators=(",", ":")))
        return
    notice = "stop notice sent to the room" if told else "no other clients to tell"
    write_line(
        f"zero velocity sent to {where} (seq {sequences[0]}, {sequences[1]}); {notice}; "
        f"{protocol} protocol"
    )
