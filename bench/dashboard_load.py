"""Benchmark: CPU and memory of `asimov dashboard` on a simulated robot at 10 Hz and 200 Hz.

The real app (built by `commands.dashboard.build_app`, as the verb builds it,
teleop included) runs under `App.run_test(headless=False)` at 120x40, so its
timers, workers and repaints run as in a terminal; the terminal is a null
driver that takes the ANSI output Textual encodes and throws it away (its
bytes per second are shown). The robot is `SimRobot` + `SimRunner` over the
in-process link, with `SimConfig(telemetry_hz=...)`: a cloud-protocol robot at
10 and 200 Hz, and an SDK robot (RobotState, the UDP lane's 200 Hz) at 200 Hz.

Each rate is measured twice, after a warm-up: the simulator alone (the same
runner, link and RobotSession, read by a bare telemetry reader) and the
dashboard on it. CPU is `time.process_time()` over the window, per wall
second, so it includes the simulator's own cost; the dashboard's share is
the difference. RSS is sampled from /proc/self/statm at 25/50/75/100 % of
each dashboard window (flat: it does not grow); peak RSS is the process's
`ru_maxrss` (MiB). Also shown: repaints per second (about 10 whatever the
rate), the feed's batches, the frames sent, refused by the link's bounded
queue and folded into the board, and the terminal output per second.

The telemetry runs have the camera panel closed (`--no-camera-panel`: nothing
subscribed). The camera run (issue 18) is the 10 Hz robot with the panel open
and a 320x240 camera at 10 fps, drawn in half blocks: the simulator's own
camera when it has one (`SimConfig.camera_fps`), else a bench source that
publishes on the link's robot side a picture in which every cell changes every
frame (a gradient that moves: no two neighbouring cells alike, no colour kept
from the frame before, the most a camera makes the panel draw and send). Its
baseline pushes the same frames to nobody, so the share is the dashboard's.

The last line printed is (the dashboard's share of CPU, peak RSS in MiB)

    cpu_10hz=… cpu_200hz=… cpu_200hz_sdk=… cpu_camera=… rss_mb=…

Targets (issues 7, 15, 17 and 18), checked against the dashboard's share:
cpu_10hz ≤ 0.04, cpu_200hz ≤ 0.25, cpu_200hz_sdk ≤ 0.10 (a 200 Hz robot on the UDP
lane is watched as long as a 10 Hz one), cpu_camera ≤ 0.25; RSS flat over the run.
Runs in about 130 s with defaults.
`--profile S` then profiles S seconds of another run (200 Hz, or
`--profile-hz 10`, `--profile-protocol sdk`) with cProfile and prints the
functions that take the time.

Run: python bench/dashboard_load.py [--seconds 20] [--baseline-seconds 10] [--profile 5]
     [--camera-only] [--profile-camera]
"""

from __future__ import annotations

import argparse
import asyncio
import cProfile
import itertools
import os
import platform
import pstats
import resource
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import textual
from textual.drivers.headless_driver import HeadlessDriver

from asimov_cli.commands.dashboard import build_app
from asimov_cli.motion.walk import SoftLimits
from asimov_cli.session.media import CameraOut
from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot, SimRunner
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.tui.app import DashboardApp
from asimov_cli.tui.thresholds import TempThresholds
from asimov_cli.wire.protocols import WireProtocol

RATES_HZ = (10.0, 200.0)
CLOUD, SDK = WireProtocol.CLOUD, WireProtocol.SDK
RUNS = ((10.0, CLOUD, False), (200.0, CLOUD, False), (200.0, SDK, False), (10.0, CLOUD, True))
TARGETS = {
    (10.0, CLOUD, False): 0.04,  # issue 15: what a watcher pays all day
    (200.0, CLOUD, False): 0.25,
    (200.0, SDK, False): 0.10,  # issue 17: the UDP lane's state rate
    (10.0, CLOUD, True): 0.25,  # issue 18: the camera panel at 320x240, 10 fps
}
FIGURES = ("cpu_10hz", "cpu_200hz", "cpu_200hz_sdk", "cpu_camera")  # one per run
CAMERA = (320, 240, 10.0)  # width, height, fps
SIM_HAS_CAMERA = "camera_fps" in SimConfig.__dataclass_fields__
SIZE = (120, 40)
WARMUP_S = 1.5
FLAT_MB = 2.0  # growth over a window below this counts as flat
PAGE_MB = os.sysconf("SC_PAGE_SIZE") / 2**20


