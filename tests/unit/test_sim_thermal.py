"""Motor heating and the temperature alerts of the simulated firmware (driven by step())."""

from __future__ import annotations

import pytest

from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

OVERTEMP = 2
TEMP_HIGH = 17


class Walker:
    def __init__(self, robot: SimRobot) -> None:
        self.robot = robot
        self.encoder = codec.CommandEncoder()

    def send(self, body: codec.CommandBody) -> bool:
        payload = self.encoder.envelope(body).SerializeToString()
        record = self.robot.handle_command(payload, codec.now_us())
        return record is not None and record.applied

    def tick(self, vx: float | None) -> pb.EdgeTelemetry:
        if vx is not None and self.robot.mode is RobotMode.MOVE:
            self.send(codec.velocity(vx=vx))
        self.robot.step(0.1)
        return self.robot.make_telemetry()


def alerts(frame: pb.EdgeTelemetry, alert_id: int) -> list[pb.FirmwareAlert]:
    return [a for a in frame.active_alerts if a.id == alert_id]


def sprint_until_overtemp(sim: SimRobot) -> tuple[Walker, pb.EdgeTelemetry, float]:
    walker = Walker(sim)
    walker.send(codec.velocity(vx=2.0))
    hottest_before = 0.0
    for _ in range(3000):
        hottest_before = max(sim.thermal.temps)
        frame = walker.tick(vx=2.0)
        if alerts(frame, OVERTEMP):
            return walker, frame, hottest_before
    raise AssertionError("never overheated")


def test_walking_heats_the_legs_and_standing_does_not() -> None:
    sim = SimRobot(SimConfig())
    walker = Walker(sim)
    for _ in range(300):
        walker.tick(vx=None)
    assert max(sim.thermal.temps) < 40.0
    walker.send(codec.velocity(vx=1.0))
    for _ in range(600):
        walker.tick(vx=1.0)
    legs, upper = sim.thermal.temps[:12], sim.thermal.temps[12:]
    assert max(legs) > 50.0 and max(upper) < 35.0


def test_overtemp_trips_at_80_and_forces_damp() -> None:
    sim = SimRobot(SimConfig())
    _, frame, hottest_before = sprint_until_overtemp(sim)
    assert hottest_before < 80.0
    (alert,) = alerts(frame, OVERTEMP)
    assert alert.source_id < 12  # a leg motor
    assert (alert.severity, alert.threshold, alert.value) == (0, 80, 80)
    assert 0 < alert.first_set_us <= frame.fw_timestamp_us + 10_000
    assert alert.first_set_us < frame.timestamp_us  # firmware clock, not the epoch
    assert frame.fw_mode == pb.FW_MODE_DAMP
    assert frame.error_flags & 1 and frame.error_flags & (1 << (1 + OVERTEMP))
    assert alerts(frame, TEMP_HIGH)  # the warning is independent and also set


def test_overtemp_clears_below_70_and_the_fault_bits_stay() -> None:
    sim = SimRobot(SimConfig())
    walker, frame, _ = sprint_until_overtemp(sim)
    motor = alerts(frame, OVERTEMP)[0].source_id
    first_set = alerts(frame, OVERTEMP)[0].first_set_us
    assert not walker.send(codec.mode("STAND"))  # refused while over temperature
    frame = walker.tick(vx=None)
    while sim.thermal.temps[motor] >= 70.0:
        (still,) = alerts(frame, OVERTEMP)  # hysteresis: still set between 70 and 80
        assert still.first_set_us == first_set and still.value == 80
        frame = walker.tick(vx=None)
    assert not alerts(frame, OVERTEMP)
    assert frame.error_flags & 1 and frame.error_flags & (1 << (1 + OVERTEMP))
    assert walker.send(codec.mode("STAND"))


def test_temp_high_warning_trips_at_60_and_clears_below_55() -> None:
    sim = SimRobot(SimConfig())
    walker = Walker(sim)
    walker.send(codec.velocity(vx=1.5))
    frame = walker.tick(vx=1.5)
    while not alerts(frame, TEMP_HIGH):
        assert max(sim.thermal.temps) < 60.5
        frame = walker.tick(vx=1.5)
    (warning,) = alerts(frame, TEMP_HIGH)
    assert (warning.severity, warning.threshold) == (1, 60)
    assert sim.thermal.temps[warning.source_id] >= 60.0
    walker.send(codec.mode("STAND"))
    motor = warning.source_id
    frame = walker.tick(vx=None)
    while sim.thermal.temps[motor] >= 55.0:
        assert any(a.source_id == motor for a in alerts(frame, TEMP_HIGH))
        frame = walker.tick(vx=None)
    assert not any(a.source_id == motor for a in alerts(frame, TEMP_HIGH))
    assert frame.error_flags == 0  # a warning latches nothing
    assert frame.fw_mode == pb.FW_MODE_STAND


def test_time_scale_speeds_up_heating_per_real_second() -> None:
    # The runner steps sim time = real time x time_scale; the model only sees sim time.
    slow, fast = SimRobot(SimConfig()), SimRobot(SimConfig(time_scale=50.0))
    for sim, steps in ((slow, 10), (fast, 10)):
        walker = Walker(sim)
        walker.send(codec.velocity(vx=2.0))
        for _ in range(steps):
            sim.step(0.1 * sim.config.time_scale)
            walker.send(codec.velocity(vx=2.0))
    assert fast.error_flags & (1 << (1 + OVERTEMP))
    assert max(slow.thermal.temps) < 60.0 and slow.error_flags == 0


def test_hot_joint_raises_overtemp_on_the_first_frame_and_forces_damp() -> None:
    sim = SimRobot(SimConfig(hot_joint=3))
    frame = sim.make_telemetry()
    (alert,) = alerts(frame, OVERTEMP)
    assert (alert.source_id, alert.value, alert.threshold) == (3, 85, 80)
    assert frame.fw_mode == pb.FW_MODE_DAMP
    assert frame.error_flags == 1 | (1 << (1 + OVERTEMP))  # DAMP latched
    assert [d.reason for d in sim.auto_damps] == ["motor 3 over temperature"]
    assert not Walker(sim).send(codec.mode("STAND"))  # refused while over temperature
    temps = []
    for _ in range(100):
        sim.step(0.1)
        temps.append(sim.thermal.temps[3])
    assert temps == sorted(temps, reverse=True) and temps[-1] < 85.0  # limp: it cools


def test_hot_joint_at_65_is_only_a_warning() -> None:
    sim = SimRobot(SimConfig(hot_joint=20, hot_joint_c=65.0))
    frame = sim.make_telemetry()
    assert [(a.id, a.source_id, a.severity) for a in frame.active_alerts] == [(TEMP_HIGH, 20, 1)]
    assert frame.fw_mode == pb.FW_MODE_STAND and frame.error_flags == 0


@pytest.mark.parametrize(
    ("knobs", "message"),
    [
        ({"hot_joint": 25}, "hot_joint must be a motor index 0..24"),
        ({"hot_joint": -1}, "hot_joint must be a motor index 0..24"),
        ({"hot_joint": True}, "hot_joint must be a motor index 0..24"),
        ({"hot_joint": 3, "hot_joint_c": float("nan")}, "hot_joint_c must be within"),
        ({"hot_joint_c": 500.0}, "hot_joint_c must be within"),
    ],
)
def test_hot_joint_knobs_are_validated(knobs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        SimConfig(**knobs)  # type: ignore[arg-type]
