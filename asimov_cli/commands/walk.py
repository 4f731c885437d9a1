"""`asimov walk`: walk at a velocity for a while, re-sent at 10 Hz, then a zero.

The loop and its safety rules live in asimov_cli.motion.walk; this verb parses,
opens the session, runs it and shows what happened.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.options import connection_options, saved_limits
from asimov_cli.commands.output import user_errors
from asimov_cli.commands.signals import run_motion
from asimov_cli.commands.soft_limit_options import MaxVx, MaxVy, MaxVyaw
from asimov_cli.config import ConnectionOptions
from asimov_cli.motion import limits
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.motion.ending import Sent
    from asimov_cli.wire import edge_cloud_pb2 as pb


def register(app: typer.Typer) -> None:
    """Add `walk` to the root app."""
    app.command("walk")(walk)


def walk(
    ctx: typer.Context,
    vx: Annotated[float, typer.Option("--vx", metavar="M/S", help="Forward (+) / back (-).")] = 0.0,
    vy: Annotated[float, typer.Option("--vy", metavar="M/S", help="Left (+) / right (-).")] = 0.0,
    vyaw: Annotated[
        float, typer.Option("--vyaw", metavar="RAD/S", help="Turn left (+) / right (-).")
    ] = 0.0,
    duration: Annotated[
        float | None,
        typer.Option(
            "--duration",
            "-d",
            metavar="S",
            help=f"Seconds to walk (default {limits.WALK_DURATION_S:g}, "
            f"at most {limits.WALK_MAX_DURATION_S:g}).",
        ),
    ] = None,
    hold: Annotated[
        bool, typer.Option("--hold", help="Walk until Ctrl-C (or a stop), not for a duration.")
    ] = False,
    rate: Annotated[
        float,
        typer.Option(
            "--rate",
            metavar="HZ",
            help=f"Re-send rate ({limits.WALK_MIN_RATE_HZ:g}..{limits.WALK_MAX_RATE_HZ:g} Hz).",
        ),
    ] = limits.WALK_RATE_HZ,
    max_vx: MaxVx = None,
    max_vy: MaxVy = None,
    max_vyaw: MaxVyaw = None,
    as_json: Annotated[
        bool,
        typer.Option("--json", help="NDJSON on stdout: each command sent, then a summary."),
    ] = False,
) -> None:
    """Walk at a velocity, re-sent at --rate, for --duration seconds; then send a zero.

    Waits for fresh telemetry first and refuses a robot in DAMP (exit 3: run
    `asimov stand`). Velocities above the soft limits (the maker's SDK caps:
    0.4 m/s, 0.4 m/s, 0.8 rad/s) are refused unless raised with --max-*. The walk
    ends, with a zero velocity, at the end of the duration (exit 0), on Ctrl-C
    (130), SIGTERM (143) or SIGHUP (129), on Ctrl-Z (148: a suspend is a stop,
    and the command exits rather than waiting for `fg`), when telemetry goes
    stale for 0.5 s or the link is interrupted (1), and when `asimov stop` runs
    anywhere in the room (4). Motion never resumes after a reconnect.
    """
    from asimov_cli.motion import walk as motion

    with user_errors():
        if hold and duration is not None:
            raise UsageError("--hold and --duration cannot be used together")
        seconds = None if hold else (limits.WALK_DURATION_S if duration is None else duration)
        motion.check_pacing(rate, seconds)
        soft = motion.SoftLimits.from_options(max_vx, max_vy, max_vyaw, saved=saved_limits(ctx))
        velocity = soft.check(vx, vy, vyaw)
    conn = connection_options(ctx, sends_commands=True)
    run_motion(_walk(conn, velocity, rate, seconds, as_json), suspend_stops=True)


async def _walk(
    conn: ConnectionOptions,
    velocity: pb.VelocityCommand,
    rate: float,
    seconds: float | None,
    as_json: bool,
) -> None:
    from asimov_cli.commands.motion_output import (
        MotionStatus,
        json_sink,
        reporting,
        walk_line,
        walk_summary,
    )
    from asimov_cli.motion import walk as motion
    from asimov_cli.motion.ending import MotionResult

    result = MotionResult()
    emit = json_sink(as_json)
    with MotionStatus(walk_line) as status:

        def on_send(sent: Sent) -> None:
            emit(sent)
            status.update(sent)

        with reporting(result, as_json, lambda: status.note(walk_summary(velocity, result))):
            async with open_session(conn) as robot:
                await motion.walk(
                    robot,
                    velocity,
                    rate_hz=rate,
                    duration_s=seconds,
                    wait_s=conn.discovery_timeout,
                    on_send=on_send,
                    result=result,
                )
