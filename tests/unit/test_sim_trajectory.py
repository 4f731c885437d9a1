"""Trajectory requests on the simulated robot: schedules, limits, and MOVE/TRAJECTORY sessions."""

from __future__ import annotations

import pytest

from asimov_cli.model.joints import JOINT_INDEX, ankle_pitch_roll
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import ReceivedCommand, SimConfig, SimRobot
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

ELBOW = JOINT_INDEX["L_Elbow"]
KNEE = JOINT_INDEX["L_Knee"]
ANKLE_A, ANKLE_B = JOINT_INDEX["L_Ankle_A"], JOINT_INDEX["L_Ankle_B"]


def pose(**joints: float) -> list[float]:
    positions = list(STAND_POSE)
    for name, value in joints.items():
        positions[JOINT_INDEX[name]] = value
    return positions


def send(sim: SimRobot, body: codec.CommandBody) -> ReceivedCommand:
    payload = codec.CommandEncoder().envelope(body).SerializeToString()
    record = sim.handle_command(payload, codec.now_us())
    assert record is not None
    return record


def hold(positions: list[float], upper_only: bool = False) -> pb.TrajectoryRequest:
    return codec.full_trajectory([codec.joint_segment(positions)], upper_only=upper_only)


def stream(sim: SimRobot, request: pb.TrajectoryRequest, seconds: float, hz: float = 50.0) -> None:
    """Re-send `request` at `hz` for `seconds` of sim time, as a client keeps a session alive."""
    for _ in range(round(seconds * hz)):
        send(sim, request)
        sim.step(1.0 / hz)


def test_a_trajectory_in_stand_starts_a_session_reported_as_move() -> None:
    sim = SimRobot(SimConfig())
    record = send(sim, hold(pose(L_Elbow=1.0)))
    assert record.applied and record.mode_after is RobotMode.MOVE
    assert sim.in_trajectory_session
    assert sim.make_telemetry().fw_mode == pb.FW_MODE_MOVE
    stream(sim, hold(pose(L_Elbow=1.0)), 0.5)
    assert abs(sim.body.pos[ELBOW] - 1.0) < 0.01
    assert sim.body.gravity()[2] < -0.99  # a stiff upright body stays up


def test_a_trajectory_straight_from_damp_drives_the_limp_body_at_once() -> None:
    sim = SimRobot(SimConfig(start_mode=RobotMode.DAMP))
    sim.step(1.0)
    record = send(sim, hold(pose(L_Elbow=1.0, L_Knee=0.8)))
    assert record.applied and record.mode_after is RobotMode.MOVE
    assert sim.make_telemetry().fw_mode == pb.FW_MODE_MOVE
    sim.step(0.15)
    assert abs(sim.body.pos[ELBOW] - 1.0) < 0.01 and abs(sim.body.pos[KNEE] - 0.8) < 0.01
    assert sim.body.gravity()[2] > -0.5  # PD on, but nothing stands it up


def test_each_segment_is_a_target_for_its_duration_and_the_last_is_held() -> None:
    sim = SimRobot(SimConfig())
    first = codec.joint_segment(pose(L_Elbow=1.0, L_Knee=0.8), duration=0.1)
    second = codec.joint_segment(pose(L_Elbow=0.6, L_Knee=0.8), duration=0.1)
    assert send(sim, codec.full_trajectory([first, second])).note == ""
    sim.step(0.09)
    assert abs(sim.body.pos[ELBOW] - 1.0) < 0.05 and abs(sim.body.pos[KNEE] - 0.8) < 0.05
    sim.step(0.1)
    assert abs(sim.body.pos[ELBOW] - 0.6) < 0.05


def test_each_request_replaces_the_schedule_from_its_arrival() -> None:
    sim = SimRobot(SimConfig())
    first = codec.joint_segment(pose(L_Elbow=0.5), duration=0.05)
    send(sim, codec.full_trajectory([first, codec.joint_segment(pose(L_Elbow=1.2))]))
    sim.step(0.15)
    assert abs(sim.body.pos[ELBOW] - 1.2) < 0.05
    send(sim, hold(pose(L_Elbow=0.2)))
    sim.step(0.15)
    assert abs(sim.body.pos[ELBOW] - 0.2) < 0.01


def test_session_auto_damps_200_ms_after_the_last_packet_and_a_standing_robot_falls() -> None:
    sim = SimRobot(SimConfig())
    stream(sim, hold(pose(L_Elbow=1.0)), 1.0)
    last_packet = sim.link_time - 0.02  # the stream stepped once after its last send
    sim.step(0.17)
    assert sim.mode is RobotMode.MOVE and sim.in_trajectory_session
    sim.step(1.0)  # one long step: split at the deadline, so the DAMP is not late
    (damp,) = sim.auto_damps
    assert damp.reason == "trajectory session timeout"
    assert damp.link_s - last_packet == pytest.approx(0.2, abs=1e-6)
    assert sim.mode is RobotMode.DAMP and not sim.in_trajectory_session
    sim.step(1.5)
    frame = sim.make_telemetry()
    assert frame.fw_mode == pb.FW_MODE_DAMP
    assert [a.id for a in frame.active_alerts] == [7]  # FALL_DETECTED
    assert frame.error_flags == 1 << (1 + 7)


