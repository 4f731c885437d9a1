"""Trajectory commands on the simulated robot: PD targets per segment, by mode."""

from __future__ import annotations

from asimov_cli.model.joints import JOINT_INDEX
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

ELBOW = JOINT_INDEX["L_Elbow"]
KNEE = JOINT_INDEX["L_Knee"]


def pose(**joints: float) -> list[float]:
    positions = list(STAND_POSE)
    for name, value in joints.items():
        positions[JOINT_INDEX[name]] = value
    return positions


def send(sim: SimRobot, body: codec.CommandBody) -> tuple[bool, str]:
    payload = codec.CommandEncoder().envelope(body).SerializeToString()
    record = sim.handle_command(payload, codec.now_us())
    assert record is not None
    return record.applied, record.note


def test_stand_applies_each_segment_as_a_target_for_its_duration() -> None:
    sim = SimRobot(SimConfig())
    first = codec.joint_segment(pose(L_Elbow=1.0, L_Knee=0.8), duration=0.5)
    second = codec.joint_segment(pose(L_Elbow=0.6, L_Knee=0.8), duration=0.5)
    assert send(sim, codec.full_trajectory([first, second])) == (True, "")
    sim.step(0.3)
    assert abs(sim.body.pos[ELBOW] - 1.0) < 0.01 and abs(sim.body.pos[KNEE] - 0.8) < 0.01
    sim.step(0.5)
    assert abs(sim.body.pos[ELBOW] - 0.6) < 0.01
    sim.step(2.0)  # the last target is held
    assert abs(sim.body.pos[ELBOW] - 0.6) < 0.01
    assert sim.mode is RobotMode.STAND


def test_stand_command_restores_the_stand_pose() -> None:
    sim = SimRobot(SimConfig())
    send(sim, codec.full_trajectory([codec.joint_segment(pose(L_Elbow=1.0))]))
    sim.step(0.3)
    send(sim, codec.mode("STAND"))
    sim.step(0.3)
    assert abs(sim.body.pos[ELBOW] - STAND_POSE[ELBOW]) < 0.01


def test_targets_outside_a_published_limit_are_clamped() -> None:
    sim = SimRobot(SimConfig())
    segment = pb.JointSegment(positions=pose(L_Knee=3.0))
    applied, note = send(sim, pb.TrajectoryRequest(full=pb.FullTrajectory(segments=[segment])))
    assert applied and "clamped" in note
    sim.step(0.3)
    assert abs(sim.body.pos[KNEE] - 1.5) < 0.01


def test_a_segment_without_25_positions_rejects_the_request() -> None:
    sim = SimRobot(SimConfig())
    short = pb.JointSegment(positions=[0.0] * 24)
    applied, note = send(sim, pb.TrajectoryRequest(full=pb.FullTrajectory(segments=[short])))
    assert not applied and "24 positions" in note


def test_trajectories_are_ignored_in_damp_and_full_body_ones_in_move() -> None:
    request = codec.full_trajectory([codec.joint_segment(pose(L_Elbow=1.0))])
    damp = SimRobot(SimConfig(start_mode=RobotMode.DAMP))
    assert send(damp, request)[0] is False
    walking = SimRobot(SimConfig(start_mode=RobotMode.MOVE))
    assert send(walking, request)[0] is False
    upper = codec.full_trajectory([codec.joint_segment(pose(L_Elbow=1.0))], upper_only=True)
    assert send(walking, upper)[0] is True
    walking.step(0.3)
    assert abs(walking.body.pos[ELBOW] - 1.0) < 0.01


def test_upper_only_leaves_the_legs_in_the_stand_pose() -> None:
    sim = SimRobot(SimConfig())
    request = codec.full_trajectory(
        [codec.joint_segment(pose(L_Elbow=1.0, L_Knee=1.2))], upper_only=True
    )
    send(sim, request)
    sim.step(0.3)
    assert abs(sim.body.pos[ELBOW] - 1.0) < 0.01
    assert abs(sim.body.pos[KNEE] - STAND_POSE[KNEE]) < 0.01


def test_stored_trajectories_are_recorded_but_not_played() -> None:
    sim = SimRobot(SimConfig())
    applied, note = send(sim, codec.stored_trajectory("wave"))
    assert not applied and "wave" in note
    assert sim.commands[-1].command.trajectory.id == "wave"
