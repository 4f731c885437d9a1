"""Benchmark: the CPU cost of recording a session to MCAP at 10 Hz and 200 Hz, and its size.

Live runs: for each rate, the in-process simulator (`SimConfig(seed=7,
telemetry_hz=...)`) and a session are opened exactly as `asimov --sim
[--record FILE] record` opens them (`commands.connection.open_session`: the
recorder is a session tap, its flush timer running), once without and once
with `--record` to a file in a temp dir. Nothing reads the telemetry, as in
`asimov record`; the session still decodes every frame, with or without the
recorder. Each run is a fresh child process (this file with a hidden
`--child`), so its CPU is its own: `getrusage(RUSAGE_SELF)` user + sys over
the measured window (after the warm-up), per wall second. The recording's
cost is with - without. That difference is about as large as the run-to-run
noise of the simulator itself (a few 0.001 s/s; at 10 Hz it can come out
negative); `--repeat K` alternates K pairs and takes the median. Also
shown for the recorded run: the thread CPU spent inside the recorder's own
calls (its tap methods and its flush timer, timed by a forwarding tap), a
direct figure that leaves out the indirect costs (allocation, GC, caches)
the difference includes.

Recorder alone (the least noisy; a lower bound, its caches warm): a child
pre-encodes `--frames` real sim telemetry payloads for the rate, then feeds
them to `Recorder.on_telemetry` as fast as it can, its clock (the recorder's
`monotonic`, the frames' timestamps) advancing 1/rate per frame, so chunks
are closed and fsync'd every 2 s of recorded time, as live. Shown: CPU
(rusage) and wall µs per frame, and the CPU seconds per wall second that
means at the rate.

Size: the fixed overhead (header, schemas, channels, metadata, summary) is
the size of a recording of 0 frames: a live session at the rate with the
sim's telemetry stopped from the start, opened and closed (as asimov writes
it, metadata included), and a bare `Recorder` started and finished (for the
recorder-alone files, which hold no metadata). bytes_per_frame is the
recorder-alone 10 Hz file's (size - fixed) / frames: telemetry only, and
many frames. The live files' (size - fixed) / telemetry frames is shown too;
it includes the system events recorded (the sim's 1 Hz diagnostics). The
bytes per hour of 10 Hz telemetry are both figures times 36,000 frames, the
fixed overhead coming once per file on top.

The live runs above record telemetry alone (`--record-camera-fps 0
--no-record-audio`), so their figures stay those of the telemetry. Camera and
microphone: one more live run at 10 Hz records them as `--record` does by
default (the simulator's 320x240 test picture at 10 fps, taken at 5 fps as
JPEGs; its 16 kHz tone). Shown: the CompressedImage messages' average size
(bytes_per_camera_frame: the message as written, before the chunk's zstd,
which finds much that repeats between the sim's flat pictures and in its
pure tone), the audio's bytes a second, the file's growth per second,
and the encoder's CPU per frame (the recorded frames, decoded and encoded
again in this process, timed on the thread: the recorder's worker-thread cost
at 5 fps). Its CPU per wall second beside the telemetry-only run is shown too,
but includes the simulator drawing its camera (it draws only while watched).

The last line printed is (recording's cost in CPU seconds per wall second;
bytes per 10 Hz telemetry frame on disk; bytes per 320x240 camera frame)

    cpu_10hz=… cpu_200hz=… bytes_per_frame=… bytes_per_s_200hz=… bytes_per_camera_frame=…

Runs in about 2 minutes with the defaults (six 20 s live runs, their warm-up and
start-up, and the recorder-alone feeds).

`--protocol sdk` runs the live runs on an SDK robot (RobotState frames, the
UDP lane's 200 Hz); the bytes per second each rate writes are shown after
its runs.

Run: python bench/record_overhead.py [--seconds 20] [--frames 12000] [--repeat 1] [--dir D]
    [--protocol sdk]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mcap
from mcap.reader import make_reader

from asimov_cli.commands.connection import open_session
from asimov_cli.config import ConnectionOptions
from asimov_cli.recording.format import (
    CAMERA_TOPIC,
    EVENTS_TOPIC,
    FRAMES_TOPIC,
    MICROPHONE_TOPIC,
    TELEMETRY_TOPIC,
)
from asimov_cli.recording.writer import Recorder
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire.protocols import WireProtocol

RATES_HZ = (10.0, 200.0)
WARMUP_S = 1.5
SEED = 7
FRAMES_PER_HOUR_10HZ = 36_000

Result = dict[str, float]


def cpu_s() -> float:
    """User + system CPU seconds of this process so far (all its threads)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


