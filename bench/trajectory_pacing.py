"""Benchmark: how evenly `play-trajectory` paces a 10 s trajectory at 50 Hz.

The real streamer (asimov_cli.motion.trajectory_stream.play) plays a 10 s,
two-arm trajectory to the in-process simulated robot over the in-process link,
the same path `asimov --sim play-trajectory` takes. It reports:

- jitter: each message's send time minus its planned time (i / rate), p50/p99/max;
- the largest gap between two messages as the robot received them (the robot
  auto-DAMPs after 200 ms without one);
- drift: when the last segment went out, against the plan's last tick.

The last line printed is machine-readable:

    jitter_p99_ms=… max_gap_ms=… drift_ms=…

Targets (issue 6): jitter p99 ≤ 2 ms, max gap ≤ 40 ms, drift ≤ 5 ms.
Run: python bench/trajectory_pacing.py [--seconds 10] [--rate 50]
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import math
import statistics
import tempfile
from pathlib import Path

from asimov_cli.motion.ending import MotionResult, Sent
from asimov_cli.motion.trajectory_file import load_trajectory
from asimov_cli.motion.trajectory_speed import Interp
from asimov_cli.motion.trajectory_stream import PlayOptions, plan_from_robot, play
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink


def trajectory_csv(seconds: float) -> str:
    """Both arms swinging slowly, one keyframe per second."""
    rows = ["t,L_Shoulder_Pitch,R_Shoulder_Pitch,L_Elbow,R_Elbow"]
    for k in range(int(seconds) + 1):
        swing = 0.3 * math.sin(k * math.pi / 2)
        rows.append(f"{k:.1f},{swing:.3f},{-swing:.3f},{0.5 + swing:.3f},{-0.5 - swing:.3f}")
    return "\n".join(rows) + "\n"


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


async def measure(seconds: float, rate: float) -> tuple[list[float], list[float], float, int]:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "swing.csv"
        path.write_text(trajectory_csv(seconds))
        keyframes = load_trajectory(path)
    link = InProcessLink()
    robot = SimRobot(SimConfig())
    sends: list[float] = []
    options = PlayOptions(rate, Interp.MINJERK, 0.5)
    async with SimRunner(robot, link.robot), RobotSession(link.client) as session:
        plan = await plan_from_robot(session, keyframes, options, 10.0)

        def on_send(sent: Sent) -> None:
            if not sent.final:
                sends.append(sent.elapsed_s)

        await play(session, plan, hold=False, on_send=on_send, result=MotionResult())
        await asyncio.sleep(0.1)
    jitter = [abs(t - i / rate) * 1000 for i, t in enumerate(sends)]
    received = [c.received_us for c in robot.commands if c.kind == "trajectory"]
    gaps = [(b - a) / 1000 for a, b in itertools.pairwise(received)]
    drift = (sends[-1] - (len(sends) - 1) / rate) * 1000
    return jitter, gaps, drift, plan.segment_count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=50.0)
    args = parser.parse_args()
    jitter, gaps, drift, count = asyncio.run(measure(args.seconds, args.rate))
    print(f"segments sent: {len(jitter)} of {count} planned at {args.rate:g} Hz")
    print(
        f"send jitter: p50 {statistics.median(jitter):.3f} ms, "
        f"p99 {percentile(jitter, 0.99):.3f} ms, max {max(jitter):.3f} ms"
    )
    print(
        f"gap between messages at the robot: max {max(gaps):.3f} ms (nominal {1000 / args.rate:g})"
    )
    print(f"drift of the last segment from the plan: {drift:+.3f} ms")
    print(
        f"jitter_p99_ms={percentile(jitter, 0.99):.3f} max_gap_ms={max(gaps):.3f} "
        f"drift_ms={abs(drift):.3f}"
    )


if __name__ == "__main__":
    main()
