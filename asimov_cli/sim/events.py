"""System events of the simulated edge: diagnostics, controller changes and errors.

Events are built when they happen and queued; `SimRunner` sends them on the
reliable system channel. Every event gets the next sequence number and the
edge clock's timestamp when it is built.

Diagnostics, every `diagnostics_every_s`, look like a running edge's:

- CAN: each bus carries one frame per motor per control-loop cycle (500 Hz)
  in every mode, with a rare lost frame or error frame.
- ONNX: the locomotion network runs at 50 Hz in MOVE/POLICY only (facts §3;
  STAND has no balance loop and a trajectory session no network). At boot the
  edge runs it `ONNX_WARMUP_RUNS` times to warm it up, so `onnx_count` starts
  there. `onnx_avg_ms` / `onnx_max_ms` are those of the last window (between
  two diagnostics) in which the network ran; the warm-up's until it runs
  again, so a fresh robot in STAND reports the warm-up figures, not zeros.
- controller: "cloud" from the first command, "" again after
  `controller_timeout_s` link seconds without one.

The SDK protocol has no events: a robot that speaks it builds none to send,
and RobotState carries the same counters (`health`) in every frame.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass

from asimov_cli.sim.config import CAN_BUS_MOTORS, CONTROL_LOOP_HZ, POLICY_HZ, SimConfig
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire.protocols import WireProtocol

CLOUD = "cloud"

PERIODIC_ERRORS: tuple[tuple[pb.Subsystem, str, str], ...] = (
    (pb.SUBSYSTEM_CAMERA, "CAMERA_OPEN_FAILED", "simulated: camera device busy"),
    (pb.SUBSYSTEM_FW_LINK, "FW_LINK_TIMEOUT", "simulated: firmware frame late"),
    (pb.SUBSYSTEM_MIC, "MIC_OVERRUN", "simulated: audio buffer overrun"),
)
"""What `error_every_s` emits, chosen by the seeded generator."""

ONNX_WARMUP_RUNS = 20
"""Inferences the edge runs at boot to warm up the policy network."""


@dataclass(frozen=True)
class Health:
    """The edge's counters now: CAN per bus, and the policy network's timing."""

    can: tuple[pb.CanBusHealth, ...]
    onnx_avg_ms: float
    onnx_max_ms: float
    onnx_count: int


@dataclass
class _Bus:
    motors: int
    sent: float = 0.0
    missed: int = 0
    errors: int = 0
    bus_offs: int = 0


class EdgeEvents:
    """The edge's event source: call `step` as sim time passes, `pop` to collect events."""

    def __init__(self, config: SimConfig, rng: random.Random, clock_us: Callable[[], int]) -> None:
        self._config = config
        self._rng = rng
        self._clock_us = clock_us
        self._sequence = 0
        self._sends = config.protocol is WireProtocol.CLOUD
        self._pending: list[pb.EdgeEvent] = []
        self._buses = [_Bus(motors) for motors in CAN_BUS_MOTORS]
        self.onnx_count = float(ONNX_WARMUP_RUNS)
        self._window_inferences = 0.0
        # The first runs allocate and page in the model: a slower average, a long worst case.
        warm_avg = rng.uniform(2.6, 3.2)
        self._onnx_ms = (warm_avg, warm_avg + rng.uniform(6.0, 10.0))
        self.controller = ""
        self._last_command_link_s = 0.0
        self._next_diagnostics_s = config.diagnostics_every_s
        self._next_error_s = config.error_every_s

    # ------------------------------------------------------------ queueing
    def _emit(self, event: pb.EdgeEvent) -> pb.EdgeEvent:
        self._sequence = (self._sequence + 1) & 0xFFFFFFFF
        event.timestamp_us = self._clock_us()
        event.sequence = self._sequence
        if self._sends:
            self._pending.append(event)
        return event

    def pop(self) -> list[pb.EdgeEvent]:
        """The events built since the last call, oldest first."""
        events, self._pending = self._pending, []
        return events

    @property
    def pending(self) -> bool:
        """True when events are waiting to be sent."""
        return bool(self._pending)

    # ------------------------------------------------------------- sources
    def error(self, subsystem: pb.Subsystem, code: str, message: str) -> pb.EdgeEvent:
        """Queue an EdgeError."""
        return self._emit(
            pb.EdgeEvent(error=pb.EdgeError(subsystem=subsystem, code=code, message=message))
        )

    def command_received(self, link_s: float) -> None:
        """A command arrived: the cloud holds (or takes) control."""
        self._last_command_link_s = link_s
        if self.controller != CLOUD:
            self._controller_change(CLOUD, "acquired")

    def _controller_change(self, current: str, reason: str) -> None:
        previous, self.controller = self.controller, current
        self._emit(
            pb.EdgeEvent(
                controller=pb.ControllerEvent(previous=previous, current=current, reason=reason)
            )
        )

    def step(self, dt: float, sim_s: float, link_s: float, policy_running: bool) -> None:
        """Advance counters by `dt` sim seconds and queue whatever became due."""
        for bus in self._buses:
            bus.sent += bus.motors * CONTROL_LOOP_HZ * dt
        if policy_running:
            self.onnx_count += POLICY_HZ * dt
            self._window_inferences += POLICY_HZ * dt
        if (
            self.controller == CLOUD
            and link_s - self._last_command_link_s > self._config.controller_timeout_s
        ):
            self._controller_change("", "timeout")
        if sim_s >= self._next_diagnostics_s - 1e-9:
            self._next_diagnostics_s += self._config.diagnostics_every_s
            self._emit(pb.EdgeEvent(diagnostics=self._diagnostics()))
        every = self._config.error_every_s
        due = self._next_error_s
        if every is not None and due is not None and sim_s >= due - 1e-9:
            self._next_error_s = due + every
            self.error(*self._rng.choice(PERIODIC_ERRORS))

    def health(self) -> Health:
        """The CAN and ONNX counters as they stand (no event, nothing random)."""
        can = tuple(
            pb.CanBusHealth(
                frames_sent=int(bus.sent),
                frames_received=max(0, int(bus.sent) - bus.missed),
                errors=bus.errors,
                bus_offs=bus.bus_offs,
            )
            for bus in self._buses
        )
        avg, peak = self._onnx_ms
        return Health(can, avg, peak, int(self.onnx_count))

    def _diagnostics(self) -> pb.EdgeDiagnostics:
        for bus in self._buses:
            # A rare lost frame or error frame, so the counters look alive.
            if self._rng.random() < 0.05:
                bus.missed += 1
            if self._rng.random() < 0.02:
                bus.errors += 1
        if self._window_inferences >= 1.0:
            avg = self._rng.uniform(2.0, 2.4)
            self._onnx_ms = (avg, avg + self._rng.uniform(0.3, 1.5))
        self._window_inferences = 0.0
        health = self.health()
        return pb.EdgeDiagnostics(
            can_health=health.can,
            onnx_avg_ms=health.onnx_avg_ms,
            onnx_max_ms=health.onnx_max_ms,
            onnx_count=health.onnx_count,
            controller=self.controller,
            provisioned=True,
            cloud_connected=True,
            ble_connected=False,
            camera_active=self._config.camera_active,
            mic_active=self._config.mic_active,
        )
