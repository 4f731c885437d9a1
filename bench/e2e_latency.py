"""End-to-end latency over a real livekit-server: asimov-cli's transport against the bare SDK.

    sudo .venv/bin/python bench/e2e_latency.py [--samples 500]   # after ./scripts/test made .venv

Starts a server in a private network namespace (tests/e2e/harness.py), joins
it, and times two paths, one message in flight at a time:

  cmd: `RobotSession.send` -> decoded on the robot side (`LiveKitRobotEndpoint`)
  tel: `push_telemetry` on the robot side -> decoded in the session (`on_telemetry`)

and, for asimov-cli only, `tel-stream`: the same frame further on, out of
`session.telemetry()`, which adds one event-loop hop (the session's fan-out
queue) on top of the issue's end point;

and the same two paths written with nothing but LiveKit calls and protobuf
decoding (the baseline). Samples alternate between the two so machine noise
hits both alike. Both ends are in this process, so one clock times both.
The last line is machine-readable:

  cmd_p50_ms=... cmd_p99_ms=... tel_p50_ms=... tel_p99_ms=... ratio=<ours/bare, worse p50>
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import sys
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "e2e"))

import harness

from asimov_cli.session.session import RobotSession
from asimov_cli.session.transport import Transport
from asimov_cli.transports.process_exit import exit_process
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

WAIT_S = 2.0  # one message's bound; a lost telemetry frame costs this much


@dataclass
class Samples:
    """Latencies of one path in ms, and how many messages never arrived."""

    name: str
    ms: list[float] = field(default_factory=list)
    lost: int = 0

    def pct(self, p: float) -> float:
        """Nearest-rank percentile."""
        ordered = sorted(self.ms)
        return ordered[min(len(ordered) - 1, max(0, round(p / 100 * len(ordered)) - 1))]

    def line(self) -> str:
        return (
            f"{self.name:15s} n={len(self.ms):4d} lost={self.lost:3d} "
            f"p50={self.pct(50):7.3f} ms p99={self.pct(99):7.3f} ms max={max(self.ms):7.3f} ms"
        )


def telemetry_payload(sequence: int) -> bytes:
    """A full-size EdgeTelemetry (25 joints, IMU), as a robot sends it."""
    return pb.EdgeTelemetry(
        timestamp_us=codec.now_us(),
        sequence=sequence,
        fw_mode=pb.FW_MODE_STAND,
        joint_pos=[0.1] * 25,
        joint_vel=[0.01] * 25,
        joint_current=[1.5] * 25,
        joint_temp=[35.0] * 25,
        imu_quat=[1.0, 0.0, 0.0, 0.0],
        imu_gyro=[0.0] * 3,
        imu_gravity=[0.0, 0.0, -1.0],
    ).SerializeToString()


class Arrivals:
    """Arrival times (perf_counter ns) by sequence number, with a waiter for each."""

    def __init__(self) -> None:
        self.times: dict[int, int] = {}
        self._waiters: dict[int, asyncio.Future[None]] = {}

    def arrived(self, sequence: int) -> None:
        self.times[sequence] = time.perf_counter_ns()
        waiter = self._waiters.pop(sequence, None)
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    async def wait(self, sequence: int) -> int | None:
        if sequence not in self.times:
            waiter = asyncio.get_running_loop().create_future()
            self._waiters[sequence] = waiter
            try:
                await asyncio.wait_for(waiter, WAIT_S)
            except TimeoutError:
                self._waiters.pop(sequence, None)
                return None
        return self.times.pop(sequence)


Send = Callable[[], Awaitable[int]]
"""Sends one message and returns the sequence number it carries."""


async def measure(
    samples: Samples | None,
    count: int,
    send: Send,
    arrivals: Arrivals,
    deadline: float,
    further: tuple[Samples, Arrivals] | None = None,
) -> None:
    """Send `count` messages one at a time, each waited for (None: warm-up, not recorded).

    `further`: a later point on the same path, timed from the same send.
    """
    for _ in range(count):
        if time.monotonic() > deadline:
            break
        t0 = time.perf_counter_ns()
        sequence = await send()
        _record(samples, t0, await arrivals.wait(sequence))
        if further is not None:
            _record(further[0], t0, await further[1].wait(sequence))
        await asyncio.sleep(0.002)  # let the link go idle, as between real commands


def _record(samples: Samples | None, t0: int, t1: int | None) -> None:
    if samples is None:
        return
    if t1 is None:
        samples.lost += 1
    else:
        samples.ms.append((t1 - t0) / 1e6)


class Rig:
    """Both ends of one link, timed: `send_command` / `push_telemetry` and their arrivals."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.commands = Arrivals()
        self.telemetry = Arrivals()
        self._tel_sequence = 0

    async def start(self, server: harness.LiveKitServer, room: str) -> None:
        raise NotImplementedError

    async def send_command(self) -> int:
        raise NotImplementedError

    def push(self, payload: bytes) -> None:
        raise NotImplementedError

    async def push_telemetry(self) -> int:
        self._tel_sequence += 1
        self.push(telemetry_payload(self._tel_sequence))
        return self._tel_sequence

    async def stop(self) -> None:
        raise NotImplementedError


