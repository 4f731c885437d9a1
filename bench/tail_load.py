"""Benchmark: the CPU of `asimov tail telemetry` (--json and human) on a 200 Hz SDK robot.

Each run is a fresh child process (this file with a hidden `--child`): the
in-process simulator (`SimConfig(protocol=sdk, telemetry_hz=...)`), its link
and a `RobotSession`, read by one of
- `alone`: a bare telemetry reader (the baseline: simulator, link, session);
- `json`: `tail telemetry --json` as the verb runs it (`follow`, its pacing,
  the NDJSON emitter writing to stdout);
- `human`: `tail telemetry`, paced to about 10 lines a second (Rich lines).
The child's stdout is a pipe the parent drains as fast as it can (like
`| jq`), counting lines and, for `--json`, gaps in the printed sequence. CPU
is the child's `getrusage(RUSAGE_SELF)` user + sys over the window (after a
warm-up), per wall second; the verb's share is its run minus `alone`. Also
shown: frames the simulator sent, those the in-process link's 16-frame
queue refused (the session fell behind by 80 ms), and lines printed per
second.

The last line printed is (the verb's CPU share of one core)

    json_200hz=… human_200hz=…

Target: json_200hz ≤ 0.10. Runs in about 40 s with the defaults.

Run: python bench/tail_load.py [--seconds 10] [--hz 200]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import resource
import subprocess
import sys
import threading
import time

from asimov_cli.commands.follow import Gaps, Undecodable, follow
from asimov_cli.commands.tail import _emitter, _telemetry_dict
from asimov_cli.commands.tail_pace import telemetry_pacing
from asimov_cli.commands.tail_view import TelemetryView
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire.protocols import WireProtocol

WARMUP_S = 1.5
MODES = ("alone", "json", "human")
TARGET_JSON = 0.10


def cpu_s() -> float:
    """User + system CPU seconds of this process so far."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


async def read(mode: str, session: RobotSession) -> None:
    """Read the session's telemetry as `mode` does, until cancelled."""
    if mode == "alone":
        async for _ in session.telemetry():
            pass
        return
    as_json = mode == "json"
    view = TelemetryView()
    emit = _emitter(lambda: _telemetry_dict(()), view.line, as_json, False)
    stream = telemetry_pacing(None, as_json, view.observe)(session.telemetry())
    notice = Undecodable(session.telemetry_stats, "telemetry")
    await follow(stream, emit, None, 5.0, Gaps(2.0, 30.0), "telemetry", notice)


async def child_run(mode: str, hz: float, seconds: float) -> dict[str, float]:
    """One mode on the simulator at `hz` for `seconds` after the warm-up; the window's figures."""
    link = InProcessLink(WireProtocol.SDK)
    robot = SimRobot(SimConfig(seed=7, telemetry_hz=hz, protocol=WireProtocol.SDK))
    async with SimRunner(robot, link.robot) as runner, RobotSession(link.client) as session:
        await session.wait_for_telemetry(5.0)
        reader = asyncio.create_task(read(mode, session))
        await asyncio.sleep(WARMUP_S)
        pushed, refused = runner.frames_pushed, link.dropped_telemetry
        wall0, cpu0 = time.perf_counter(), cpu_s()
        await asyncio.sleep(seconds)
        wall, cpu = time.perf_counter() - wall0, cpu_s() - cpu0
        figures = {
            "wall_s": wall,
            "cpu_s": cpu,
            "pushed": runner.frames_pushed - pushed,
            "refused": link.dropped_telemetry - refused,
        }
        reader.cancel()
    return figures


def child(mode: str, hz: float, seconds: float) -> None:
    """Run one mode; its figures as the last line on stderr (stdout is the verb's)."""
    figures = asyncio.run(child_run(mode, hz, seconds))
    sys.stdout.flush()
    print(json.dumps(figures), file=sys.stderr)


def run(mode: str, hz: float, seconds: float) -> dict[str, float]:
    """Run `mode` in a fresh child, draining its stdout; its figures and what it printed."""
    argv = [sys.executable, __file__, "--child", mode, "--hz", str(hz), "--seconds", str(seconds)]
    lines, gaps, last = 0, 0, None
    with subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        errors: list[bytes] = []
        drain = threading.Thread(target=lambda: errors.append(proc.stderr.read()))  # type: ignore[union-attr]
        drain.start()
        for line in proc.stdout:
            lines += 1
            if mode == "json":
                sequence = json.loads(line)["sequence"]
                gaps += last is not None and sequence != last + 1
                last = sequence
        drain.join()
    if proc.returncode != 0:
        sys.exit(f"child {mode} failed ({proc.returncode}):\n{errors[0].decode()}")
    figures: dict[str, float] = json.loads(errors[0].decode().splitlines()[-1])
    return {**figures, "lines": lines, "gaps": gaps}


def main() -> None:
    """Measure each mode, print each, then the summary line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="window per mode")
    parser.add_argument("--hz", type=float, default=200.0, help="the robot's state rate")
    parser.add_argument("--child", default=None, choices=MODES, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        child(args.child, args.hz, args.seconds)
        return
    print(
        f"python {platform.python_version()}, {os.cpu_count()} CPUs, load "
        f"{os.getloadavg()[0]:.2f}; SDK robot at {args.hz:g} Hz, {args.seconds:g} s per mode "
        f"after {WARMUP_S:g} s warm-up"
    )
    results = {mode: run(mode, args.hz, args.seconds) for mode in MODES}
    base = results["alone"]["cpu_s"] / results["alone"]["wall_s"]
    shares = {}
    for mode, figures in results.items():
        per_s = figures["cpu_s"] / figures["wall_s"]
        shares[mode] = per_s - base
        print(
            f"{mode:>5}: cpu {per_s:.3f} s/s (share {shares[mode]:+.3f}), "
            f"{figures['pushed'] / figures['wall_s']:.1f} frames/s sent, "
            f"{figures['refused']:g} refused by the link, {figures['lines']:g} lines printed"
            + (f" ({figures['gaps']:g} sequence gaps)" if mode == "json" else "")
        )
    verdict = "ok" if shares["json"] <= TARGET_JSON else "MISSED"
    print(f"json target {TARGET_JSON:g}: {verdict}")
    print(f"json_{args.hz:g}hz={shares['json']:.3f} human_{args.hz:g}hz={shares['human']:.3f}")


if __name__ == "__main__":
    main()
