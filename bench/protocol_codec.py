"""Benchmark: what each protocol costs a session per frame and per command, in this process.

Frames: real payloads from the simulator (`SimConfig(seed=7)`, cloud and sdk),
fed to `RobotSession.on_telemetry` (no reader subscribed: the fan-out is
the same for both), as a live session decodes them: the cloud protocol's EdgeTelemetry
as is, the SDK's RobotState decoded, checked against the restart rules and
mapped into the EdgeTelemetry the views read. Commands: a velocity built and
encoded by the session's encoder of each protocol (a CloudCommand envelope,
or a RobotCommand with mode, control, version and epoch).

The last line printed is

    cloud_frame_us=<..> sdk_frame_us=<..> cloud_command_us=<..> sdk_command_us=<..>

No target: at 10 Hz either is far below 0.1 % of a core; a replay at
`--replay-speed max` is where the per-frame figure shows.

Run: python bench/protocol_codec.py [--frames N]
"""

from __future__ import annotations

import argparse
import time

from asimov_cli.session.session import RobotSession
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.transports.inprocess import InProcessLink
from asimov_cli.wire import codec, robot_io
from asimov_cli.wire.protocols import WireProtocol


def payloads(protocol: WireProtocol, count: int) -> list[bytes]:
    robot = SimRobot(SimConfig(seed=7, protocol=protocol))
    out: list[bytes] = []
    while len(out) < count:
        robot.step(0.1)
        frame = robot.telemetry_frame()
        if frame is not None:
            out.append(frame)
    return out


def per_frame_us(protocol: WireProtocol, frames: list[bytes]) -> float:
    session = RobotSession(InProcessLink(protocol).client)
    start = time.perf_counter()
    for index, payload in enumerate(frames):
        session.on_telemetry(payload, index)
    return (time.perf_counter() - start) / len(frames) * 1e6


def per_command_us(protocol: WireProtocol, count: int) -> float:
    body = codec.velocity(0.3)
    state = robot_io.decode_state(payloads(WireProtocol.SDK, 1)[0], codec.DecodeStats())
    assert state is not None
    cloud = codec.CommandEncoder(clock_seeded=True)
    sdk = robot_io.RobotCommandEncoder(clock_seeded=True)
    start = time.perf_counter()
    for _ in range(count):
        if protocol is WireProtocol.CLOUD:
            cloud.envelope(body).SerializeToString()
        else:
            sdk.command(body, state.firmware_epoch_id).SerializeToString()
    return (time.perf_counter() - start) / count * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20_000)
    args = parser.parse_args()
    figures = {}
    for protocol in (WireProtocol.CLOUD, WireProtocol.SDK):
        frames = payloads(protocol, args.frames)
        size = sum(map(len, frames)) / len(frames)
        figures[f"{protocol}_frame_us"] = per_frame_us(protocol, frames)
        figures[f"{protocol}_command_us"] = per_command_us(protocol, args.frames)
        print(
            f"{protocol:>5}: {figures[f'{protocol}_frame_us']:6.2f} µs a frame "
            f"({size:.0f} B), {figures[f'{protocol}_command_us']:6.2f} µs a command"
        )
    print(" ".join(f"{key}={value:.2f}" for key, value in sorted(figures.items())))


if __name__ == "__main__":
    main()
