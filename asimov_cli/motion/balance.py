"""Balancing in place: MOVE at zero velocity, the walking policy holding the robot upright.

For a free-standing robot this is how it stands still (the vendor SDK's
`balance()`, its replacement for an old "stop"). A velocity command is how
MOVE is entered (facts §3), and the firmware takes it from STAND only once
armed (asimov_cli.model.arming), so:

- in MOVE, `balance` sends a zero velocity at once;
- in STAND, it first waits (up to `arm_timeout_s`) until the state stream
  shows the robot armed, then sends the zero and waits (up to
  `move_timeout_s`) for MOVE to be reported;
- in any other mode (DAMP, FAULT_DAMP, a mode this client does not know) it
  refuses with NotReached (exit 3): the firmware enters MOVE from STAND only,
  and a velocity in DAMP is dropped.

Nothing that moves is sent before the zero: Ctrl-C, a lost link, DAMP or the
arming timeout while waiting end it with nothing sent. Once the zero went,
every way out sends another (motion/ending.py's `send_final`, as walk ends),
so a command cut short never leaves a velocity behind.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from asimov_cli.model.arming import ArmingWatch
from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.ending import MotionResult, SendLog, Sent, describe_ending, send_final
from asimov_cli.session.errors import NotReached
from asimov_cli.session.session import RobotSession
from asimov_cli.wire import codec

ARM_TIMEOUT_S = 10.0
"""How long balance waits, from STAND, for the robot to be seen armed."""
MOVE_TIMEOUT_S = 5.0
"""How long balance waits for MOVE to be reported once the zero velocity was sent."""


@dataclass
class Balanced:
    """How a balance went; filled in as it runs, so it is complete on every way out."""

    mode_before: RobotMode | None = None
    mode: RobotMode | None = None  # the latest reported when it ended
    armed: bool | None = None
    armed_after_s: float | None = None  # from the start of the wait for arming
    move_after_s: float | None = None  # from the first zero to MOVE reported
    motion: MotionResult = field(default_factory=MotionResult)
    sent: list[Sent] = field(default_factory=list)


def known_armed(mode: RobotMode) -> bool | None:
    """Arming as one frame's mode tells it: True in MOVE, False when limp, None otherwise."""
    if mode is RobotMode.MOVE:
        return True
    return False if mode.limp else None


def refuse_mode(mode: RobotMode) -> None:
    """NotReached (exit 3) unless `mode` is STAND or MOVE; nothing is sent."""
    if mode in (RobotMode.STAND, RobotMode.MOVE):
        return
    if mode.limp:
        raise NotReached(
            f"the robot is in {mode}: the firmware enters MOVE from STAND only; run "
            "`asimov stand` first; nothing was sent"
        )
    raise NotReached(f"the robot reports mode {mode}: not balancing it; nothing was sent")


async def wait_until_armed(session: RobotSession, timeout_s: float) -> float:
    """Seconds until the state stream shows the robot armed (MOVE counts as armed).

    NotReached when it is not within `timeout_s`, or when the robot leaves
    STAND for a limp mode meanwhile; the link's error when it is lost.
    """
    watch = ArmingWatch()
    start = time.monotonic()
    latest = session.latest
    if latest is not None and watch.observe_frame(latest):
        return 0.0
    try:
        async with asyncio.timeout(timeout_s):
            async for frame in session.telemetry():
                if watch.observe_frame(frame):
                    return time.monotonic() - start
                if frame.mode.limp:
                    raise NotReached(
                        f"the robot went to {frame.mode} while waiting for it to arm; "
                        "nothing was sent"
                    )
    except TimeoutError:
        pass
    # The time ran out, or the stream ended (the session closed) without arming.
    seen = session.latest
    now = f"robot mode {seen.mode}" if seen is not None else "no state"
    raise NotReached(
        f"the robot was not armed within {timeout_s:g} s ({now}): the firmware takes MOVE "
        "once STAND has been held upright (gravity z below -0.87) for 0.5 s; check that it "
        "is upright; nothing was sent"
    )


async def balance(
    session: RobotSession,
    outcome: Balanced,
    *,
    arm_timeout_s: float = ARM_TIMEOUT_S,
    move_timeout_s: float = MOVE_TIMEOUT_S,
    on_send: Callable[[Sent], None] | None = None,
    on_arming: Callable[[float], None] | None = None,
) -> None:
    """Put the robot in MOVE at zero velocity (see the module docstring); fills `outcome`.

    `on_send` sees each command sent; `on_arming(timeout_s)` is called as the
    wait for arming begins (from STAND), for a progress line.
    """
    result = outcome.motion
    result.protocol = str(session.protocol)
    frame = session.latest or await session.wait_for_telemetry(session.lost_after)
    outcome.mode_before = outcome.mode = frame.mode
    outcome.armed = known_armed(frame.mode)
    refuse_mode(frame.mode)
    session.check_commandable()

    def sent(item: Sent) -> None:
        outcome.sent.append(item)
        if on_send is not None:
            on_send(item)

    log = SendLog(session, sent, None)
    try:
        if frame.mode is RobotMode.STAND:
            outcome.armed = False
            if on_arming is not None:
                on_arming(arm_timeout_s)
            outcome.armed_after_s = await wait_until_armed(session, arm_timeout_s)
        outcome.armed = True
        zero_at = time.monotonic()
        await send_final(session, codec.zero_velocity(), result, log, cause=None)
        try:
            reached = await session.wait_for_mode(RobotMode.MOVE, move_timeout_s)
        except NotReached as error:
            raise NotReached(
                f"the zero velocity was sent, but {error}: another controller (the manager's "
                "cockpit, a gamepad) may hold the robot"
            ) from None
        if frame.mode is RobotMode.STAND:
            outcome.move_after_s = max(0.0, reached.received_mono - zero_at)
        result.reason = "done"
    except BaseException as error:
        result.reason = describe_ending(error)
        if result.final_sends:  # the zero went: it goes again on every way out
            await send_final(session, codec.zero_velocity(), result, log, cause=error)
        raise
    finally:
        result.commands = len(outcome.sent)
        result.elapsed_s = log.elapsed_s
        latest = session.latest
        outcome.mode = latest.mode if latest is not None else outcome.mode