def _token(server: harness.LiveKitServer, room: str, identity: str, robot: bool = False) -> str:
    from asimov_cli.transports.livekit import mint_token

    return mint_token(server.api_key, server.api_secret, room, identity, robot=robot)


class _TimedSession(RobotSession):
    """A RobotSession that notes when it has decoded each telemetry frame."""

    def __init__(self, transport: Transport, decoded: Arrivals) -> None:
        super().__init__(transport)
        self._decoded = decoded

    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        before = self.latest
        super().on_telemetry(payload, received_us)
        if self.latest is not before and self.latest is not None:
            self._decoded.arrived(self.latest.sequence)


class OursRig(Rig):
    """RobotSession over LiveKitTransport, robot side LiveKitRobotEndpoint."""

    async def start(self, server: harness.LiveKitServer, room: str) -> None:
        from asimov_cli.transports.livekit import LiveKitRobotEndpoint, LiveKitTransport

        self.robot = LiveKitRobotEndpoint(server.url, _token(server, room, "robot", robot=True))
        await self.robot.open(self._on_command)
        transport = LiveKitTransport(server.url, _token(server, room, "client"))
        self.session = _TimedSession(transport, self.telemetry)
        self.streamed = Arrivals()
        await self.session.__aenter__()
        self._reader = asyncio.create_task(self._read())

    def _on_command(self, payload: bytes, received_us: int) -> None:
        command = codec.decode_command(payload)
        if command is not None:
            self.commands.arrived(command.sequence)

    async def _read(self) -> None:
        async for frame in self.session.telemetry():
            self.streamed.arrived(frame.sequence)

    async def send_command(self) -> int:
        return (await self.session.send(codec.velocity(vx=0.3))).sequence

    def push(self, payload: bytes) -> None:
        self.robot.push_telemetry(payload)

    async def stop(self) -> None:
        self._reader.cancel()
        await self.session.close()
        await self.robot.close()