def test_a_session_from_damp_that_times_out_is_no_fall() -> None:
    sim = SimRobot(SimConfig(start_mode=RobotMode.DAMP))
    sim.step(1.0)
    stream(sim, hold(pose(L_Elbow=1.0)), 0.5)
    sim.step(2.0)
    frame = sim.make_telemetry()
    assert frame.fw_mode == pb.FW_MODE_DAMP and len(sim.auto_damps) == 1
    assert not frame.active_alerts and frame.error_flags == 0


def test_packets_at_10_hz_keep_the_session_alive() -> None:
    sim = SimRobot(SimConfig())
    stream(sim, hold(pose(L_Elbow=1.0)), 3.0, hz=10.0)
    assert sim.in_trajectory_session and not sim.auto_damps


def test_session_timeout_counts_link_time_not_sim_time() -> None:
    sim = SimRobot(SimConfig(time_scale=10.0))
    send(sim, hold(pose(L_Elbow=1.0)))
    sim.step(1.9)  # 0.19 real seconds
    assert sim.in_trajectory_session
    sim.step(0.2)
    assert sim.mode is RobotMode.DAMP
    assert sim.auto_damps[0].link_s == pytest.approx(0.2, abs=1e-6)


def test_stand_ends_a_session_with_a_ramp_and_no_collapse() -> None:
    sim = SimRobot(SimConfig())
    stream(sim, hold(pose(L_Elbow=1.0, L_Knee=0.9)), 0.5)
    record = send(sim, codec.mode("STAND"))
    assert record.applied and record.mode_after is RobotMode.STAND
    assert not sim.in_trajectory_session and sim.ramping
    sim.step(1.0)
    assert 0.3 < sim.body.pos[ELBOW] < 1.0  # half-way on the ramp
    sim.step(1.05)
    assert not sim.ramping and not sim.auto_damps
    assert max(abs(p - s) for p, s in zip(sim.body.pos, STAND_POSE, strict=True)) < 0.02
    assert sim.mode is RobotMode.STAND and sim.armed


def test_velocity_during_a_session_is_ignored() -> None:
    sim = SimRobot(SimConfig())
    send(sim, hold(pose(L_Elbow=1.0)))
    record = send(sim, codec.velocity(vx=0.3))
    assert not record.applied and "trajectory session" in record.note
    assert sim.in_trajectory_session and sim.walking_velocity.vx == 0.0


def test_in_policy_move_full_body_is_ignored_and_upper_only_overlays_the_arms() -> None:
    walking = SimRobot(SimConfig(start_mode=RobotMode.MOVE))
    full = send(walking, hold(pose(L_Elbow=1.0)))
    assert not full.applied and "policy owns the legs" in full.note
    assert send(walking, hold(pose(L_Elbow=1.0, L_Knee=1.2), upper_only=True)).applied
    walking.step(1.0)  # an overlay is no session: it does not time out
    assert walking.mode is RobotMode.MOVE and not walking.in_trajectory_session
    assert abs(walking.body.pos[ELBOW] - 1.0) < 0.01
    assert abs(walking.body.pos[KNEE] - STAND_POSE[KNEE]) < 0.01


def test_upper_only_session_from_stand_holds_the_legs_where_they_were() -> None:
    sim = SimRobot(SimConfig())
    stream(sim, hold(pose(L_Elbow=1.0, L_Knee=1.2), upper_only=True), 0.5)
    assert sim.in_trajectory_session
    assert abs(sim.body.pos[ELBOW] - 1.0) < 0.01
    assert abs(sim.body.pos[KNEE] - STAND_POSE[KNEE]) < 0.01


def test_targets_outside_a_published_limit_are_clamped() -> None:
    sim = SimRobot(SimConfig())
    record = send(sim, hold(pose(L_Knee=3.0)))
    assert record.applied and "clamped" in record.note
    sim.step(0.15)
    assert abs(sim.body.pos[KNEE] - 1.5) < 0.01


def test_ankle_targets_are_clamped_in_pitch_and_roll() -> None:
    sim = SimRobot(SimConfig())
    # A = B = 0.3 is pitch 0, roll -0.375: past the ±0.10 roll limit.
    record = send(sim, hold(pose(L_Ankle_A=0.3, L_Ankle_B=0.3)))
    assert record.applied and "clamped" in record.note
    sim.step(0.15)
    pitch, roll = ankle_pitch_roll(sim.body.pos[ANKLE_A], sim.body.pos[ANKLE_B])
    assert abs(pitch) < 0.01 and abs(roll + 0.10) < 0.005


def test_a_segment_without_25_finite_positions_rejects_the_request() -> None:
    sim = SimRobot(SimConfig())
    short = pb.JointSegment(positions=[0.0] * 24)
    record = send(sim, pb.TrajectoryRequest(full=pb.FullTrajectory(segments=[short])))
    assert not record.applied and "24 positions" in record.note
    bad = pb.JointSegment(positions=pose(L_Elbow=float("nan")))
    record = send(sim, pb.TrajectoryRequest(full=pb.FullTrajectory(segments=[bad])))
    assert not record.applied and "non-finite" in record.note
    assert sim.mode is RobotMode.STAND and not sim.in_trajectory_session


def test_stored_trajectories_are_recorded_but_not_played() -> None:
    sim = SimRobot(SimConfig())
    record = send(sim, codec.stored_trajectory("wave"))
    assert not record.applied and "wave" in record.note
    assert sim.commands[-1].command.trajectory.id == "wave"
    assert sim.mode is RobotMode.STAND