PROTOCOL = os.environ.get("RECORD_OVERHEAD_PROTOCOL", "cloud")  # the parent's --protocol


def sim_settings(hz: float, *extra: str) -> tuple[str, ...]:
    """`--sim-set` overrides for the simulator at `hz` (speaking the parent's --protocol)."""
    return (f"seed={SEED}", f"telemetry_hz={hz:g}", f"protocol={PROTOCOL}", *extra)


# ------------------------------------------------------------------ children
def chunks(path: Path) -> int:
    """The chunks a finished recording's summary indexes."""
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    return 0 if summary is None else len(summary.chunk_indexes)


class TimedTap:
    """Forwards to the recorder, adding up the thread CPU time spent inside it."""

    def __init__(self, recorder: Recorder) -> None:
        self.recorder = recorder
        self.cpu_s = 0.0
        ticker_flush = recorder.flush

        def flush() -> None:  # the recorder's flush timer calls this between messages
            start = time.thread_time()
            try:
                ticker_flush()
            finally:
                self.cpu_s += time.thread_time() - start

        setattr(recorder, "flush", flush)  # noqa: B010 - an instance attribute over the method

    def on_telemetry(self, payload: bytes, received_us: int, message: pb.EdgeTelemetry) -> None:
        """Tap: one telemetry frame, timed."""
        start = time.thread_time()
        try:
            self.recorder.on_telemetry(payload, received_us, message)
        finally:
            self.cpu_s += time.thread_time() - start

    def on_event(self, payload: bytes, received_us: int, message: pb.EdgeEvent) -> None:
        """Tap: one system event, timed."""
        start = time.thread_time()
        try:
            self.recorder.on_event(payload, received_us, message)
        finally:
            self.cpu_s += time.thread_time() - start

    def on_command(self, payload: bytes, sent_us: int, message: pb.CloudCommand) -> None:
        """Tap: one command, timed."""
        start = time.thread_time()
        try:
            self.recorder.on_command(payload, sent_us, message)
        finally:
            self.cpu_s += time.thread_time() - start


async def live(hz: float, seconds: float, path: Path | None, media: bool = False) -> Result:
    """A session on the simulator at `hz`, recorded to `path` if given; the window's figures.

    Telemetry alone unless `media`: then the camera and microphone too, as `--record` does.
    """
    options = ConnectionOptions(
        sim=True,
        sim_settings=sim_settings(hz),
        record=None if path is None else str(path),
        record_camera_fps=None if media or path is None else 0.0,
        record_audio=media or path is None,  # (no recording: the defaults)
    )
    tap: TimedTap | None = None
    async with open_session(options) as session:
        if path is not None:
            recorder: Recorder = session.taps[0]  # type: ignore[assignment]
            tap = TimedTap(recorder)
            session.taps[0] = tap
        await session.wait_for_telemetry(5.0)
        await asyncio.sleep(WARMUP_S)
        frames0 = session.telemetry_stats.ok
        if tap is not None:
            tap.cpu_s = 0.0
        wall0, cpu0 = time.perf_counter(), cpu_s()
        await asyncio.sleep(seconds)
        wall, cpu = time.perf_counter() - wall0, cpu_s() - cpu0
        frames = session.telemetry_stats.ok - frames0
        tap_cpu = tap.cpu_s if tap is not None else 0.0
    result: Result = {"wall_s": wall, "cpu_s": cpu, "frames": frames}
    if tap is not None:
        result |= {
            "tap_cpu_s": tap_cpu,
            "size": tap.recorder.size,
            "chunks": chunks(tap.recorder.path),
            "recorded": tap.recorder.counts[FRAMES_TOPIC[WireProtocol(PROTOCOL)]],
            "events": tap.recorder.counts[EVENTS_TOPIC],
        }
    return result


async def empty_live(hz: float, path: Path) -> Result:
    """A recording of 0 frames as asimov writes it: the session opened and closed at once."""
    options = ConnectionOptions(
        sim=True, sim_settings=sim_settings(hz, "stop_telemetry_after_s=0"), record=str(path)
    )
    async with open_session(options) as session:
        recorder: Recorder = session.taps[0]  # type: ignore[assignment]
    return {"size": recorder.size, "messages": sum(recorder.counts.values())}


