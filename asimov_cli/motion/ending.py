"""How a motion ends: the final command (a zero, or STAND), its delivery and confirmation.

Shared by every motion (walk, play-trajectory, the dashboard's teleop): what a
motion sent (`Sent`), how it went (`MotionResult`, filled in as it runs so it is
complete on every way out), and `send_final`, which sends the command that
ends it, retries it until FINAL_DEADLINE_S, lets no cancellation cut it short,
and reports a command that could not be delivered as ZeroNotDelivered. Once it
is sent, telemetry's `applied_cmd` tells whether the robot applied it.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass

from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import LinkHealth, TelemetryFrame
from asimov_cli.motion.limits import FINAL_DEADLINE_S
from asimov_cli.session.errors import AsimovError, LinkError
from asimov_cli.session.session import RobotSession
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

RETRY_S = 0.2
CONFIRM_S = 0.5


class ZeroNotDelivered(LinkError):
    """The zero velocity that ends a motion could not be sent: the robot may still be moving."""


@dataclass(frozen=True)
class Sent:
    """One command a motion sent, for progress and NDJSON output."""

    command: pb.CloudCommand
    elapsed_s: float
    remaining_s: float | None
    mode: RobotMode
    link_age_s: float | None
    final: bool = False


@dataclass
class MotionResult:
    """How a motion went; filled in as it runs, so it is complete on every way out."""

    commands: int = 0
    elapsed_s: float = 0.0
    reason: str = "not started"
    final_sequence: int | None = None
    final_error: str | None = None
    # Whether telemetry's applied_cmd showed the robot applied the final command;
    # None when the robot reports no applied_cmd at all.
    final_confirmed: bool | None = None
    final_sends: int = 0  # more than 1: sent again because the robot had not applied it
    final_skipped: str | None = None  # why no final command was sent, when one was not
    protocol: str | None = None  # the robot's (cloud or sdk), once the session is open


class SendLog:
    """Reports each command a motion sends to `on_send` as a Sent, timed from the motion's start.

    `length_s` is how long the motion is planned to run (None: until stopped),
    from which each Sent's time left is derived.
    """

    def __init__(
        self, session: RobotSession, on_send: Callable[[Sent], None], length_s: float | None
    ) -> None:
        self.session = session
        self.on_send = on_send
        self.length_s = length_s
        self.start = time.monotonic()

    @property
    def elapsed_s(self) -> float:
        """Seconds since the motion started."""
        return time.monotonic() - self.start

    def __call__(self, command: pb.CloudCommand, final: bool = False) -> None:
        elapsed = self.elapsed_s
        remaining = None if self.length_s is None else max(0.0, self.length_s - elapsed)
        latest = self.session.latest
        mode = latest.mode if latest is not None else RobotMode.UNKNOWN
        self.on_send(Sent(command, elapsed, remaining, mode, self.session.age_s, final))


async def confirm_applied(session: RobotSession, sequence: int) -> bool | None:
    """Wait up to CONFIRM_S for telemetry to report `sequence` (or a later one) as applied.

    None when the robot has reported no `applied_cmd` (it may not fill that field);
    False when it does but has not shown this command applied in time (e.g. the
    link went stale, or the robot ignored it).
    """
    latest = session.latest
    if latest is None or not latest.message.HasField("applied_cmd"):
        return None

    def applied(frame: TelemetryFrame) -> bool:
        if not frame.message.HasField("applied_cmd"):
            return False
        seq = frame.message.applied_cmd.seq
        return seq == sequence or codec.serial_ahead(seq, sequence)

    try:
        await session.wait_for(applied, CONFIRM_S, f"command {sequence} applied")
    except AsimovError:
        return False
    return True


def describe_ending(error: BaseException) -> str:
    """A short reason for a motion's summary."""
    if isinstance(error, asyncio.CancelledError | KeyboardInterrupt):
        return "interrupted"
    if isinstance(error, BrokenPipeError):
        return "stdout was closed"
    if isinstance(error, AsimovError):
        return str(error)
    return f"{type(error).__name__}: {error}"


async def send_final(
    session: RobotSession,
    body: codec.CommandBody,
    result: MotionResult,
    sent: Callable[[pb.CloudCommand, bool], None],
    *,
    cause: BaseException | None,
) -> None:
    """Send the command that ends a motion (a zero, or STAND), retrying until FINAL_DEADLINE_S.

    A command the robot reports (applied_cmd) it has not applied within CONFIRM_S
    is sent again, with a new sequence, until it is or the deadline passes.
    Raises ZeroNotDelivered when it could not be sent at all; `cause` (the reason the
    motion ended, if not its normal end) is named in that message and chained.
    A cancellation (Ctrl-C as the motion ends by itself) does not cut the final
    command short: it is delivered first, then the cancellation goes on.
    """
    final = asyncio.ensure_future(_deliver_final(session, body, result, sent, cause))
    cancelled = False
    while True:
        try:
            await asyncio.shield(final)
        except asyncio.CancelledError:
            if final.done():
                raise
            cancelled = True
            continue
        break
    if cancelled:
        raise asyncio.CancelledError


async def _send_again(
    session: RobotSession, sequence: int, result: MotionResult, deadline: float
) -> bool:
    """True when a sent final command should go again; updates `result.final_confirmed`.

    It goes again when the robot reports what it applies, has not applied it, is
    not limp (in DAMP it applies no motion) and there is time left. A "reliable"
    packet sent while the SDK resumes a dropped connection can be lost without an
    error; this repairs such a loss. While telemetry is not fresh the silence may
    be the link's, not the command's: wait (up to the session's `lost_after`) for
    telemetry to come back and look again before deciding, but no longer, so a
    robot that is gone for good does not hold the command up.
    """
    while result.final_confirmed is False and time.monotonic() + RETRY_S < deadline:
        if session.health is LinkHealth.FRESH:
            latest = session.latest
            return latest is not None and not latest.mode.limp
        wait_s = min(session.lost_after, deadline - time.monotonic())
        try:
            await session.wait_for_telemetry(wait_s)
        except AsimovError:
            return False
        result.final_confirmed = await confirm_applied(session, sequence)
    return False


async def _deliver_final(
    session: RobotSession,
    body: codec.CommandBody,
    result: MotionResult,
    sent: Callable[[pb.CloudCommand, bool], None],
    cause: BaseException | None,
) -> None:
    deadline = time.monotonic() + FINAL_DEADLINE_S
    last_error = "not attempted"
    while True:
        try:
            async with asyncio.timeout(max(0.01, deadline - time.monotonic())):
                command = await session.send(body)
        except (AsimovError, TimeoutError, OSError) as error:
            last_error = str(error) or type(error).__name__
            if session.is_lost or time.monotonic() + RETRY_S >= deadline:
                break
            await asyncio.sleep(RETRY_S)
            continue
        result.final_sequence = command.sequence
        result.final_sends += 1
        sent(command, True)
        result.final_confirmed = await confirm_applied(session, command.sequence)
        if not await _send_again(session, command.sequence, result, deadline):
            return
    what = "zero velocity" if isinstance(body, pb.VelocityCommand) else "STAND"
    result.final_error = last_error
    ended = f"{result.reason}; " if cause is not None else ""
    raise ZeroNotDelivered(
        f"{ended}the final {what} could not be delivered within {FINAL_DEADLINE_S:g} s "
        f"({last_error}): the robot may still be moving"
    ) from cause
