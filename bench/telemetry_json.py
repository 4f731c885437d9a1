"""Benchmark: EdgeTelemetry payloads to NDJSON lines, asimov-cli vs protobuf's json_format.

Both sides decode each payload and produce one JSON line; the output of both is
parsed and compared (same content, floats to the last bit) before any timing.
The process is pinned to one core. The last line printed is

    ratio=<our speed-up over json_format> msgs_per_s=<our frames per second>

Run: python bench/telemetry_json.py [--frames N] [--cpu K] [--seconds S]
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import random
import struct
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import google.protobuf
import orjson
from google.protobuf import json_format
from google.protobuf.internal import api_implementation

from asimov_cli.wire import codec, jsonify
from asimov_cli.wire import edge_cloud_pb2 as pb

JOINTS = 25
HZ = 10.0
# A standing pose (rad) the gait oscillates around; legs bend, arms hang.
POSE = [-0.35, 0.02, 0.0, 0.7, -0.35, 0.0, -0.35, -0.02, 0.0, 0.7, -0.35, 0.0]
POSE += [0.15, 0.12, 0.0, -0.4, 0.0, 0.15, -0.12, 0.0, -0.4, 0.0, 0.0, 0.0, 0.1]


def make_frame(i: int, rng: random.Random) -> pb.EdgeTelemetry:
    """Frame `i` of a walking robot: smooth motion, sensor noise, warm motors."""
    t = i / HZ
    gait = 2 * math.pi * 1.7 * t
    pos, vel, cur, temp = [], [], [], []
    for j in range(JOINTS):
        amp = 0.25 if j < 12 else 0.08
        phase = j * 0.61 + (math.pi if 6 <= j < 12 else 0.0)
        pos.append(POSE[j] + amp * math.sin(gait + phase) + rng.gauss(0, 0.002))
        vel.append(amp * 2 * math.pi * 1.7 * math.cos(gait + phase) + rng.gauss(0, 0.03))
        cur.append(2.1 + 1.4 * math.sin(gait + phase + 0.4) + rng.gauss(0, 0.08))
        temp.append(36.0 + j * 0.37 + 9.0 * (1 - math.exp(-t / 120.0)) + rng.gauss(0, 0.05))
    roll = 0.03 * math.sin(gait) + rng.gauss(0, 0.001)
    pitch = 0.02 * math.cos(2 * gait) + rng.gauss(0, 0.001)
    yaw = 0.05 * t
    cr, sr, cp, sp = (
        math.cos(roll / 2),
        math.sin(roll / 2),
        math.cos(pitch / 2),
        math.sin(pitch / 2),
    )
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    quat = [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
    gyro = [
        0.03 * 2 * math.pi * 1.7 * math.cos(gait) + rng.gauss(0, 0.004),
        -0.04 * 2 * math.pi * 1.7 * math.sin(2 * gait) + rng.gauss(0, 0.004),
        0.05 + rng.gauss(0, 0.004),
    ]
    gravity = [
        -math.sin(pitch) + rng.gauss(0, 0.002),
        math.sin(roll) * math.cos(pitch) + rng.gauss(0, 0.002),
        -math.cos(roll) * math.cos(pitch) + rng.gauss(0, 0.002),
    ]
    stamp = 1_765_000_000_000_000 + int(i * 100_000 + rng.randrange(-400, 400))
    frame = pb.EdgeTelemetry(
        timestamp_us=stamp,
        fw_timestamp_us=stamp - 3_512_000_000 - rng.randrange(2_000, 9_000),
        sequence=10_000 + i,
        fw_mode=pb.FW_MODE_MOVE,
        joint_pos=pos,
        joint_vel=vel,
        joint_current=cur,
        joint_temp=temp,
        imu_quat=quat,
        imu_gyro=gyro,
        imu_gravity=gravity,
        error_flags=0,
        alert_count=2,
        fw_age_ms=rng.randrange(2, 9),
        last_video_timestamp_us=stamp - rng.randrange(5_000, 40_000),
        last_audio_timestamp_us=stamp - rng.randrange(1_000, 20_000),
    )
    frame.active_alerts.add(
        id=17, severity=1, value=int(temp[3]), threshold=60, first_set_us=stamp - 9_000_000,
        source_id=3,
    )  # fmt: skip
    frame.active_alerts.add(id=27, severity=1, value=18, threshold=20, first_set_us=stamp - 7_000)
    frame.applied_cmd.seq = 500 + i // 3
    frame.applied_cmd.recv_us = stamp - rng.randrange(20_000, 90_000)
    frame.applied_cmd.proc_us = rng.randrange(80, 400)
    frame.applied_cmd.age_us = rng.randrange(5_000, 95_000)
    return frame


def ours(payload: bytes, stats: codec.DecodeStats) -> str:
    msg = codec.decode_telemetry(payload, stats)
    assert msg is not None
    return jsonify.dumps_line(jsonify.telemetry_dict(msg))


def baseline(payload: bytes) -> str:
    msg = pb.EdgeTelemetry.FromString(payload)
    text = json_format.MessageToJson(
        msg,
        preserving_proto_field_name=True,
        always_print_fields_with_no_presence=True,
        unquote_int64_if_possible=True,
        indent=None,
    )
    return text + "\n"


def same(a: Any, b: Any) -> bool:
    """Equal JSON content of the same types, floats by exact value and sign (any key order)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float):
        return struct.pack("<d", a) == struct.pack("<d", b)
    return bool(a == b)


