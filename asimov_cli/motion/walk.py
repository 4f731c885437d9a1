"""Walking: a held velocity re-sent at a steady rate, and a zero on every way out.

`walk()` is the loop behind `asimov walk` (and the dashboard's teleop reuses
its limits and its final zero). It waits for fresh telemetry, refuses a robot
in DAMP before anything is sent, then re-sends the velocity at `rate_hz` on a
monotonic clock for `duration_s` (None: until cancelled). Before every send a
MotionGuard checks for a stop notice, a link interruption and stale telemetry.
Whatever ends the loop (the duration, an error, a cancellation from Ctrl-C or
SIGTERM), a zero velocity follows (motion/ending.py); a zero that cannot be
delivered is reported as ZeroNotDelivered, never hidden.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.ending import MotionResult, SendLog, Sent, describe_ending, send_final
from asimov_cli.motion.guard import MotionGuard
from asimov_cli.motion.limits import (
    SDK_CAP_VX,
    SDK_CAP_VY,
    SDK_CAP_VYAW,
    WALK_MAX_DURATION_S,
    WALK_MAX_RATE_HZ,
    WALK_MIN_RATE_HZ,
)
from asimov_cli.session.errors import NotReached, UsageError
from asimov_cli.session.session import RobotSession
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb


@dataclass(frozen=True)
class SoftLimits:
    """Speed caps below the wire's ranges; walk refuses a velocity above them."""

    vx: float = SDK_CAP_VX
    vy: float = SDK_CAP_VY
    vyaw: float = SDK_CAP_VYAW

    @classmethod
    def from_options(
        cls,
        vx: float | None = None,
        vy: float | None = None,
        vyaw: float | None = None,
        *,
        saved: tuple[float, float, float] | None = None,
    ) -> SoftLimits:
        """The SDK caps, each raised (or lowered) where given; never beyond the wire's range.

        `saved` are a saved robot's limits: they replace the SDK caps, and a
        flag still overrides them.
        """
        chosen = []
        caps = saved or (SDK_CAP_VX, SDK_CAP_VY, SDK_CAP_VYAW)
        for name, value, default, wire in (
            ("--max-vx", vx, min(caps[0], codec.VX_LIMIT), codec.VX_LIMIT),
            ("--max-vy", vy, min(caps[1], codec.VY_LIMIT), codec.VY_LIMIT),
            ("--max-vyaw", vyaw, min(caps[2], codec.VYAW_LIMIT), codec.VYAW_LIMIT),
        ):
            if value is None:
                chosen.append(default)
            elif not 0.0 < value <= wire:  # also refuses NaN
                raise UsageError(f"{name} must be above 0 and at most the wire's {wire:g}")
            else:
                chosen.append(float(value))
        return cls(*chosen)

    def check(self, vx: float, vy: float, vyaw: float) -> pb.VelocityCommand:
        """The VelocityCommand for these values; UsageError names one too fast, and the fix."""
        for name, value, cap, unit in (
            ("vx", vx, self.vx, "m/s"),
            ("vy", vy, self.vy, "m/s"),
            ("vyaw", vyaw, self.vyaw, "rad/s"),
        ):
            if not math.isfinite(value):
                raise UsageError(f"--{name} must be a finite number, got {value}")
            if abs(value) > cap + 1e-9:
                raise UsageError(
                    f"--{name} {value:g} {unit} is above the soft limit {cap:g} {unit}; "
                    f"pass --max-{name} {abs(value):g} to allow it"
                )
        try:
            return codec.velocity(vx, vy, vyaw)
        except codec.CommandError as error:
            raise UsageError(str(error)) from None


def check_pacing(rate_hz: float, duration_s: float | None) -> None:
    """UsageError unless the rate and duration are within walk's documented bounds."""
    if not WALK_MIN_RATE_HZ <= rate_hz <= WALK_MAX_RATE_HZ:
        raise UsageError(
            f"--rate must be within {WALK_MIN_RATE_HZ:g}..{WALK_MAX_RATE_HZ:g} Hz, got {rate_hz:g}"
        )
    if duration_s is not None and not 0.0 < duration_s <= WALK_MAX_DURATION_S:
        raise UsageError(
            f"--duration must be within 0..{WALK_MAX_DURATION_S:g} s, got {duration_s:g} "
            "(use --hold to walk until Ctrl-C)"
        )


def refuse_damp(mode: RobotMode, what: str) -> None:
    """NotReached (exit 3) for a robot in DAMP: it must be stood up first."""
    if mode.limp:
        raise NotReached(f"the robot is in {mode}: run `asimov stand` first; {what} was not sent")


async def walk(
    session: RobotSession,
    velocity: pb.VelocityCommand,
    *,
    rate_hz: float,
    duration_s: float | None,
    wait_s: float,
    on_send: Callable[[Sent], None],
    result: MotionResult,
) -> None:
    """Walk at `velocity` for `duration_s` (None: until cancelled), then send a zero."""
    result.protocol = str(session.protocol)
    frame = await session.wait_for_telemetry(wait_s)
    refuse_damp(frame.mode, "any velocity")
    session.check_commandable()
    guard = MotionGuard(session)
    period = 1.0 / rate_hz
    sent = SendLog(session, on_send, duration_s)
    attempted = False
    try:
        ticks = 0
        while duration_s is None or sent.elapsed_s < duration_s:
            guard.check()
            attempted = True
            command = await session.send(velocity)
            result.commands += 1
            sent(command)
            ticks += 1
            next_at = sent.start + ticks * period
            if duration_s is not None:
                next_at = min(next_at, sent.start + duration_s)
            await guard.pause(next_at - time.monotonic())
        result.reason = "done"
    except BaseException as error:
        result.reason = describe_ending(error)
        result.elapsed_s = sent.elapsed_s
        if attempted:
            await send_final(session, codec.zero_velocity(), result, sent, cause=error)
        raise
    result.elapsed_s = sent.elapsed_s
    await send_final(session, codec.zero_velocity(), result, sent, cause=None)
