"""System events of the simulated robot: diagnostics, controller changes, errors."""

from __future__ import annotations

import itertools

from asimov_protocol.v1 import edge_cloud_pb2 as vendor

from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.sim.events import ONNX_WARMUP_RUNS
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb


def send(sim: SimRobot, body: codec.CommandBody) -> None:
    payload = codec.CommandEncoder().envelope(body).SerializeToString()
    sim.handle_command(payload, codec.now_us())


def run(sim: SimRobot, seconds: float) -> list[pb.EdgeEvent]:
    events = []
    for _ in range(round(seconds * 10)):
        sim.step(0.1)
        events += sim.pop_events()
    return events


def of_kind(events: list[pb.EdgeEvent], kind: str) -> list[pb.EdgeEvent]:
    return [e for e in events if e.WhichOneof("event") == kind]


def test_diagnostics_every_second_with_growing_can_counters() -> None:
    sim = SimRobot(SimConfig())
    events = run(sim, 10.5)
    diagnostics = of_kind(events, "diagnostics")
    assert len(diagnostics) == 10
    assert [e.sequence for e in events] == list(range(1, len(events) + 1))
    sent = [[bus.frames_sent for bus in e.diagnostics.can_health] for e in diagnostics]
    assert all(len(buses) == 4 for buses in sent)
    for earlier, later in itertools.pairwise(sent):
        assert all(a < b for a, b in zip(earlier, later, strict=True))
    last = diagnostics[-1].diagnostics
    assert last.provisioned and last.cloud_connected and not last.ble_connected
    assert last.camera_active and last.mic_active
    assert all(b.frames_received <= b.frames_sent for b in last.can_health)


def test_a_fresh_standing_robot_reports_its_onnx_warm_up() -> None:
    sim = SimRobot(SimConfig())
    first, second = (e.diagnostics for e in of_kind(run(sim, 2.05), "diagnostics"))
    assert first.onnx_count == second.onnx_count == ONNX_WARMUP_RUNS  # no network in STAND
    assert 2.0 < first.onnx_avg_ms < first.onnx_max_ms < 20.0
    assert (second.onnx_avg_ms, second.onnx_max_ms) == (first.onnx_avg_ms, first.onnx_max_ms)


def test_onnx_count_grows_only_while_the_policy_runs() -> None:
    sim = SimRobot(SimConfig())
    run(sim, 2.05)
    events = []
    for _ in range(20):
        send(sim, codec.velocity(vx=0.3))
        sim.step(0.1)
        events += sim.pop_events()
    walking = of_kind(events, "diagnostics")[-1].diagnostics
    assert 50 <= walking.onnx_count - ONNX_WARMUP_RUNS <= 100  # 50 Hz while in MOVE/POLICY
    assert 2.0 <= walking.onnx_avg_ms <= walking.onnx_max_ms < 5.0
    assert sim.mode is RobotMode.MOVE
    send(sim, codec.mode("STAND"))
    before, after = (e.diagnostics for e in of_kind(run(sim, 2.05), "diagnostics"))
    assert after.onnx_count == before.onnx_count  # stopped with the policy
    assert (after.onnx_avg_ms, after.onnx_max_ms) == (before.onnx_avg_ms, before.onnx_max_ms)


def test_controller_acquired_on_first_command_and_times_out() -> None:
    sim = SimRobot(SimConfig(controller_timeout_s=1.0, diagnostics_every_s=0.5))
    before = of_kind(run(sim, 1.05), "diagnostics")[-1].diagnostics
    assert before.controller == ""
    send(sim, codec.mode("STAND"))
    send(sim, codec.mode("STAND"))
    acquired = of_kind(sim.pop_events(), "controller")
    assert [
        (e.controller.previous, e.controller.current, e.controller.reason) for e in acquired
    ] == [("", "cloud", "acquired")]
    events = run(sim, 0.8)
    assert not of_kind(events, "controller")
    assert of_kind(events, "diagnostics")[-1].diagnostics.controller == "cloud"
    events = run(sim, 0.5)
    (timeout,) = of_kind(events, "controller")
    assert (timeout.controller.previous, timeout.controller.current) == ("cloud", "")
    assert timeout.controller.reason == "timeout"
    send(sim, codec.zero_velocity())
    (again,) = of_kind(sim.pop_events(), "controller")
    assert again.controller.reason == "acquired"


def test_injected_error_speaks_the_makers_bytes() -> None:
    sim = SimRobot(SimConfig())
    sim.inject_error(pb.SUBSYSTEM_CAMERA, "CAMERA_OPEN_FAILED", "device /dev/video0 busy")
    (event,) = sim.pop_events()
    theirs = vendor.EdgeEvent.FromString(event.SerializeToString())
    assert theirs.WhichOneof("event") == "error"
    assert vendor.Subsystem.Name(theirs.error.subsystem) == "SUBSYSTEM_CAMERA"
    assert theirs.error.code == "CAMERA_OPEN_FAILED"
    assert theirs.error.message == "device /dev/video0 busy"
    assert (theirs.timestamp_us, theirs.sequence) == (event.timestamp_us, 1)


def test_error_every_s_emits_periodic_errors() -> None:
    sim = SimRobot(SimConfig(error_every_s=2.0))
    errors = of_kind(run(sim, 6.5), "error")
    assert len(errors) == 3
    assert all(e.error.code for e in errors)
    assert not of_kind(run(SimRobot(SimConfig()), 6.5), "error")