class NullTerminal(HeadlessDriver):
    """A terminal that swallows what Textual writes: the app encodes its output as for a tty."""

    written = 0  # bytes, over every instance

    @property
    def is_headless(self) -> bool:
        """Not headless: Textual renders and encodes every update for the terminal."""
        return False

    def write(self, data: str) -> None:
        """Count what a terminal would have been sent."""
        NullTerminal.written += len(data)


@dataclass
class Window:
    """What one measured window saw: wall and CPU seconds, RSS at each quarter, counts."""

    wall_s: float = 0.0
    cpu_s: float = 0.0
    rss_mb: list[float] = field(default_factory=list)
    counts: dict[str, float] = field(default_factory=dict)

    @property
    def cpu_per_s(self) -> float:
        """CPU seconds per wall second."""
        return self.cpu_s / self.wall_s

    def rate(self, name: str) -> float:
        """A count per wall second."""
        return self.counts.get(name, 0.0) / self.wall_s


def rss_mb() -> float:
    """Resident set size now, in MiB."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * PAGE_MB


async def measure(seconds: float) -> Window:
    """Let the loop run for `seconds`, sampling RSS at each quarter; the window's figures."""
    window = Window()
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for quarter in range(1, 5):
        await asyncio.sleep(max(0.0, wall0 + seconds * quarter / 4 - time.perf_counter()))
        window.rss_mb.append(rss_mb())
    window.wall_s = time.perf_counter() - wall0
    window.cpu_s = time.process_time() - cpu0
    return window


def simulated(
    hz: float, protocol: WireProtocol = WireProtocol.CLOUD, camera: bool = False
) -> tuple[InProcessLink, SimRobot]:
    """A link and a simulated robot speaking `protocol`, publishing telemetry at `hz`.

    Its own camera (once the simulator has one) at CAMERA's size and rate when
    `camera`, and none otherwise.
    """
    settings: dict[str, object] = {}
    if SIM_HAS_CAMERA:
        width, height, fps = CAMERA
        settings = {"camera_fps": fps if camera else 0.0}
        settings |= {"camera_width": width, "camera_height": height}
    config = SimConfig(seed=7, telemetry_hz=hz, error_every_s=5.0, protocol=protocol, **settings)  # type: ignore[arg-type]
    return InProcessLink(protocol), SimRobot(config)


def moving_pictures(count: int = 16) -> list[bytes]:
    """Frames of CAMERA's size in which every half-block cell differs from its neighbours
    and from the frame before."""
    width, height, _ = CAMERA
    y, x = np.mgrid[0:height, 0:width]
    frames = []
    for index in range(count):
        pixels = np.stack(
            [(x * 7 + index * 37) % 256, (y * 5 + index * 53) % 256, (x + y + index * 91) % 256],
            axis=-1,
        ).astype(np.uint8)
        frames.append(pixels.tobytes())
    return frames


async def bench_camera(link: InProcessLink) -> None:
    """Publish CAMERA on the link's robot side until cancelled (when the simulator has none)."""
    width, height, fps = CAMERA
    camera: CameraOut = await link.robot.media.open_camera("camera", width, height)
    pictures = moving_pictures()
    start = time.perf_counter()
    for index in itertools.count():
        camera.push(pictures[index % len(pictures)], width, height)
        await asyncio.sleep(max(0.0, start + (index + 1) / fps - time.perf_counter()))


def camera_source(link: InProcessLink, camera: bool) -> asyncio.Task[None] | None:
    """The bench's camera when the run has one and the simulator does not."""
    if not camera or SIM_HAS_CAMERA:
        return None
    return asyncio.create_task(bench_camera(link))


def link_counts(runner: SimRunner, link: InProcessLink) -> dict[str, float]:
    """Frames the simulator published, and those the link's bounded queue refused."""
    return {"pushed": runner.frames_pushed, "refused": link.dropped_telemetry}


