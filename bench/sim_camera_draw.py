"""Benchmark: what one frame of the simulator's camera costs to draw, and its stamp to read.

The simulator draws each frame in its event loop, beside the telemetry tick,
so a frame must cost well under 5 ms (issue 18). This draws frames as the
media loop does (`SimCamera.draw` of a walking robot whose state changes each
frame, then the RGB bytes the link takes), and reads the stamp back as a
latency reader would. Figures are CPU time per frame (`time.process_time`)
over N frames after a warm-up, in milliseconds.

The last line printed is

    draw_ms_p50=… draw_ms_p99=… read_ms_p50=… size=WxH

Run: python bench/sim_camera_draw.py [--frames 2000] [--width 320 --height 240]
"""

from __future__ import annotations

import argparse
import statistics
import time

from asimov_cli.media.stamp import read_stamp
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.sim.camera import SimCamera
from asimov_cli.wire import codec


def percentile(values: list[float], share: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(share * (len(ordered) - 1)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    args = parser.parse_args()

    robot = SimRobot(SimConfig(camera_width=args.width, camera_height=args.height))
    robot.handle_command(
        codec.CommandEncoder().envelope(codec.velocity(vx=0.5)).SerializeToString(), 0
    )
    camera = SimCamera(args.width, args.height)
    draws: list[float] = []
    reads: list[float] = []
    for frame_no in range(-100, args.frames):  # the first 100: warm-up
        robot.step(0.1)  # the body sways as it walks: every frame is a new picture
        started = time.process_time()
        rgb = camera.draw(robot, frame_no, codec.now_us()).tobytes()
        drawn = time.process_time()
        assert len(rgb) == args.width * args.height * 3
        pixels = camera.draw(robot, frame_no, 0)
        read_started = time.process_time()
        stamp = read_stamp(pixels)
        read = time.process_time()
        assert stamp == 0
        if frame_no >= 0:
            draws.append((drawn - started) * 1e3)
            reads.append((read - read_started) * 1e3)
    print(f"frames: {len(draws)}, mean draw {statistics.fmean(draws):.3f} ms")
    print(
        f"draw_ms_p50={percentile(draws, 0.5):.3f} draw_ms_p99={percentile(draws, 0.99):.3f}"
        f" read_ms_p50={percentile(reads, 0.5):.3f} size={args.width}x{args.height}"
    )


if __name__ == "__main__":
    main()