def recorded_s(path: Path) -> float:
    """From a finished recording's first message to its last, in seconds."""
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    stats = None if summary is None else summary.statistics
    return 0.0 if stats is None else (stats.message_end_time - stats.message_start_time) / 1e9


def camera_figures(path: Path, repeat: int = 20) -> Result:
    """A media recording's camera and audio sizes, and the encoder's thread CPU per frame."""
    from mcap_protobuf.decoder import DecoderFactory

    from asimov_cli.recording.media_codec import decode_frame, encode_frame

    sizes: list[int] = []
    audio_bytes = 0
    frames = []
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages():
            if channel.topic == CAMERA_TOPIC:
                sizes.append(len(message.data))
                frames.append(decode_frame(message.data, received_us=0, sequence=0))
            elif channel.topic == MICROPHONE_TOPIC:
                audio_bytes += len(decoded.data)
    start = time.thread_time()
    for _ in range(repeat):
        for frame in frames:
            encode_frame(frame)
    encode_us = (time.thread_time() - start) / max(1, repeat * len(frames)) * 1e6
    return {
        "camera_frames": len(sizes),
        "bytes_per_camera_frame": statistics.mean(sizes) if sizes else 0.0,
        "audio_bytes": audio_bytes,
        "encode_us": encode_us,
        "recorded_s": recorded_s(path),
        "width": frames[0].width if frames else 0,
        "height": frames[0].height if frames else 0,
    }


def empty_bare(path: Path) -> Result:
    """A bare recorder started and finished: no metadata, no messages."""
    recorder = Recorder.create(path)
    recorder.finish()
    return {"size": recorder.size}


def alone(hz: float, frames: int, path: Path) -> Result:
    """`frames` sim payloads at `hz` fed to a recorder as fast as possible, on their own clock."""
    period_us = round(1e6 / hz)
    clock = [1_765_000_000_000_000]  # µs, the frames' wall clock
    robot = SimRobot(SimConfig(seed=SEED, telemetry_hz=hz), clock_us=lambda: clock[0])
    feed: list[tuple[int, bytes, pb.EdgeTelemetry]] = []
    for _ in range(frames):
        clock[0] += period_us
        robot.step(period_us / 1e6)
        payload = robot.telemetry_frame()
        assert payload is not None  # no drop_fraction
        feed.append((clock[0], payload, pb.EdgeTelemetry.FromString(payload)))
    clock[0] = feed[0][0] - period_us  # the recorder starts one period before the first frame
    stream = open(path, "xb")  # noqa: SIM115 - the recorder closes it
    recorder = Recorder(path, stream, monotonic=lambda: clock[0] / 1e6)
    wall0, cpu0 = time.perf_counter(), cpu_s()
    for stamp, payload, message in feed:
        clock[0] = stamp
        recorder.on_telemetry(payload, stamp + 1500, message)
    wall, cpu = time.perf_counter() - wall0, cpu_s() - cpu0
    recorder.finish()
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "frames": recorder.counts[TELEMETRY_TOPIC],
        "size": recorder.size,
        "payload_bytes": sum(len(p) for _, p, _ in feed) / frames,
        "recorded_s": (feed[-1][0] - feed[0][0]) / 1e6 + 1 / hz,
        "chunks": chunks(path),
    }


def child(args: argparse.Namespace) -> None:
    """Run one measurement in this (fresh) process and print its figures as JSON."""
    path = Path(args.out) if args.out else None
    if args.child == "live":
        result = asyncio.run(live(args.hz, args.seconds, path))
    elif args.child == "media":
        assert path is not None
        result = asyncio.run(live(args.hz, args.seconds, path, media=True))
        result |= camera_figures(path)
    elif args.child == "empty-live":
        assert path is not None
        result = asyncio.run(empty_live(args.hz, path))
    elif args.child == "empty-bare":
        assert path is not None
        result = empty_bare(path)
    else:
        assert path is not None
        result = alone(args.hz, args.frames, path)
    print(json.dumps(result))