def best_rate(run: Callable[[], int], seconds: float) -> float:
    """Frames per second of the fastest of several passes lasting about `seconds` in all."""
    best = 0.0
    deadline = time.perf_counter() + seconds
    passes = 0
    while passes < 3 or time.perf_counter() < deadline:
        gc.collect()
        start = time.perf_counter()
        count = run()
        best = max(best, count / (time.perf_counter() - start))
        passes += 1
    return best


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=3000, help="distinct frames (10 Hz)")
    parser.add_argument("--cpu", type=int, default=None, help="core to pin to")
    parser.add_argument("--seconds", type=float, default=3.0, help="timing budget per side")
    args = parser.parse_args(argv)

    cpu = args.cpu if args.cpu is not None else min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    rng = random.Random(20251213)
    payloads = [make_frame(i, rng).SerializeToString() for i in range(args.frames)]
    floats = set()
    for p in payloads:
        m = pb.EdgeTelemetry.FromString(p)
        for name in ("joint_pos", "joint_vel", "joint_current", "joint_temp", "imu_gyro"):
            floats.update(getattr(m, name))
    versions = f"protobuf {google.protobuf.__version__} ({api_implementation.Type()})"
    print(f"python {platform.python_version()} {versions} orjson {orjson.__version__}; cpu {cpu}")
    print(f"{len(payloads)} frames, {sum(map(len, payloads)) / len(payloads):.0f} bytes each, "
          f"{len(floats)} distinct float32 values in joints+gyro")  # fmt: skip

    stats = codec.DecodeStats()
    for p in payloads:
        mine, theirs = json.loads(ours(p, stats)), json.loads(baseline(p))
        if not same(mine, theirs):
            sys.exit(f"output differs from json_format:\n{ours(p, stats)}{baseline(p)}")
    print(f"checked: all {len(payloads)} lines have the same JSON content as json_format")

    def run_ours() -> int:
        for p in payloads:
            ours(p, stats)
        return len(payloads)

    def run_decode() -> int:
        for p in payloads:
            codec.decode_telemetry(p, stats)
        return len(payloads)

    sample = payloads[: max(1, len(payloads) // 5)]

    def run_baseline() -> int:
        for p in sample:
            baseline(p)
        return len(sample)

    decode_rate = best_rate(run_decode, args.seconds / 3)
    our_rate = best_rate(run_ours, args.seconds)
    base_rate = best_rate(run_baseline, args.seconds)
    print(f"decode only:  {decode_rate:>10,.0f} frames/s")
    print(f"json_format:  {base_rate:>10,.0f} frames/s  ({1e6 / base_rate:7.1f} us/frame)")
    print(f"asimov-cli:   {our_rate:>10,.0f} frames/s  ({1e6 / our_rate:7.1f} us/frame)")
    print(f"ratio={our_rate / base_rate:.1f} msgs_per_s={our_rate:.0f}")


if __name__ == "__main__":
    main()
