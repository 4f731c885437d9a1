"""`asimov balance`: balance in place, in MOVE at zero velocity (the vendor's replacement for stop).

From STAND it waits (up to `--arm-timeout`) until the robot is armed, sends
a zero velocity (which enters MOVE: the walking policy starts and keeps the
robot upright) and waits for MOVE to be reported; the robot starts moving its
legs, so it asks first, on the terminal, as `damp` does (`--yes` skips the
question; with no terminal and no `--yes` it refuses, exit 2, nothing sent;
declining is exit 4). In MOVE a zero velocity goes at once, with no
question: it only ends a walk. In DAMP, FAULT_DAMP or an unknown mode nothing
is sent (exit 3; the vendor's CLI sends its zero anyway and then fails, but a
velocity in DAMP is dropped by the firmware, so there is nothing to gain).
The logic is asimov_cli.motion.balance: nothing moving goes out before the
zero, and every way out after it sends another zero.

`--json` prints one object at the end, once the robot's state was seen, on
every way out: {sent: [...], mode_before, mode, armed, armed_after_s,
move_after_s, final_confirmed, reason, protocol, exit_code}. Exit codes:
0 balancing in MOVE, 3 not armed within `--arm-timeout` (nothing sent) or
MOVE not reported within `--timeout`, 2 no terminal to ask on, 4 declined,
130 Ctrl-C.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.options import connection_options
from asimov_cli.commands.signals import run_motion
from asimov_cli.config import ConnectionOptions

if TYPE_CHECKING:
    from asimov_cli.model.modes import RobotMode
    from asimov_cli.motion.balance import Balanced


def register(app: typer.Typer) -> None:
    """Add `balance` to the root app."""
    app.command("balance")(balance)


def balance(
    ctx: typer.Context,
    yes: Annotated[
        bool,
        typer.Option("--yes", "-y", help="Do not ask before the robot starts balancing."),
    ] = False,
    arm_timeout: Annotated[
        float,
        typer.Option(
            "--arm-timeout",
            min=0.001,
            max=600.0,
            metavar="S",
            help="Seconds to wait, in STAND, for the robot to be armed (nothing is sent before).",
        ),
    ] = 10.0,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout",
            min=0.001,
            max=600.0,
            metavar="S",
            help="Seconds to wait for MOVE to be reported once the zero velocity is sent.",
        ),
    ] = 5.0,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result as one JSON object.")
    ] = False,
) -> None:
    """Balance in place: from STAND wait until armed, then MOVE at zero velocity.

    From STAND the robot starts balancing on its own legs, so this asks first
    (--yes skips it; with no terminal to ask on, --yes is required). In MOVE
    a zero velocity is sent at once. In DAMP or FAULT_DAMP nothing is sent.
    Exit 0 balancing, 3 not armed or MOVE not reported in time, 4 declined.
    """
    conn = connection_options(ctx, sends_commands=True)
    run_motion(_balance(conn, yes, arm_timeout, timeout, as_json, sys.stdin.isatty()))


async def _balance(
    conn: ConnectionOptions,
    yes: bool,
    arm_timeout: float,
    timeout: float,
    as_json: bool,
    interactive: bool,
) -> None:
    from asimov_cli.commands.connection import open_session
    from asimov_cli.model.modes import RobotMode
    from asimov_cli.motion.balance import Balanced, balance, known_armed, refuse_mode

    outcome = Balanced()
    async with open_session(conn) as robot:
        try:
            before = await robot.wait_for_telemetry(conn.discovery_timeout)
            outcome.mode_before = outcome.mode = before.mode
            outcome.armed = known_armed(before.mode)
            outcome.motion.protocol = str(robot.protocol)
            refuse_mode(before.mode)
            robot.check_commandable()
            if before.mode is not RobotMode.MOVE and not yes:  # MOVE: a zero only ends a walk
                await _ask(before.mode, interactive)
            await balance(
                robot,
                outcome,
                arm_timeout_s=arm_timeout,
                move_timeout_s=timeout,
                on_arming=_say_waiting,
            )
        except BaseException as error:
            if outcome.motion.reason == "not started":
                from asimov_cli.motion.ending import describe_ending

                outcome.motion.reason = describe_ending(error)
            if as_json and outcome.mode_before is not None:
                from asimov_cli.commands.signals import exit_code_for

                _print_json(outcome, exit_code_for(error))
            raise
    if as_json:
        _print_json(outcome, 0)
    else:
        _print_human(outcome)


async def _ask(mode: RobotMode, interactive: bool) -> None:
    from asimov_cli.commands.damp import confirm
    from asimov_cli.session.errors import Cancelled, UsageError

    risk = (
        f"the robot is in {mode}: balancing enters MOVE, and the walking policy starts moving "
        "its legs to keep it upright"
    )
    if not interactive:
        raise UsageError(f"{risk}; pass --yes to confirm (no terminal to ask on); nothing was sent")
    if not await confirm(f"{risk[0].upper()}{risk[1:]}. Balance? [y/N] "):
        raise Cancelled("nothing was sent")


def _say_waiting(timeout_s: float) -> None:
    import sys

    print(
        f"waiting up to {timeout_s:g} s for the robot to arm (STAND held upright for 0.5 s)...",
        file=sys.stderr,
        flush=True,
    )


def _print_json(outcome: Balanced, exit_code: int) -> None:
    import json

    from asimov_cli.commands.motion_output import command_record
    from asimov_cli.commands.output import write_line

    result = outcome.motion
    record = {
        "sent": [command_record(item) for item in outcome.sent],
        "mode_before": _text(outcome.mode_before),
        "mode": _text(outcome.mode),
        "armed": outcome.armed,
        "armed_after_s": _seconds(outcome.armed_after_s),
        "move_after_s": _seconds(outcome.move_after_s),
        "final_confirmed": result.final_confirmed,
        "reason": result.reason,
        "protocol": result.protocol,
        "exit_code": exit_code,
    }
    write_line(json.dumps(record, separators=(",", ":")))


def _print_human(outcome: Balanced) -> None:
    from asimov_cli.commands.output import write_line

    sequences = ", ".join(str(item.command.sequence) for item in outcome.sent)
    how = (
        f"armed after {outcome.armed_after_s:.1f} s, " if outcome.armed_after_s is not None else ""
    )
    moved = (
        f"MOVE reported {outcome.move_after_s:.1f} s after the zero; "
        if outcome.move_after_s is not None
        else ""
    )
    write_line(
        f"robot is balancing in {outcome.mode} at zero velocity (was {outcome.mode_before}; "
        f"{how}{moved}seq {sequences}); {outcome.motion.protocol} protocol"
    )


def _text(value: object) -> str | None:
    return None if value is None else str(value)


def _seconds(value: float | None) -> float | None:
    return None if value is None else round(value, 3)