def spawn(kind: str, hz: float, out: Path | None, seconds: float = 0.0, frames: int = 0) -> Result:
    """Run `kind` in a fresh child process of this interpreter; its figures."""
    argv = [sys.executable, __file__, "--child", kind, "--hz", str(hz)]
    argv += ["--seconds", str(seconds), "--frames", str(frames), "--out", str(out or "")]
    env = {**os.environ, "RECORD_OVERHEAD_PROTOCOL": PROTOCOL}
    done = subprocess.run(argv, capture_output=True, text=True, check=False, env=env)
    if done.returncode != 0:
        sys.exit(f"child {kind} at {hz:g} Hz failed ({done.returncode}):\n{done.stderr}")
    result: Result = json.loads(done.stdout.splitlines()[-1])
    return result


# -------------------------------------------------------------------- parent
def per_s(run: Result) -> float:
    """CPU seconds per wall second of a live run."""
    return run["cpu_s"] / run["wall_s"]


def main() -> None:
    """Measure both rates, print a table, then the summary line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="measured window per live run")
    parser.add_argument("--frames", type=int, default=12000, help="frames fed to a recorder alone")
    parser.add_argument("--repeat", type=int, default=1, help="without/with pairs per rate")
    parser.add_argument("--dir", type=Path, default=None, help="where the recordings go (temp)")
    parser.add_argument(
        "--protocol",
        default="cloud",
        choices=("cloud", "sdk"),
        help="the live runs' robot (sdk: RobotState, the UDP lane's 200 Hz); "
        "the recorder-alone feed is always cloud",
    )
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--hz", type=float, default=10.0, help=argparse.SUPPRESS)
    parser.add_argument("--out", default="", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        child(args)
        return
    global PROTOCOL
    PROTOCOL = args.protocol

    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="record_overhead-", dir=args.dir) as tmp:
        where = Path(tmp)
        print(
            f"python {platform.python_version()}, mcap {mcap.__version__}, {os.cpu_count()} CPUs, "
            f"load {os.getloadavg()[0]:.2f}; live runs {args.seconds:g} s after {WARMUP_S:g} s "
            f"warm-up, {args.repeat} pair(s) per rate, {PROTOCOL} protocol; recorder alone "
            f"{args.frames} frames; files in {where}"
        )
        bare = spawn("empty-bare", 10.0, where / "empty-bare.mcap")["size"]
        costs: dict[float, float] = {}
        alone_runs: dict[float, Result] = {}
        live_bpf: dict[float, float] = {}
        fixed_live: dict[float, float] = {}
        print(
            f"\n{'rate':>6}  {'run':<12} {'cpu s/s':>8} {'frames/s':>9} "
            f"{'recorded':>9} {'events':>7} {'chunks':>7} {'file bytes':>11} {'bytes/frame':>12}"
        )
        for hz in RATES_HZ:
            empty = spawn("empty-live", hz, where / f"empty-{hz:g}.mcap")
            assert empty["messages"] == 0, empty
            fixed = fixed_live[hz] = empty["size"]
            diffs, inside, inside_us = [], [], []
            for i in range(args.repeat):
                base = spawn("live", hz, None, seconds=args.seconds)
                out = where / f"live-{hz:g}-{i}.mcap"
                rec = spawn("live", hz, out, seconds=args.seconds)
                diffs.append(per_s(rec) - per_s(base))
                bpf = (rec["size"] - fixed) / rec["recorded"]
                live_bpf[hz] = bpf
                print(
                    f"{hz:4g} Hz  {'no recorder':<12} {per_s(base):8.4f} "
                    f"{base['frames'] / base['wall_s']:9.1f}"
                )
                print(
                    f"{hz:4g} Hz  {'recorder':<12} {per_s(rec):8.4f} "
                    f"{rec['frames'] / rec['wall_s']:9.1f} {rec['recorded']:9.0f} "
                    f"{rec['events']:7.0f} {rec['chunks']:7.0f} {rec['size']:11.0f} {bpf:12.1f}"
                )
                inside.append(rec["tap_cpu_s"] / rec["wall_s"])
                inside_us.append(rec["tap_cpu_s"] / rec["frames"] * 1e6)
            costs[hz] = statistics.median(diffs)
            spread = f" (pairs: {', '.join(f'{d:+.4f}' for d in diffs)})" if len(diffs) > 1 else ""
            print(f"{hz:4g} Hz  {'cost':<12} {costs[hz]:+8.4f}  with - without{spread}")
            print(
                f"{hz:4g} Hz  {'in recorder':<12} {statistics.median(inside):8.4f}  its own calls' "
                f"thread CPU, {statistics.median(inside_us):.1f} µs/frame"
            )
            alone_runs[hz] = spawn("alone", hz, where / f"alone-{hz:g}.mcap", frames=args.frames)
            print(
                f"        fixed overhead (0 frames, as asimov writes it): {fixed:.0f} bytes; "
                f"{live_bpf[hz] * hz / 1000:.1f} kB/s at {hz:g} Hz ({PROTOCOL} protocol, "
                "events included)"
            )

        print(
            f"\nrecorder alone: {args.frames} sim frames fed as fast as possible, clock at the rate"
        )
        print(
            f"{'rate':>6}  {'cpu µs/frame':>12} {'wall µs/frame':>13} {'cpu s/s at rate':>15} "
            f"{'payload B':>10} {'bytes/frame':>12} {'recorded s':>11} {'chunks':>7}"
        )
        alone_bpf: dict[float, float] = {}
        for hz, run in alone_runs.items():
            cpu_us = run["cpu_s"] / run["frames"] * 1e6
            wall_us = run["wall_s"] / run["frames"] * 1e6
            alone_bpf[hz] = (run["size"] - bare) / run["frames"]
            print(
                f"{hz:4g} Hz  {cpu_us:12.1f} {wall_us:13.1f} {cpu_us * hz / 1e6:15.5f} "
                f"{run['payload_bytes']:10.1f} {alone_bpf[hz]:12.1f} {run['recorded_s']:11.0f} "
                f"{run['chunks']:7.0f}"
            )
        print(f"        fixed overhead (0 frames, no metadata): {bare:.0f} bytes")

        media = spawn("media", 10.0, where / "media-10.mcap", seconds=args.seconds)
        plain = spawn("live", 10.0, where / "plain-10.mcap", seconds=args.seconds)
        camera_bpf = media["bytes_per_camera_frame"]
        print(
            f"\ncamera and microphone (10 Hz telemetry, {media['width']:.0f}x{media['height']:.0f} "
            f"at 10 fps taken at 5 fps, 16 kHz mono; {args.seconds:g} s):"
        )
        span, plain_span = media["recorded_s"], recorded_s(where / "plain-10.mcap")
        print(
            f"  {media['camera_frames']:.0f} camera frames in {span:.1f} s recorded "
            f"({media['camera_frames'] / span:.1f} fps), {camera_bpf:.0f} bytes each "
            f"(CompressedImage); audio {media['audio_bytes'] / span:.0f} bytes/s; "
            f"file {media['size'] / span / 1000:.1f} kB/s with them, "
            f"{plain['size'] / plain_span / 1000:.1f} kB/s without"
        )
        print(
            f"  JPEG encode {media['encode_us']:.0f} µs/frame on its worker thread "
            f"({media['encode_us'] * 5 / 1e6:.4f} cpu s/s at 5 fps); process "
            f"{per_s(media):.4f} cpu s/s with them, {per_s(plain):.4f} without (the former "
            "includes the simulator drawing its camera)"
        )

        per_frame = alone_bpf[10.0]
        hour = per_frame * FRAMES_PER_HOUR_10HZ
        hour_live = live_bpf[10.0] * FRAMES_PER_HOUR_10HZ
        print(f"\nbytes/hour of 10 Hz telemetry ({FRAMES_PER_HOUR_10HZ:,} frames):")
        print(f"  {hour:13,.0f}  telemetry only ({per_frame:.1f} B/frame, recorder alone)")
        print(
            f"  {hour_live:13,.0f}  a whole sim recording, its events included "
            f"({live_bpf[10.0]:.1f} B/frame, live)"
        )
        print(
            f"  + fixed overhead once per file: {fixed_live[10.0]:,.0f} as asimov writes it "
            f"(header, schemas, channels, metadata, summary), {bare:,.0f} without metadata"
        )
    print(f"took {time.perf_counter() - started:.0f} s")
    print(
        f"cpu_10hz={costs[10.0]:.4f} cpu_200hz={costs[200.0]:.4f} bytes_per_frame={per_frame:.1f} "
        f"bytes_per_s_200hz={live_bpf[200.0] * 200:.0f} "
        f"bytes_per_camera_frame={camera_bpf:.0f}"
    )


if __name__ == "__main__":
    main()