class BareRig(Rig):
    """The same two paths with nothing but LiveKit SDK calls and protobuf decoding."""

    async def start(self, server: harness.LiveKitServer, room: str) -> None:
        from livekit import rtc

        self.rtc = rtc
        self.robot_room = rtc.Room()
        self.client_room = rtc.Room()
        self.robot_room.on("data_received", self._on_data)
        track_seen: asyncio.Future[rtc.RemoteDataTrack] = asyncio.Future()

        def on_track(track: rtc.RemoteDataTrack) -> None:
            if not track_seen.done():
                track_seen.set_result(track)

        self.client_room.on("data_track_published", on_track)
        await self.robot_room.connect(server.url, _token(server, room, "robot", robot=True))
        self.track = await self.robot_room.local_participant.publish_data_track(name="telemetry")
        await self.client_room.connect(server.url, _token(server, room, "client"))
        self._reader = asyncio.create_task(self._read(await asyncio.wait_for(track_seen, 10)))
        self._sequence = 0

    def _on_data(self, packet: object) -> None:
        if getattr(packet, "topic", None) == "commands":
            command = pb.CloudCommand.FromString(packet.data)  # type: ignore[attr-defined]
            self.commands.arrived(command.sequence)

    async def _read(self, track: object) -> None:
        async for frame in track.subscribe():  # type: ignore[attr-defined]
            self.telemetry.arrived(pb.EdgeTelemetry.FromString(frame.payload).sequence)

    async def send_command(self) -> int:
        self._sequence += 1
        command = pb.CloudCommand(
            timestamp_us=codec.now_us(),
            sequence=self._sequence,
            velocity=pb.VelocityCommand(vx=0.3),
        )
        await self.client_room.local_participant.publish_data(
            command.SerializeToString(),
            reliable=True,
            topic="commands",
            destination_identities=["robot"],
        )
        return self._sequence

    def push(self, payload: bytes) -> None:
        with contextlib.suppress(self.rtc.PushFrameError):
            self.track.try_push(self.rtc.DataTrackFrame(payload=payload))

    async def stop(self) -> None:
        self._reader.cancel()
        await self.client_room.disconnect()
        await self.robot_room.disconnect()


async def run(server: harness.LiveKitServer, samples: int, budget_s: float) -> str:
    deadline = time.monotonic() + budget_s
    rigs = [OursRig("ours"), BareRig("bare")]
    for i, rig in enumerate(rigs):
        await asyncio.wait_for(rig.start(server, f"bench-{i}-{rig.name}"), 30)
    results = {
        (rig.name, path): Samples(f"{rig.name} {path}") for rig in rigs for path in ("cmd", "tel")
    }
    ours = rigs[0]
    assert isinstance(ours, OursRig)
    stream = Samples("ours tel-stream")
    try:
        for rig in rigs:  # warm-up: the subscription settles, the first frames may be lost
            await measure(None, 20, rig.send_command, rig.commands, deadline)
            await measure(None, 20, rig.push_telemetry, rig.telemetry, deadline)
        # One sample of each rig in turn, the order flipping each time, so
        # drift and noise on a shared machine fall on both alike.
        for path in ("cmd", "tel"):
            for i in range(samples):
                for rig in rigs if i % 2 == 0 else rigs[::-1]:
                    send = rig.send_command if path == "cmd" else rig.push_telemetry
                    arrivals = rig.commands if path == "cmd" else rig.telemetry
                    further = (stream, ours.streamed) if (rig, path) == (ours, "tel") else None
                    await measure(results[rig.name, path], 1, send, arrivals, deadline, further)
    finally:
        for rig in rigs:
            await asyncio.wait_for(rig.stop(), 10)
    for result in (*results.values(), stream):
        print(result.line())
        if len(result.ms) < samples:
            print(f"  (only {len(result.ms)} of {samples} samples: lost or out of time)")
    ours_cmd, ours_tel = results["ours", "cmd"], results["ours", "tel"]
    ratio = max(
        ours_cmd.pct(50) / results["bare", "cmd"].pct(50),
        ours_tel.pct(50) / results["bare", "tel"].pct(50),
    )
    return (
        f"cmd_p50_ms={ours_cmd.pct(50):.3f} cmd_p99_ms={ours_cmd.pct(99):.3f} "
        f"tel_p50_ms={ours_tel.pct(50):.3f} tel_p99_ms={ours_tel.pct(99):.3f} ratio={ratio:.3f}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=500, help="samples per path (default 500)")
    parser.add_argument("--budget", type=float, default=240.0, help="seconds for the whole run")
    args = parser.parse_args()
    try:
        with harness.livekit_server() as server:
            server.enter()
            summary = asyncio.run(run(server, args.samples, args.budget))
            server.check_threads()
    except harness.HarnessUnavailable as exc:
        print(f"e2e_latency: no livekit-server: {exc}", file=sys.stderr)
        return 1
    print(summary)
    return 0


if __name__ == "__main__":
    exit_process(main())  # the SDK's native threads must not outlive the interpreter
