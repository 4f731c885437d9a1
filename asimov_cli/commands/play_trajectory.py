"""`asimov play-trajectory FILE`: play joint keyframes, interpolated and streamed, then STAND.

The file is read and checked whole before anything is sent (asimov_cli.motion.
trajectory_file); the plan is made from the robot's measured pose (a ramp to
the first keyframe, never a jump; trajectory_plan); the stream and its safety
rules are asimov_cli.motion.trajectory_stream. This verb parses, opens the
session, runs them and shows progress.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.connection import open_session
from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import user_errors, write_line
from asimov_cli.commands.signals import run_motion
from asimov_cli.config import ConnectionOptions
from asimov_cli.motion import limits
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.motion.ending import Sent
    from asimov_cli.motion.trajectory_file import Keyframes
    from asimov_cli.motion.trajectory_plan import TrajectoryPlan
    from asimov_cli.motion.trajectory_stream import PlayOptions

PLAYBACK = "Playback"
DEFAULT_SPEED_FRACTION = 0.5  # trajectory_speed.DEFAULT_SPEED_FRACTION, without numpy at import


def register(app: typer.Typer) -> None:
    """Add `play-trajectory` to the root app."""
    app.command("play-trajectory")(play_trajectory)


def play_trajectory(
    ctx: typer.Context,
    file: Annotated[
        Path | None,
        typer.Argument(
            metavar="FILE", help="Keyframes: .json or .csv (the format: docs/trajectories.md)."
        ),
    ] = None,
    rate: Annotated[
        float,
        typer.Option(
            "--rate",
            metavar="HZ",
            help=f"Segments per second streamed ({limits.TRAJECTORY_MIN_RATE_HZ:g}.."
            f"{limits.TRAJECTORY_MAX_RATE_HZ:g}).",
            rich_help_panel=PLAYBACK,
        ),
    ] = limits.TRAJECTORY_RATE_HZ,
    interp: Annotated[
        str,
        typer.Option(
            "--interp",
            metavar="linear|minjerk",
            help="Interpolation between keyframes.",
            rich_help_panel=PLAYBACK,
        ),
    ] = "minjerk",
    speed_fraction: Annotated[
        float,
        typer.Option(
            "--speed-fraction",
            metavar="F",
            help="Largest allowed share of each joint's published velocity limit (0..1].",
            rich_help_panel=PLAYBACK,
        ),
    ] = DEFAULT_SPEED_FRACTION,
    upper_only: Annotated[
        bool,
        typer.Option(
            "--upper-only", help="Upper body only (sets upper_only; the file names no leg joint)."
        ),
    ] = False,
    hold: Annotated[
        bool,
        typer.Option("--hold", help="Keep streaming the final pose until Ctrl-C, then STAND."),
    ] = False,
    from_damp: Annotated[
        bool,
        typer.Option(
            "--from-damp",
            help="Allow starting on a robot in DAMP: PD engages on the limp robot at its "
            "measured pose.",
        ),
    ] = False,
    dry_run: Annotated[
        bool,
        typer.Option("--dry-run", help="Check the file and print the plan; connect to nothing."),
    ] = False,
    stored_id: Annotated[
        str | None,
        typer.Option(
            "--id",
            metavar="ID",
            help="Instead of FILE: play a trajectory stored on the robot (sent once, as given).",
        ),
    ] = None,
    as_json: Annotated[
        bool,
        typer.Option("--json", help="NDJSON: each command sent, then a summary (or the plan)."),
    ] = False,
) -> None:
    """Play joint keyframes from FILE on the robot, then send STAND.

    The whole file is checked first (joints, limits, gains, times, speeds). The
    robot's measured pose is the start: a ramp reaches the first keyframe,
    joints the file does not name hold where they are. Segments stream at
    --rate with no pause (the robot DAMPs 200 ms after the last one); at the
    end, and at once on Ctrl-C, SIGTERM, an error, stale telemetry or `asimov
    stop`, STAND is sent. Ctrl-Z is a stop too: STAND, then exit 148 (no
    trajectory resumes on `fg`). DAMP is never sent. A robot in DAMP is refused
    (exit 3) unless --from-damp; one in MOVE always is.
    """
    from asimov_cli.motion.trajectory_speed import Interp
    from asimov_cli.motion.trajectory_stream import PlayOptions

    with user_errors():
        try:
            method = Interp(interp.strip().lower())
        except ValueError:
            raise UsageError(f"--interp must be linear or minjerk, got {interp!r}") from None
        if stored_id is not None:
            if file is not None or dry_run or hold or from_damp:
                raise UsageError(
                    "--id plays a stored trajectory: give no FILE, --dry-run, "
                    "--hold or --from-damp with it"
                )
            conn = connection_options(ctx, sends_commands=True)
            run_motion(_play_stored(conn, stored_id, upper_only, as_json))
            return
        if file is None:
            raise UsageError("play-trajectory needs a FILE (or --id for a stored trajectory)")
        options = PlayOptions(rate, method, speed_fraction, hold=hold, from_damp=from_damp)
        keyframes = _load(file, upper_only, options, dry_run, as_json)
    if keyframes is None:
        return
    conn = connection_options(ctx, sends_commands=True)
    run_motion(_play(conn, keyframes, options, as_json), suspend_stops=True)


def _load(
    file: Path, upper_only: bool, options: PlayOptions, dry_run: bool, as_json: bool
) -> Keyframes | None:
    """The checked keyframes; for --dry-run, print the plan and return None."""
    from asimov_cli.motion.trajectory_file import load_trajectory
    from asimov_cli.motion.trajectory_plan import plan_trajectory

    keyframes = load_trajectory(file, upper_only=upper_only)
    # Planned without a start pose: checks rate, fraction and every span's speed now.
    plan = plan_trajectory(keyframes, None, options.rate_hz, options.interp, options.speed_fraction)
    if not dry_run:
        return keyframes
    if as_json:
        write_line(json.dumps({"plan": plan.summary()}, separators=(",", ":")))
    else:
        from asimov_cli.commands.trajectory_view import print_plan

        print_plan(plan)
    return None


async def _play(
    conn: ConnectionOptions, keyframes: Keyframes, options: PlayOptions, as_json: bool
) -> None:
    from asimov_cli.commands.motion_output import json_sink, reporting
    from asimov_cli.commands.trajectory_view import TrajectoryProgress, play_summary
    from asimov_cli.motion.ending import MotionResult
    from asimov_cli.motion.trajectory_stream import plan_from_robot, play

    result = MotionResult()
    emit = json_sink(as_json)
    plan: TrajectoryPlan | None = None
    with reporting(result, as_json, lambda: play_summary(plan, result)):
        async with open_session(conn) as robot:
            plan = await plan_from_robot(robot, keyframes, options, conn.discovery_timeout)
            with TrajectoryProgress(plan, options.hold) as progress:

                def on_send(sent: Sent) -> None:
                    emit(sent)
                    progress.update(sent)

                await play(robot, plan, hold=options.hold, on_send=on_send, result=result)


async def _play_stored(
    conn: ConnectionOptions, stored_id: str, upper_only: bool, as_json: bool
) -> None:
    from asimov_cli.motion.trajectory_stream import check_start
    from asimov_cli.wire import codec

    body = codec.stored_trajectory(stored_id, upper_only=upper_only)
    async with open_session(conn) as robot:
        frame = await robot.wait_for_telemetry(conn.discovery_timeout)
        check_start(frame.mode, from_damp=False)
        sent = await robot.send(body)
    if as_json:
        result = {
            "sent": "trajectory",
            "id": stored_id,
            "sequence": sent.sequence,
            "protocol": "cloud",
        }
        write_line(json.dumps(result, separators=(",", ":")))
    else:
        write_line(f"stored trajectory {stored_id!r} requested (seq {sent.sequence})")
