"""The trajectories in examples/ load, plan from the simulator's stand pose and play on it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from asimov_cli.model.joints import JOINT_INDEX, LEG_JOINTS, check_positions
from asimov_cli.motion.trajectory_file import load_trajectory
from asimov_cli.motion.trajectory_plan import RAMP_MIN_S, Interp, plan_trajectory
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.sim.gait import STAND_POSE
from asimov_cli.wire import codec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FILES = ["wave.json", "pose_change.csv"]


@pytest.mark.parametrize("name", FILES)
@pytest.mark.parametrize("interp", list(Interp))
def test_an_example_plans_from_the_stand_pose_and_returns_to_it(name: str, interp: Interp) -> None:
    frames = load_trajectory(EXAMPLES / name)
    plan = plan_trajectory(frames, STAND_POSE, interp=interp)
    assert plan.ramp_s is not None and plan.ramp_s < RAMP_MIN_S  # it starts at the stand pose
    assert plan.segments[0].tolist() == list(STAND_POSE)
    assert np.abs(plan.segments[-1] - np.array(STAND_POSE)).max() < 0.01  # and ends there
    assert plan.peak is not None and plan.peak.speed < plan.peak.allowed
    for row in plan.segments:
        check_positions(row.tolist())


def test_the_wave_moves_only_the_right_arm_upper_body_only() -> None:
    frames = load_trajectory(EXAMPLES / "wave.json")
    assert frames.upper_only and all(name.startswith("R_") for name in frames.names)
    plan = plan_trajectory(frames, STAND_POSE)
    shoulder = plan.segments[:, JOINT_INDEX["R_Shoulder_Roll"]]
    assert shoulder.max() == pytest.approx(1.2) and plan.duration_s >= 5.0


def test_the_pose_change_moves_legs_and_arms() -> None:
    frames = load_trajectory(EXAMPLES / "pose_change.csv")
    moved = set(frames.joints)
    assert moved & set(LEG_JOINTS) and JOINT_INDEX["L_Elbow"] in moved
    plan = plan_trajectory(frames, STAND_POSE)
    knee = plan.segments[:, JOINT_INDEX["L_Knee"]]
    assert knee.max() - knee.min() > 0.2


@pytest.mark.parametrize("name", FILES)
def test_an_example_plays_on_the_simulator_from_stand_without_clamping(name: str) -> None:
    sim = SimRobot(SimConfig())
    plan = plan_trajectory(load_trajectory(EXAMPLES / name), STAND_POSE, rate_hz=50)
    final = [plan.segments[-1]] * 25  # then hold the last pose for half a second
    for row in [*plan.segments, *final]:
        segment = codec.joint_segment(row.tolist(), duration=plan.segment_duration_s)
        body = codec.full_trajectory([segment], upper_only=plan.upper_only)
        record = sim.handle_command(codec.CommandEncoder().envelope(body).SerializeToString(), 0)
        assert record is not None and record.applied and record.note == "", record
        sim.step(plan.segment_duration_s)
    assert np.abs(np.array(sim.body.pos) - plan.segments[-1]).max() < 0.02
    assert sim.body.gravity()[2] < -0.99  # still upright
