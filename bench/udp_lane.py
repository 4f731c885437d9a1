"""The UDP lane against LiveKit, in one run: `tail --json`'s CPU, and a command's time to the edge.

    sudo .venv/bin/python bench/udp_lane.py [--samples 500] [--seconds 10]

Runs in a private network namespace (tests/e2e/harness.py) with a real
livekit-server, so both lanes are measured on the same host in the same run:

  cpu: `asimov tail telemetry --json` as a process of its own, stdout drained,
       against `asimov sim` (UDP: `--udp`, 200 Hz; LiveKit: `--protocol sdk`,
       10 Hz); its user+system CPU over `--seconds` after a warm-up, as a share
       of one core, with the frames it printed per second.
  cmd: `RobotSession.send` of a zero velocity -> the robot's endpoint has the
       datagram (or the room's packet), one command in flight at a time; both
       ends in this process, timed by one clock, the simulated robot behind
       the endpoint as in `asimov sim`.

The last line is machine-readable (targets: cpu_200hz <= 0.10, cmd_p99_ms <= 1):

  cpu_200hz=... cmd_p50_ms=... cmd_p99_ms=... livekit_cpu_10hz=... livekit_cmd_p50_ms=...
  livekit_cmd_p99_ms=...
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import subprocess
import sys
import threading
import time
from collections.abc import AsyncIterator
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "e2e"))

import harness

from asimov_cli.session.session import RobotSession
from asimov_cli.session.transport import CommandHandler, RobotEndpoint, Transport
from asimov_cli.transports.process_exit import exit_process
from asimov_cli.wire import codec
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.protocols import WireProtocol

EDGE, HERE = harness.CLIENT_IP, harness.SERVER_IP
WAIT_S = 2.0


class TimedEndpoint(RobotEndpoint):
    """A robot endpoint that notes when each command arrives (by sequence), then passes it on."""

    def __init__(self, inner: RobotEndpoint) -> None:
        self.inner = inner
        self.arrived: dict[int, int] = {}
        self.changed = asyncio.Event()

    async def open(self, on_command: CommandHandler) -> None:
        def timed(payload: bytes, received_us: int, **kwargs: object) -> None:
            now = time.perf_counter_ns()
            with contextlib.suppress(Exception):
                self.arrived[io.RobotCommand.FromString(payload).sequence] = now
                self.changed.set()
            on_command(payload, received_us, **kwargs)  # type: ignore[arg-type]

        await self.inner.open(timed)

    def push_telemetry(self, payload: bytes) -> bool:
        return self.inner.push_telemetry(payload)

    async def send_event(self, payload: bytes) -> None:
        await self.inner.send_event(payload)

    async def close(self) -> None:
        await self.inner.close()

    async def wait(self, sequence: int) -> int | None:
        deadline = time.monotonic() + WAIT_S
        while sequence not in self.arrived:
            self.changed.clear()
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self.changed.wait(), left)
        return self.arrived.pop(sequence)


def pct(values: list[float], p: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(p / 100 * len(ordered)) - 1))]


async def command_times(
    endpoint: TimedEndpoint, transport: Transport, samples: int, hz: float
) -> list[float]:
    """ms from send to the endpoint, `samples` zero velocities one at a time (after a warm-up)."""
    from asimov_cli.sim import SimConfig, SimRobot, SimRunner

    config = SimConfig(protocol=WireProtocol.SDK, telemetry_hz=hz, velocity_timeout_s=2.0)
    robot = SimRobot(config)
    times: list[float] = []
    async with SimRunner(robot, endpoint), RobotSession(transport) as session:
        await session.wait_for_telemetry(10)
        for i in range(samples + 20):
            t0 = time.perf_counter_ns()
            sent = await session.send(codec.zero_velocity())
            t1 = await endpoint.wait(sent.sequence)
            if t1 is not None and i >= 20:
                times.append((t1 - t0) / 1e6)
            await asyncio.sleep(0.002)  # the link goes idle between commands, as in use
    return times


@contextlib.asynccontextmanager
async def udp_edge() -> AsyncIterator[TimedEndpoint]:
    from asimov_cli.sim.version_http import serve_version
    from asimov_cli.transports.udp_robot import UdpRobotEndpoint
    from asimov_cli.wire.udp_lane import VERSION_PORT

    async with serve_version(EDGE, VERSION_PORT, "asimov_1", "0.2.3"):
        yield TimedEndpoint(UdpRobotEndpoint(bind=EDGE, state_host=HERE))


async def udp_commands(samples: int) -> list[float]:
    from asimov_cli.transports.udp import UdpTransport

    async with udp_edge() as endpoint:
        return await command_times(endpoint, UdpTransport(EDGE), samples, 200.0)


async def livekit_commands(server: harness.LiveKitServer, samples: int) -> list[float]:
    from asimov_cli.sim import SimConfig, SimRobot
    from asimov_cli.transports.livekit import LiveKitRobotEndpoint, LiveKitTransport, mint_token

    room = "bench-udp-lane"
    robot_token = mint_token(server.api_key, server.api_secret, room, "robot", robot=True)
    info = SimRobot(SimConfig(protocol=WireProtocol.SDK)).system_info
    inner = LiveKitRobotEndpoint(
        server.url, robot_token, protocol=WireProtocol.SDK, system_info=info
    )
    client = mint_token(server.api_key, server.api_secret, room, "bench-client")
    transport = LiveKitTransport(server.url, client, protocol=WireProtocol.SDK)
    return await command_times(TimedEndpoint(inner), transport, samples, 10.0)


def cpu_of_tail(env: dict[str, str], sim: list[str], client: list[str], seconds: float) -> str:
    """`asimov tail telemetry --json` against `asimov sim SIM`: its CPU share and lines/s."""
    asimov = [sys.executable, "-m", "asimov_cli"]
    robot = subprocess.Popen([*asimov, "sim", *sim], env=env, stderr=subprocess.PIPE, text=True)
    try:
        assert robot.stderr is not None
        for line in robot.stderr:
            if line.startswith("asimov sim: "):
                break
        threading.Thread(target=robot.stderr.read, daemon=True).start()
        tail = subprocess.Popen(
            [*asimov, *client, "tail", "telemetry", "--json"],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )
        count = [0]

        def drain() -> None:
            assert tail.stdout is not None
            for _ in tail.stdout:
                count[0] += 1

        threading.Thread(target=drain, daemon=True).start()
        try:
            deadline = time.monotonic() + 30
            while count[0] == 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(2.0)  # past start-up
            cpu0, lines0, wall0 = _cpu_s(tail.pid), count[0], time.monotonic()
            time.sleep(seconds)
            cpu1, lines1, wall1 = _cpu_s(tail.pid), count[0], time.monotonic()
        finally:
            tail.terminate()
            tail.wait(10)
    finally:
        robot.terminate()
        robot.wait(10)
    share, rate = (cpu1 - cpu0) / (wall1 - wall0), (lines1 - lines0) / (wall1 - wall0)
    return f"{share:.3f} {rate:.1f}"


def _cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=500, help="commands per lane (500)")
    parser.add_argument("--seconds", type=float, default=10.0, help="CPU window per lane (10)")
    args = parser.parse_args()
    try:
        with harness.livekit_server() as server:
            server.enter()
            env = harness.cli_env()
            udp_sim = ["--udp", "--bind", EDGE, "--state-host", HERE]
            udp_cpu = cpu_of_tail(env, udp_sim, ["--udp", EDGE], args.seconds)
            keys = server.room_options("bench-tail")
            lk_cpu = cpu_of_tail(env, [*keys, "--protocol", "sdk"], keys, args.seconds)
            udp_ms = asyncio.run(udp_commands(args.samples))
            lk_ms = asyncio.run(livekit_commands(server, args.samples))
            server.check_threads()
    except harness.HarnessUnavailable as exc:
        print(f"udp_lane: no namespace or livekit-server: {exc}", file=sys.stderr)
        return 1
    (cpu, rate), (lk, lk_rate) = udp_cpu.split(), lk_cpu.split()
    print(f"udp tail --json: {cpu} of a core at {rate} lines/s")
    print(f"livekit tail --json: {lk} of a core at {lk_rate} lines/s")
    for name, ms in (("udp", udp_ms), ("livekit", lk_ms)):
        print(f"{name} cmd: n={len(ms)} p50={pct(ms, 50):.3f} ms p99={pct(ms, 99):.3f} ms")
    print(
        f"cpu_200hz={cpu} cmd_p50_ms={pct(udp_ms, 50):.3f} cmd_p99_ms={pct(udp_ms, 99):.3f} "
        f"livekit_cpu_10hz={lk} livekit_cmd_p50_ms={pct(lk_ms, 50):.3f} "
        f"livekit_cmd_p99_ms={pct(lk_ms, 99):.3f}"
    )
    return 0


if __name__ == "__main__":
    exit_process(main())  # the SDK's native threads must not outlive the interpreter
