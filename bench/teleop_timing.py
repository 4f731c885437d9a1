"""Benchmark: how fast the dashboard's keyboard teleop stops the simulated robot.

The real dashboard app (built by `commands.dashboard.build_app`) runs headless
under `App.run_test()` on the in-process simulated robot. Keys go in with
`App.simulate_key`, which queues a key event as the terminal driver does, so
it takes the path a terminal's keys take (bindings, action, Teleop);
`pilot.press` waits for the screen to settle after each key (60-190 ms here),
too slow for a 33 ms repeat. `--direct` drives a bare `Teleop` instead. Times
are wall clock: a key's when it was pressed, a command's when it reached the
robot (`ReceivedCommand.received_us`). Three cases, `--trials` times each:

- deadman: `w` pressed, then repeated as a terminal does (first repeat after
  0.5 s, then every 33 ms) for `--hold` s, then let go; from the last repeat
  to the zero at the robot. Target (issue 7): within 0.3 s, plus a few ms.
- stop: while driving the same way, space 10 ms after a repeat; from space
  to the zero at the robot. Target: at once (one event-loop turn).
- tap: one press; from the first velocity to the zero at the robot (how
  long a tap moves: TELEOP_TAP_S).

Also shown: key to first velocity, the re-send interval while a key is held
(10 Hz), the zeros per release and the velocities after one (one zero, then
nothing). The last line printed is

    deadman_p95_ms=… stop_p95_ms=… tap_ms=…

(tap_ms is the median.) Runs in about two minutes with defaults.
Run: python bench/teleop_timing.py [--trials 20] [--hold 0.5] [--direct]
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import statistics
import time
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field

from asimov_cli.commands.dashboard import build_app
from asimov_cli.motion.limits import TELEOP_DEADMAN_S, TELEOP_FIRST_REPEAT_S, TELEOP_TAP_S
from asimov_cli.motion.teleop import Teleop
from asimov_cli.motion.walk import SoftLimits
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.sim.record import ReceivedCommand
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.tui.thresholds import TempThresholds
from asimov_cli.wire import codec

Press = Callable[[str], Awaitable[None]]

FIRST_REPEAT_S = 0.5  # a terminal's auto-repeat delay ...
REPEAT_S = 0.033  # ... and interval
SPACE_AFTER_S = 0.010
# After a zero: long enough for anything late to arrive, and for the key to count
# as let go (a key latched by space needs TELEOP_FIRST_REPEAT_S of silence).
SETTLE_S = TELEOP_FIRST_REPEAT_S + 0.2
TIMEOUT_S = 3.0


@dataclass
class Figures:
    """What the trials measured, in ms, and the counts that check their shape."""

    deadman: list[float] = field(default_factory=list)
    stop: list[float] = field(default_factory=list)
    tap: list[float] = field(default_factory=list)
    start: list[float] = field(default_factory=list)  # key to first velocity
    resend: list[float] = field(default_factory=list)  # between velocities while held
    repeat: list[float] = field(default_factory=list)  # between the repeats sent
    zeros: list[int] = field(default_factory=list)  # zeros per release
    resumed: int = 0  # velocities the robot received after a trial's zero


@asynccontextmanager
async def teleop_on_sim(direct: bool) -> AsyncIterator[tuple[Press, SimRobot]]:
    """A way to press keys, and the simulated robot that records what it received."""
    link = InProcessLink()
    robot = SimRobot(SimConfig(seed=3))
    async with SimRunner(robot, link.robot), RobotSession(link.client) as session:
        await session.wait_for_telemetry(5.0)
        if direct:
            teleop = Teleop(session)
            task = asyncio.create_task(teleop.run())

            async def press(key: str) -> None:
                if key == "space":
                    teleop.stop_now()
                else:
                    teleop.press(key)

            try:
                yield press, robot
            finally:
                task.cancel()
                await teleop.close()
        else:
            app = build_app(session, SoftLimits(), TempThresholds(), False, robot_name="sim")

            async def simulate(key: str) -> None:
                app.simulate_key(key)

            async with app.run_test(size=(120, 40)):
                yield simulate, robot


async def press_at(press: Press, key: str, at: float) -> int:
    """Press `key` at monotonic time `at`; the wall-clock µs it was pressed."""
    await asyncio.sleep(max(0.0, at - time.monotonic()))
    pressed = codec.now_us()
    await press(key)
    return pressed


async def hold(press: Press, key: str, hold_s: float) -> list[int]:
    """Hold `key` as a terminal reports it: a press, then repeats; when each was pressed."""
    start = time.monotonic()
    times = [await press_at(press, key, start)]
    for k in range(int(hold_s / REPEAT_S) + 1):
        times.append(await press_at(press, key, start + FIRST_REPEAT_S + k * REPEAT_S))
    return times


def is_zero(received: ReceivedCommand) -> bool:
    """A zero velocity."""
    v = received.command.velocity
    return received.kind == "velocity" and v.vx == v.vy == v.vyaw == 0.0


async def first_zero(robot: SimRobot, mark: int, after_us: int, what: str) -> ReceivedCommand:
    """The first zero the robot received after command `mark` and wall µs `after_us`."""
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        for received in robot.commands[mark:]:
            if is_zero(received) and received.received_us >= after_us:
                return received
        await asyncio.sleep(0.005)
    raise SystemExit(f"{what}: no zero reached the robot within {TIMEOUT_S:g} s")


def note_drive(figures: Figures, robot: SimRobot, mark: int, pressed_us: int) -> None:
    """Key-to-first-velocity, the re-send intervals and the zeros of one trial."""
    received = robot.commands[mark:]
    moving = [c.received_us for c in received if c.kind == "velocity" and not is_zero(c)]
    if moving:
        figures.start.append((moving[0] - pressed_us) / 1000)
    figures.resend += [(b - a) / 1000 for a, b in itertools.pairwise(moving)]
    figures.zeros.append(sum(is_zero(c) for c in received))
    first = next(i for i, c in enumerate(received) if is_zero(c))
    figures.resumed += sum(c.kind == "velocity" and not is_zero(c) for c in received[first:])


async def deadman_trial(press: Press, robot: SimRobot, figures: Figures, hold_s: float) -> None:
    """Hold, let go; from the last repeat to the zero."""
    mark = len(robot.commands)
    times = await hold(press, "w", hold_s)
    zero = await first_zero(robot, mark, times[-1], "deadman")
    figures.deadman.append((zero.received_us - times[-1]) / 1000)
    figures.repeat += [(b - a) / 1000 for a, b in itertools.pairwise(times[1:])]
    await asyncio.sleep(SETTLE_S)
    note_drive(figures, robot, mark, times[0])


async def stop_trial(press: Press, robot: SimRobot, figures: Figures, hold_s: float) -> None:
    """Hold, then space just after a repeat; from space to the zero."""
    mark = len(robot.commands)
    times = await hold(press, "w", hold_s)
    space = await press_at(press, "space", time.monotonic() + SPACE_AFTER_S)
    zero = await first_zero(robot, mark, space, "stop")
    figures.stop.append((zero.received_us - space) / 1000)
    await asyncio.sleep(SETTLE_S)
    note_drive(figures, robot, mark, times[0])


async def tap_trial(press: Press, robot: SimRobot, figures: Figures) -> None:
    """One press; from the first velocity to the zero."""
    mark = len(robot.commands)
    pressed = await press_at(press, "w", time.monotonic())
    zero = await first_zero(robot, mark, pressed, "tap")
    moving = [c for c in robot.commands[mark:] if c.kind == "velocity" and not is_zero(c)]
    figures.tap.append((zero.received_us - moving[0].received_us) / 1000)
    await asyncio.sleep(SETTLE_S)
    note_drive(figures, robot, mark, pressed)


async def measure(trials: int, hold_s: float, direct: bool) -> Figures:
    """Every trial of the three cases, on one simulated robot."""
    figures = Figures()
    async with teleop_on_sim(direct) as (press, robot):
        for _ in range(trials):
            await deadman_trial(press, robot, figures, hold_s)
        for _ in range(trials):
            await stop_trial(press, robot, figures, hold_s)
        for _ in range(trials):
            await tap_trial(press, robot, figures)
    return figures


def percentile(values: list[float], q: float) -> float:
    """The nearest-rank `q` quantile."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def spread(values: list[float]) -> str:
    """min/p50/p95/max in ms."""
    return (
        f"min {min(values):.1f}  p50 {statistics.median(values):.1f}  "
        f"p95 {percentile(values, 0.95):.1f}  max {max(values):.1f} ms"
    )


