"""The simulated robot's DAMP/STAND/MOVE state machine, arming, watchdog and motion."""

from __future__ import annotations

import math
import statistics

from asimov_cli.model.joints import JOINT_INDEX
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import ReceivedCommand, SimConfig, SimRobot
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

CLOCK_US = 1_700_000_000_000_000


class Wire:
    """Sends command bodies to a robot as the real envelope bytes."""

    def __init__(self, robot: SimRobot) -> None:
        self.robot = robot
        self.encoder = codec.CommandEncoder(lambda: CLOCK_US)

    def send(self, body: codec.CommandBody) -> ReceivedCommand:
        payload = self.encoder.envelope(body).SerializeToString()
        record = self.robot.handle_command(payload, CLOCK_US)
        assert record is not None
        return record

    def walk(self, seconds: float, vx: float = 0.0, vyaw: float = 0.0) -> None:
        """Re-send a velocity at 10 Hz, as the vendor SDK does, for `seconds` of sim time."""
        for _ in range(round(seconds * 10)):
            self.send(codec.velocity(vx=vx, vyaw=vyaw))
            self.robot.step(0.1)


def robot(**knobs: object) -> tuple[SimRobot, Wire]:
    sim = SimRobot(SimConfig(**knobs), clock_us=lambda: CLOCK_US)  # type: ignore[arg-type]
    return sim, Wire(sim)


def fw_mode(sim: SimRobot) -> str:
    return pb.FirmwareMode.Name(sim.make_telemetry().fw_mode)


def stand_distance(sim: SimRobot) -> float:
    return max(abs(p - s) for p, s in zip(sim.body.pos, STAND_POSE, strict=True))


def test_in_process_robot_starts_standing_and_armed() -> None:
    sim, _ = robot()
    assert sim.mode is RobotMode.STAND and sim.armed
    assert fw_mode(sim) == "FW_MODE_STAND"


def test_velocity_in_armed_stand_enters_move_at_once() -> None:
    sim, wire = robot()
    record = wire.send(codec.velocity(vx=0.3))
    assert record.applied and record.mode_after is RobotMode.MOVE
    assert fw_mode(sim) == "FW_MODE_MOVE"


def test_velocity_in_damp_is_ignored() -> None:
    sim, wire = robot(start_mode=RobotMode.DAMP)
    record = wire.send(codec.velocity(vx=0.3))
    sim.step(1.0)
    assert not record.applied and "DAMP" in record.note
    assert fw_mode(sim) == "FW_MODE_DAMP"


def test_velocity_before_arming_is_ignored_and_accepted_after_the_hold() -> None:
    sim, wire = robot(armed=False)
    first = wire.send(codec.velocity(vx=0.3))
    assert not first.applied and sim.mode is RobotMode.STAND
    sim.step(0.3)
    assert not sim.armed
    sim.step(0.3)
    assert sim.armed
    assert wire.send(codec.velocity(vx=0.3)).applied
    assert sim.mode is RobotMode.MOVE


def test_stand_from_damp_reports_stand_at_once_and_ramps_for_two_seconds() -> None:
    sim, wire = robot(start_mode=RobotMode.DAMP)
    sim.step(2.0)
    lying = stand_distance(sim)
    assert sim.body.gravity()[2] > -0.5  # lying down
    record = wire.send(codec.mode("STAND"))
    assert record.applied and record.mode_after is RobotMode.STAND
    assert fw_mode(sim) == "FW_MODE_STAND" and sim.ramping
    sim.step(1.0)
    assert fw_mode(sim) == "FW_MODE_STAND" and sim.ramping
    assert 0.3 * lying < stand_distance(sim) < 0.7 * lying  # half-way, on a straight line
    assert not wire.send(codec.velocity(vx=0.3)).applied  # not upright for 0.5 s yet
    sim.step(0.95)
    assert sim.ramping
    sim.step(0.1)
    assert not sim.ramping and stand_distance(sim) < 0.02
    assert sim.make_telemetry().imu_gravity[2] < -0.87
    assert sim.armed  # upright since ~1.3 s into the ramp
    assert wire.send(codec.velocity(vx=0.3)).applied


def test_velocity_once_armed_during_the_ramp_ends_it_and_walks() -> None:
    sim, wire = robot(start_mode=RobotMode.DAMP)
    wire.send(codec.mode("STAND"))
    sim.step(1.9)
    assert sim.ramping and sim.armed  # the ramp is advisory (facts §3)
    record = wire.send(codec.velocity(vx=0.3))
    assert record.applied and record.mode_after is RobotMode.MOVE and not sim.ramping


