"""`asimov damp`: send DAMP, stop every asimov motion in the room, wait until telemetry reports it.

DAMP makes every actuator compliant: a standing robot collapses (facts §3).
It is not an emergency stop. So in STAND or MOVE (or a mode this client does
not know) the command asks first, on the terminal; `--yes` skips the
question. Without a terminal to ask on and without `--yes` it refuses with
exit 2 and sends nothing. Declining exits 4 and sends nothing.

Another client's trajectory would undo a lone DAMP with its next packet, so
the DAMP goes with a stop notice and a second DAMP (motion/damp.py).
"""

from __future__ import annotations

import json
import sys
from typing import Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import write_line
from asimov_cli.commands.signals import run_motion
from asimov_cli.config import ConnectionOptions


def register(app: typer.Typer) -> None:
    """Add `damp` to the root app."""
    app.command("damp")(damp)


def damp(
    ctx: typer.Context,
    yes: Annotated[
        bool,
        typer.Option("--yes", "-y", help="Do not ask, even if the robot is standing or walking."),
    ] = False,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout", min=0.001, metavar="S", help="Seconds to wait for DAMP to be reported."
        ),
    ] = 10.0,
    no_wait: Annotated[
        bool, typer.Option("--no-wait", help="Send the command and exit without waiting.")
    ] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result as one JSON object.")
    ] = False,
) -> None:
    """Send DAMP (every joint goes limp) and wait until the robot reports DAMP.

    A standing robot collapses: in STAND or MOVE this asks for confirmation
    first (--yes skips it; with no terminal to ask on, --yes is required).
    Every asimov walk or trajectory in the room stops at once, and no STAND
    follows it; 0.3 s later a second DAMP makes sure none of them undid it.
    Exit 0 when DAMP is reported, 3 when not within --timeout, 4 when declined.
    """
    conn = connection_options(ctx, sends_commands=True)
    run_motion(_damp(conn, yes, timeout, no_wait, as_json, sys.stdin.isatty()))


async def _damp(
    conn: ConnectionOptions,
    yes: bool,
    timeout: float,
    no_wait: bool,
    as_json: bool,
    interactive: bool,
) -> None:
    from asimov_cli.model.modes import RobotMode
    from asimov_cli.motion.damp import hold_damp, send_damp
    from asimov_cli.session.errors import Cancelled, UsageError

    async with open_session(conn) as robot:
        before = await robot.wait_for_telemetry(conn.discovery_timeout)
        if not before.mode.limp and not yes:
            risk = (
                f"the robot is in {before.mode}: DAMP makes every joint limp and a standing "
                "robot collapses"
            )
            if not interactive:
                raise UsageError(
                    f"{risk}; pass --yes to confirm (no terminal to ask on); nothing was sent"
                )
            if not await confirm(f"{risk[0].upper()}{risk[1:]}. Send DAMP? [y/N] "):
                raise Cancelled("DAMP not sent")
        sent = await send_damp(robot)
        await hold_damp(robot, sent)
        protocol = str(robot.protocol)
        reached = None if no_wait else await robot.wait_for_mode(RobotMode.DAMP, timeout)
    result = {
        "sent": "MODE_DAMP",
        "sequence": sent.first.sequence,
        "sequences": sent.sequences,
        "notice_sent": sent.told,
        "mode_before": str(before.mode),
        "mode": str(reached.mode) if reached is not None else None,
        "protocol": protocol,
    }
    seq = ", ".join(str(sequence) for sequence in sent.sequences)
    told = "; stop notice sent to the room" if sent.told else ""
    if as_json:
        write_line(json.dumps(result, separators=(",", ":")))
    elif reached is None:
        write_line(f"DAMP sent (seq {seq}); not waiting; {protocol} protocol{told}")
    else:
        write_line(f"robot is in DAMP (was {before.mode}; seq {seq}); {protocol} protocol{told}")


async def confirm(question: str) -> bool:
    """Ask on stderr, read one line from the terminal on stdin; True only for y or yes.

    The line is read when the event loop sees stdin readable, so telemetry keeps
    flowing while the question waits and Ctrl-C still ends the command at once.
    """
    import asyncio

    print(question, end="", file=sys.stderr, flush=True)
    loop = asyncio.get_running_loop()
    answer: asyncio.Future[str] = loop.create_future()
    fd = sys.stdin.fileno()

    def readable() -> None:
        loop.remove_reader(fd)
        if not answer.done():
            answer.set_result(sys.stdin.readline())

    loop.add_reader(fd, readable)
    try:
        line = await answer
    finally:
        loop.remove_reader(fd)
    return line.strip().lower() in ("y", "yes")