def main() -> None:
    """Run the trials, print each case, then the summary line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20, help="trials per case")
    parser.add_argument("--hold", type=float, default=0.5, help="seconds of key repeat")
    parser.add_argument("--direct", action="store_true", help="a bare Teleop, without the app")
    args = parser.parse_args()
    started = time.monotonic()
    f = asyncio.run(measure(args.trials, args.hold, args.direct))
    path = "Teleop alone" if args.direct else "the dashboard app (simulate_key)"
    print(f"{args.trials} trials per case through {path}, {args.hold:g} s of repeat")
    deadman_ms = TELEOP_DEADMAN_S * 1000
    print(f"deadman, last repeat to zero: {spread(f.deadman)}  (target {deadman_ms:g} + a few)")
    print(f"stop, space to zero:          {spread(f.stop)}")
    print(f"tap, first velocity to zero:  {spread(f.tap)}  (tap {TELEOP_TAP_S:g} s)")
    print(f"key to first velocity:        {spread(f.start)}")
    print(f"re-send while held:           {spread(f.resend)}")
    print(f"repeats as pressed:           {spread(f.repeat)}")
    print(
        f"zeros per release: {sorted(set(f.zeros))}, velocities after a zero: {f.resumed}; "
        f"{time.monotonic() - started:.0f} s"
    )
    print(
        f"deadman_p95_ms={percentile(f.deadman, 0.95):.1f} "
        f"stop_p95_ms={percentile(f.stop, 0.95):.1f} tap_ms={statistics.median(f.tap):.1f}"
    )


if __name__ == "__main__":
    main()