def test_stand_from_move_ramps_back_to_the_stand_pose_still_armed() -> None:
    sim, wire = robot()
    wire.walk(1.0, vx=0.5)
    assert stand_distance(sim) > 0.05  # mid-stride
    record = wire.send(codec.mode("STAND"))
    assert record.mode_after is RobotMode.STAND and "ramp" in record.note
    assert fw_mode(sim) == "FW_MODE_STAND" and sim.ramping and sim.armed
    sim.step(2.05)
    assert not sim.ramping and stand_distance(sim) < 0.02
    assert fw_mode(sim) == "FW_MODE_STAND" and sim.armed
    assert sim.body.walk.speed < 0.05


def test_stand_in_stand_changes_nothing() -> None:
    sim, wire = robot()
    record = wire.send(codec.mode("STAND"))
    assert record.applied and record.note == "already in STAND" and not sim.ramping
    sim.step(0.5)
    assert stand_distance(sim) < 0.01 and sim.armed


def test_damp_from_stand_collapses_without_a_fall_alert() -> None:
    sim, wire = robot()
    wire.send(codec.mode("DAMP"))
    assert fw_mode(sim) == "FW_MODE_DAMP"
    sim.step(2.0)
    frame = sim.make_telemetry()
    assert frame.imu_gravity[2] > -0.5
    assert max(frame.joint_current) < 0.2
    assert frame.error_flags == 0 and not frame.active_alerts


def test_damp_from_move_is_a_detected_fall() -> None:
    sim, wire = robot()
    wire.walk(1.0, vx=0.5)
    wire.send(codec.mode("DAMP"))
    sim.step(2.0)
    frame = sim.make_telemetry()
    assert frame.fw_mode == pb.FW_MODE_DAMP
    assert [a.id for a in frame.active_alerts] == [7]  # FALL_DETECTED
    assert frame.error_flags == 1 << (1 + 7)
    # Standing it up again clears the alert but not the sticky bit.
    wire.send(codec.mode("STAND"))
    sim.step(2.0)
    frame = sim.make_telemetry()
    assert not frame.active_alerts and frame.error_flags == 1 << 8


def test_zero_velocity_keeps_move_but_stops_walking() -> None:
    sim, wire = robot()
    wire.walk(1.0, vx=1.0)
    assert sim.body.walk.speed > 0.5
    wire.walk(2.0, vx=0.0)
    assert sim.mode is RobotMode.MOVE and sim.body.walk.speed < 0.01


def test_velocity_watchdog_stops_walking_after_half_a_second() -> None:
    sim, wire = robot()
    wire.send(codec.velocity(vx=0.8))
    sim.step(0.4)
    assert sim.walking_velocity.vx == codec.velocity(vx=0.8).vx
    sim.step(0.2)
    assert sim.walking_velocity.vx == 0.0 and sim.mode is RobotMode.MOVE


def test_watchdog_counts_link_time_not_sim_time() -> None:
    sim, wire = robot(time_scale=10.0)
    sim.step(3.0)
    wire.send(codec.velocity(vx=0.8))
    sim.step(4.0)  # 0.4 real seconds
    assert sim.walking_velocity.vx > 0.0
    sim.step(2.0)
    assert sim.walking_velocity.vx == 0.0


def test_modes_are_decoded_by_name_not_number() -> None:
    sim, wire = robot()
    damp = wire.send(pb.ModeCommand(mode=pb.MODE_DAMP))  # 1 on the command enum
    assert damp.mode_after is RobotMode.DAMP
    assert sim.make_telemetry().fw_mode == pb.FW_MODE_DAMP == 0  # 0 on the telemetry enum
    unknown = wire.send(pb.ModeCommand(mode=7))  # type: ignore[arg-type]
    assert not unknown.applied and "unknown mode" in unknown.note


def _hip_pitch_spread(vx: float) -> float:
    sim, wire = robot()
    samples = []
    for _ in range(30):
        wire.walk(0.1, vx=vx)
        samples.append(sim.make_telemetry().joint_pos[JOINT_INDEX["L_Hip_Pitch"]])
    return statistics.pstdev(samples[10:])


def test_gait_swings_the_legs_in_proportion_to_speed() -> None:
    still, slow, fast = _hip_pitch_spread(0.0), _hip_pitch_spread(0.3), _hip_pitch_spread(1.0)
    assert still < 0.005 < slow < fast


def test_currents_are_higher_walking_than_standing() -> None:
    sim, wire = robot()
    sim.step(0.5)
    standing = sum(sim.body.current[:12])
    wire.walk(1.0, vx=1.0)
    assert sum(sim.body.current[:12]) > 2 * standing


def test_yaw_integrates_the_turn_rate() -> None:
    sim, wire = robot()
    wire.walk(2.0, vyaw=0.5)
    w, _, _, z = sim.make_telemetry().imu_quat
    yaw = 2 * math.atan2(z, w)
    assert 0.7 < yaw < 1.0  # 0.5 rad/s for 2 s, less the 0.3 s spin-up
    assert abs(sim.make_telemetry().imu_gyro[2] - 0.5) < 0.05