async def sim_alone(
    hz: float, seconds: float, protocol: WireProtocol = WireProtocol.CLOUD, camera: bool = False
) -> Window:
    """The simulator, link and session with one bare telemetry reader: the baseline."""
    link, robot = simulated(hz, protocol, camera)
    frames = 0

    async def read(session: RobotSession) -> None:
        nonlocal frames
        async for _ in session.telemetry():
            frames += 1

    async with SimRunner(robot, link.robot) as runner, RobotSession(link.client) as session:
        await session.wait_for_telemetry(5.0)
        source = camera_source(link, camera)
        reader = asyncio.create_task(read(session))
        await asyncio.sleep(WARMUP_S)
        start, before = frames, link_counts(runner, link)
        window = await measure(seconds)
        after = link_counts(runner, link)
        window.counts = {name: after[name] - before[name] for name in after}
        window.counts["frames"] = frames - start
        reader.cancel()
        if source is not None:
            source.cancel()
    return window


def dashboard_on(session: RobotSession, headless: bool, camera: bool = False) -> DashboardApp:
    """The app as `asimov dashboard` builds it, on a null terminal unless `headless`.

    The camera panel open (half blocks) when `camera`, closed otherwise.
    """
    app = build_app(
        session,
        SoftLimits(),
        TempThresholds(),
        False,
        robot_name="sim",
        camera_panel=camera,
        camera_graphics="halfblock",
    )
    if not headless:
        app.driver_class = NullTerminal
    return app


def counts(app: DashboardApp, runner: SimRunner, link: InProcessLink) -> dict[str, float]:
    """The app's running counters, and the link's."""
    batches = app.feed.batches if app.feed is not None else 0
    return {
        **link_counts(runner, link),
        "repaints": app.repaints,
        "batches": batches,
        "frames": app.board.frames,
        "bytes": NullTerminal.written,
        "camera_in": app.board.camera.frames,
        "camera_drawn": app.camera_panel.drawn if app.camera_panel is not None else 0,
    }


async def dashboard(
    hz: float,
    seconds: float,
    headless: bool,
    profiler: cProfile.Profile | None = None,
    protocol: WireProtocol = WireProtocol.CLOUD,
    camera: bool = False,
) -> Window:
    """The dashboard on the simulator for `seconds` after the warm-up."""
    link, robot = simulated(hz, protocol, camera)
    async with SimRunner(robot, link.robot) as runner, RobotSession(link.client) as session:
        await session.wait_for_telemetry(5.0)
        source = camera_source(link, camera)
        app = dashboard_on(session, headless, camera)
        async with app.run_test(headless=headless, size=SIZE):
            await asyncio.sleep(WARMUP_S)
            before = counts(app, runner, link)
            if profiler is not None:
                profiler.enable()
            window = await measure(seconds)
            if profiler is not None:
                profiler.disable()
            after = counts(app, runner, link)
            window.counts = {name: after[name] - before[name] for name in after}
        if source is not None:
            source.cancel()
    return window


def report(hz: float, protocol: WireProtocol, camera: bool, alone: Window, shown: Window) -> float:
    """Print one run's figures; the dashboard's share of CPU."""
    share = shown.cpu_per_s - alone.cpu_per_s
    target = TARGETS[hz, protocol, camera]
    width, height, fps = CAMERA
    source = "the simulator's" if SIM_HAS_CAMERA else "the bench's"
    with_camera = f", camera {width}x{height} at {fps:g} fps ({source})" if camera else ""
    print(f"{hz:5g} Hz, {protocol} protocol{with_camera}")
    print(
        f"{hz:5g} Hz  sim alone  cpu {alone.cpu_per_s:.3f} s/s, "
        f"{alone.rate('pushed'):.1f} frames/s sent, {alone.rate('frames'):.1f} read"
    )
    print(
        f"{hz:5g} Hz  dashboard  cpu {shown.cpu_per_s:.3f} s/s, share {share:.3f} s/s "
        f"(target {target:g}: {'ok' if share <= target else 'MISSED'})"
    )
    print(
        f"          frames/s: {shown.rate('pushed'):.1f} sent, {shown.rate('frames'):.1f} folded "
        f"({shown.counts['refused']:g} refused by the link); {shown.rate('batches'):.1f} "
        f"batches/s, {shown.rate('repaints'):.1f} repaints/s"
    )
    if camera:
        print(
            f"          camera frames/s: {shown.rate('camera_in'):.1f} received, "
            f"{shown.rate('camera_drawn'):.1f} drawn (half blocks)"
        )
    print(f"          {shown.rate('bytes') / 1000:.1f} kB/s of output to the terminal")
    growth = shown.rss_mb[-1] - shown.rss_mb[0]
    quarters = " ".join(f"{mb:.1f}" for mb in shown.rss_mb)
    flat = "flat" if growth < FLAT_MB else "GROWING"
    print(f"          RSS MiB at 25/50/75/100 %: {quarters} (growth {growth:+.1f}: {flat})")
    return share


