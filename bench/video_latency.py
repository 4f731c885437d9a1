"""The camera over a real LiveKit server: capture-to-client latency, frame rate, and `asimov photo`.

    sudo .venv/bin/python bench/video_latency.py [--seconds 20] [--photos 5]

Runs in a private network namespace (tests/e2e/harness.py) with a real
livekit-server. `asimov sim` (a process of its own, as a robot is) publishes its
320x240 test picture at 10 fps; each frame carries its send time as a block
code (asimov_cli/media/stamp.py) that survives the video codec. This process
joins as a client, watches the camera through `MediaLink.watch_camera`, and
reads the stamp back from every frame LiveKit decoded for it:

  latency: the wall clock when the frame reached the client's handler minus
           the stamped send time (one host, one clock);
  fps:     frames delivered per second over the window;
  photo:   `asimov photo -o FILE` as a process of its own against the same
           robot, from start to exit (Python start-up, the join, the first
           frame, the PNG), the median of `--photos` runs.

The last line is machine-readable (targets: p50_ms <= 60, p99_ms <= 120, photo_s < 2):

  p50_ms=... p99_ms=... fps=... photo_s=...
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "e2e"))

import harness

from asimov_cli.media.frames import VideoFrame
from asimov_cli.media.stamp import read_stamp, unwrap_stamp
from asimov_cli.transports.process_exit import exit_process
from asimov_cli.wire.codec import now_us

ROOM = "bench-video"


def pct(values: list[float], p: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(p / 100 * len(ordered)) - 1))]


async def watch(server: harness.LiveKitServer, seconds: float) -> tuple[list[float], float, int]:
    """Latencies (ms) of the frames received over `seconds`, their rate, and unreadable stamps."""
    from asimov_cli.session.session import RobotSession
    from asimov_cli.transports.livekit import LiveKitTransport, mint_token

    token = mint_token(server.api_key, server.api_secret, ROOM, "bench-video-client")
    latencies: list[float] = []
    unreadable = [0]
    counting = [False]

    def on_frame(frame: VideoFrame) -> None:
        arrived = now_us()
        if not counting[0]:
            return
        stamp = read_stamp(frame.array())
        if stamp is None:
            unreadable[0] += 1
            return
        latencies.append((arrived - unwrap_stamp(stamp, arrived)) / 1000)

    async with RobotSession(LiveKitTransport(server.url, token)) as session:
        await session.wait_for_telemetry(10)
        media = session.transport.media
        assert media is not None
        watching = await media.watch_camera(on_frame, timeout=10)
        await asyncio.sleep(3.0)  # past the first key frame and the encoder's ramp-up
        counting[0] = True
        started = time.monotonic()
        await asyncio.sleep(seconds)
        counting[0] = False
        elapsed = time.monotonic() - started
        await watching.close()
    return latencies, (len(latencies) + unreadable[0]) / elapsed, unreadable[0]


def photo_times(env: dict[str, str], keys: list[str], runs: int) -> list[float]:
    """Seconds from the start of `asimov photo -o FILE` to its exit, `runs` times."""
    times: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in range(runs):
            out = Path(tmp) / f"photo-{n}.png"
            started = time.monotonic()
            done = subprocess.run(
                [sys.executable, "-m", "asimov_cli", *keys, "photo", "-o", str(out)],
                env=env,
                capture_output=True,
                text=True,
                timeout=30,
            )
            elapsed = time.monotonic() - started
            if done.returncode != 0 or not out.exists():
                raise RuntimeError(f"asimov photo failed ({done.returncode}): {done.stderr}")
            times.append(elapsed)
    return times


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="latency window (20)")
    parser.add_argument("--photos", type=int, default=5, help="`asimov photo` runs (5)")
    args = parser.parse_args()
    try:
        with harness.livekit_server() as server:
            server.enter()
            env = harness.cli_env()
            keys = server.room_options(ROOM)
            asimov = [sys.executable, "-m", "asimov_cli"]
            robot = subprocess.Popen(
                [*asimov, "sim", *keys], env=env, stderr=subprocess.PIPE, text=True
            )
            try:
                assert robot.stderr is not None
                for line in robot.stderr:
                    if line.startswith("asimov sim: "):
                        break
                threading.Thread(target=robot.stderr.read, daemon=True).start()
                latencies, fps, unreadable = asyncio.run(watch(server, args.seconds))
                photos = photo_times(env, keys, args.photos)
            finally:
                robot.terminate()
                robot.wait(10)
            server.check_threads()
    except harness.HarnessUnavailable as exc:
        print(f"video_latency: no namespace or livekit-server: {exc}", file=sys.stderr)
        return 1
    if not latencies:
        print("video_latency: no frame with a readable stamp arrived", file=sys.stderr)
        return 1
    print(
        f"camera 320x240: {len(latencies)} frames, {unreadable} unreadable stamps, "
        f"latency p50 {pct(latencies, 50):.1f} ms p99 {pct(latencies, 99):.1f} ms "
        f"max {max(latencies):.1f} ms, {fps:.2f} frames/s"
    )
    print("asimov photo: " + ", ".join(f"{t:.2f} s" for t in photos))
    print(
        f"p50_ms={pct(latencies, 50):.1f} p99_ms={pct(latencies, 99):.1f} fps={fps:.2f} "
        f"photo_s={statistics.median(photos):.2f}"
    )
    return 0


if __name__ == "__main__":
    exit_process(main())  # the SDK's native threads must not outlive the interpreter
