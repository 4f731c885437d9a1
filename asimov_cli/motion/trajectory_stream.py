"""Playing a trajectory plan: one PD target per message, paced on a monotonic clock, then STAND.

A trajectory is a *session* on the robot (facts §3, "Robot Control"): the
first packet puts it in MOVE/TRAJECTORY with no balance loop, and when
packets stop for 200 ms it auto-DAMPs, so a standing robot collapses. Hence:

- the stream never pauses: message i goes out at start + i / rate, each a
  TrajectoryRequest with one JointSegment held for 1 / rate s; a late tick is
  sent at once (never skipped: skipping would be a jump);
- every way out of a session that has begun sends ModeCommand(STAND) at once,
  the maker's way back from MOVE: the end of the plan (after `hold` keeps
  streaming the final pose until cancelled), Ctrl-C, SIGTERM, an error, stale
  telemetry, an interrupted link or `asimov stop`. Never DAMP, and never just
  falling silent: a STAND that cannot be delivered is reported. The exceptions:
  when the robot went to DAMP during the trajectory (a fall, a fault), or
  another client's `asimov damp` said it sent DAMP, the stream stops and no
  STAND follows, which would stiffen and lift a robot that has just collapsed.
  A DAMP nobody announced can be undone by the next packet before telemetry
  reports it (the firmware starts a session from DAMP): see docs/safety.md;
- before anything is sent the robot's state is checked: DAMP is refused unless
  `from_damp` (PD then engages on a limp robot, from its measured pose), MOVE
  is refused (a walk or another trajectory owns the robot).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from asimov_cli.model.joints import JOINT_COUNT
from asimov_cli.model.modes import RobotMode
from asimov_cli.motion.ending import MotionResult, SendLog, Sent, describe_ending, send_final
from asimov_cli.motion.guard import MotionGuard
from asimov_cli.motion.limits import TRAJECTORY_MAX_RATE_HZ, TRAJECTORY_MIN_RATE_HZ
from asimov_cli.motion.trajectory_file import Keyframes
from asimov_cli.motion.trajectory_plan import TrajectoryPlan, plan_trajectory
from asimov_cli.motion.trajectory_speed import Interp
from asimov_cli.session.errors import LinkError, NotReached, UsageError
from asimov_cli.session.session import RobotSession
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

TIMER_LEAD_S = 0.0008
"""How early to ask the event loop to wake: its timers round up to the next millisecond
(epoll), so aiming a little early centres each send on its planned time."""


@dataclass(frozen=True)
class PlayOptions:
    """How to play a file: rate, interpolation, speed fraction, and the start and end rules."""

    rate_hz: float
    interp: Interp
    speed_fraction: float
    hold: bool = False
    from_damp: bool = False

    def __post_init__(self) -> None:
        low, high = TRAJECTORY_MIN_RATE_HZ, TRAJECTORY_MAX_RATE_HZ
        if not low <= self.rate_hz <= high:  # also refuses NaN
            raise UsageError(f"--rate must be within {low:g}..{high:g} Hz, got {self.rate_hz:g}")


def check_start(mode: RobotMode, from_damp: bool) -> None:
    """NotReached (exit 3) for a robot that must not start a trajectory session now."""
    if mode.limp and not from_damp:
        raise NotReached(
            f"the robot is in {mode}: run `asimov stand` first, or pass --from-damp to drive the "
            "limp robot from its measured pose; nothing was sent"
        )
    if mode is RobotMode.MOVE:
        raise NotReached(
            "the robot is in MOVE (walking, or another trajectory): run `asimov stop` and "
            "`asimov stand` first; nothing was sent"
        )


async def plan_from_robot(
    session: RobotSession, keyframes: Keyframes, options: PlayOptions, wait_s: float
) -> TrajectoryPlan:
    """Wait for fresh telemetry, check the mode, and plan from the measured pose."""
    frame = await session.wait_for_telemetry(wait_s)
    if frame.state is not None and frame.mode.limp:
        # The SDK protocol's firmware drops trajectory targets that arrive in DAMP.
        raise NotReached(
            f"the robot is in {frame.mode} and speaks the sdk protocol, which drops trajectory "
            "targets in DAMP (--from-damp cannot help): run `asimov stand` first; nothing was sent"
        )
    check_start(frame.mode, options.from_damp)
    session.check_commandable()
    pose = list(frame.message.joint_pos)
    if len(pose) != JOINT_COUNT:
        raise LinkError(
            f"telemetry carries {len(pose)} joint positions, not {JOINT_COUNT}: "
            "cannot start from the measured pose"
        )
    plan = plan_trajectory(keyframes, pose, options.rate_hz, options.interp, options.speed_fraction)
    session.check_sendable(segment_request(plan, 0))  # what the robot's protocol cannot carry
    return plan


def segment_request(plan: TrajectoryPlan, index: int) -> pb.TrajectoryRequest:
    """The message for segment `index`: one JointSegment held for one tick."""
    segment = codec.joint_segment(
        plan.segments[index].tolist(), plan.kp, plan.kd, duration=plan.segment_duration_s
    )
    return codec.full_trajectory([segment], upper_only=plan.upper_only)


async def play(
    session: RobotSession,
    plan: TrajectoryPlan,
    *,
    hold: bool,
    on_send: Callable[[Sent], None],
    result: MotionResult,
) -> None:
    """Stream `plan` to the robot, then STAND; STAND at once on every other way out."""
    result.protocol = str(session.protocol)
    guard = MotionGuard(session)
    period = plan.segment_duration_s
    count = plan.segment_count
    sent = SendLog(session, on_send, None if hold else count * period)
    attempted = False
    try:
        tick = 0
        while tick < count or hold:
            guard.check()
            attempted = True
            command = await session.send(segment_request(plan, min(tick, count - 1)))
            result.commands += 1
            sent(command)
            tick += 1
            await guard.pause(sent.start + tick * period - time.monotonic() - TIMER_LEAD_S)
        result.reason = "done"
    except BaseException as error:
        result.reason = describe_ending(error)
        result.elapsed_s = sent.elapsed_s
        if attempted and not _limp(guard, result):
            await send_final(session, codec.mode("STAND"), result, sent, cause=error)
        raise
    result.elapsed_s = sent.elapsed_s
    if not _limp(guard, result):
        await send_final(session, codec.mode("STAND"), result, sent, cause=None)


def _limp(guard: MotionGuard, result: MotionResult) -> bool:
    """True (and noted) when the robot went limp during the trajectory: no STAND then.

    The session is over (the robot is in DAMP), and STAND would stiffen, and
    lift, a robot that just fell or faulted: that is the operator's call. So
    after another client's DAMP, whether or not telemetry has reported it yet.
    """
    guard.check_mode()
    if guard.damped_by is not None:
        result.final_skipped = f"{guard.damped_by} during the trajectory"
    elif guard.went_limp:
        result.final_skipped = "the robot went to DAMP during the trajectory"
    return guard.went_limp or guard.damped_by is not None