def profile(
    hz: float, seconds: float, headless: bool, top: int, protocol: WireProtocol, camera: bool
) -> None:
    """Profile `seconds` of the dashboard at `hz` and print where the time goes."""
    profiler = cProfile.Profile()
    asyncio.run(dashboard(hz, seconds, headless, profiler, protocol, camera))
    print(f"\n--- cProfile, {seconds:g} s at {hz:g} Hz ({protocol}): by own time ---")
    pstats.Stats(profiler, stream=sys.stdout).strip_dirs().sort_stats("tottime").print_stats(top)
    print("--- by cumulative time, asimov_cli and textual only ---")
    by_total = pstats.Stats(profiler, stream=sys.stdout).sort_stats("cumulative")
    by_total.print_stats(r"asimov_cli|textual", top)


def main() -> None:
    """Measure both rates, print each, then the summary line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="dashboard window per rate")
    parser.add_argument(
        "--baseline-seconds", type=float, default=10.0, help="simulator-alone window per rate"
    )
    parser.add_argument(
        "--headless", action="store_true", help="Textual's headless driver (no ANSI encoding)"
    )
    parser.add_argument("--profile", type=float, default=0.0, metavar="S", help="then profile")
    parser.add_argument(
        "--profile-hz", type=float, default=200.0, choices=RATES_HZ, help="rate --profile runs at"
    )
    parser.add_argument(
        "--profile-protocol",
        default="cloud",
        choices=[str(p) for p in WireProtocol],
        help="protocol --profile's robot speaks",
    )
    parser.add_argument(
        "--camera-only", action="store_true", help="only the camera run (cpu_camera)"
    )
    parser.add_argument(
        "--profile-camera", action="store_true", help="--profile the camera run's set-up"
    )
    parser.add_argument("--top", type=int, default=25, help="functions shown by --profile")
    args = parser.parse_args()
    terminal = "headless driver" if args.headless else "null terminal (ANSI encoded, discarded)"
    print(
        f"python {platform.python_version()}, textual {textual.__version__}, "
        f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}; {args.seconds:g} s per rate "
        f"(sim alone {args.baseline_seconds:g} s) after {WARMUP_S:g} s warm-up, "
        f"{SIZE[0]}x{SIZE[1]}, {terminal}"
    )
    shares, sampled = {}, 0.0
    runs = [run for run in RUNS if run[2]] if args.camera_only else RUNS
    for hz, protocol, camera in runs:
        alone = asyncio.run(sim_alone(hz, args.baseline_seconds, protocol, camera))
        shown = asyncio.run(
            dashboard(hz, args.seconds, args.headless, protocol=protocol, camera=camera)
        )
        shares[hz, protocol, camera] = report(hz, protocol, camera, alone, shown)
        sampled = max(sampled, *shown.rss_mb)
    # The kernel updates its high-water mark lazily: a sample can be a little higher.
    peak = max(sampled, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)  # KiB
    print(f"peak RSS {peak:.1f} MiB (the whole process's ru_maxrss, or the highest sample)")
    if args.profile > 0:
        protocol = WireProtocol(args.profile_protocol)
        profile(
            args.profile_hz, args.profile, args.headless, args.top, protocol, args.profile_camera
        )
    names = {run: name for run, name in zip(RUNS, FIGURES, strict=True)}
    figures = " ".join(f"{names[run]}={share:.3f}" for run, share in shares.items())
    print(f"{figures} rss_mb={peak:.1f}")


if __name__ == "__main__":
    main()
