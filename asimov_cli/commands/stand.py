"""`asimov stand`: ask the robot to STAND, wait until telemetry reports it and the ramp is over.

STAND is the way out of DAMP (and out of MOVE, back to the stand pose). The
robot ramps to its stand pose over about 2 s; this command returns once that
is over (or the joints are still sooner), so `asimov stand && asimov walk
--vx 0.3` follows the maker's recommended sequence. The command is sent once,
never repeated (facts §3); the exit code says whether the robot got there:
0 reached, 3 not reported in time.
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


def register(app: typer.Typer) -> None:
    """Add `stand` to the root app."""
    app.command("stand")(stand)


def stand(
    ctx: typer.Context,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout", min=0.001, metavar="S", help="Seconds to wait for STAND to be reported."
        ),
    ] = 10.0,
    no_wait: Annotated[
        bool,
        typer.Option("--no-wait", help="Send the command and exit without waiting for anything."),
    ] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result as one JSON object.")
    ] = False,
) -> None:
    """Send STAND once; wait until the robot reports STAND and its ~2 s stand ramp is over."""
    conn = connection_options(ctx, sends_commands=True)
    run_motion(_stand(conn, timeout, no_wait, as_json))


async def _stand(conn: ConnectionOptions, timeout: float, no_wait: bool, as_json: bool) -> None:
    from asimov_cli.model.modes import RobotMode
    from asimov_cli.motion.modes import wait_until_settled
    from asimov_cli.wire import codec

    settled = None
    async with open_session(conn) as robot:
        # The robot must be there (and its state known) before anything is sent;
        # --timeout is only for the STAND confirmation.
        before = await robot.wait_for_telemetry(conn.discovery_timeout)
        sent = await robot.send(codec.mode("STAND"))
        protocol = str(robot.protocol)
        reached = None if no_wait else await robot.wait_for_mode(RobotMode.STAND, timeout)
        if reached is not None:
            settled = await wait_until_settled(robot)
    result = {
        "sent": "MODE_STAND",
        "sequence": sent.sequence,
        "mode_before": str(before.mode),
        "mode": str(reached.mode) if reached is not None else None,
        "settled_after_s": round(settled.after_s, 2) if settled is not None else None,
        "joints_still": settled.joints_still if settled is not None else None,
        "protocol": protocol,
    }
    if as_json:
        write_line(json.dumps(result, separators=(",", ":")))
    elif reached is None or settled is None:
        write_line(f"STAND sent (seq {sent.sequence}); not waiting; {protocol} protocol")
    else:
        how = "joints still" if settled.joints_still else "stand ramp time over"
        write_line(
            f"robot is in STAND (was {before.mode}; seq {sent.sequence}); "
            f"settled after {settled.after_s:.1f} s ({how}); {protocol} protocol"
        )
