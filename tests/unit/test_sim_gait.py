"""The simulated body's poses and gait stay inside the published joint limits (facts §4)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pytest

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    DEFAULT_LIMITS,
    JOINT_INDEX,
    JOINT_NAMES,
    ankle_pitch_roll,
)
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.sim.gait import GAIT, LIMP_POSE, STAND_POSE, clamp_ankle
from asimov_cli.wire import codec

MARGIN = 0.01  # telemetry noise on a pose at a limit must not read as outside it
PITCH_LIMIT, ROLL_LIMIT = 0.35, 0.10


def outside_limits(positions: Sequence[float], margin: float = MARGIN) -> list[str]:
    """Every joint (or ankle pitch/roll) of `positions` not inside its limit by `margin`."""
    problems = []
    for name, value in zip(JOINT_NAMES, positions, strict=True):
        limit = DEFAULT_LIMITS[name]
        if limit is not None and not limit.low + margin <= value <= limit.high - margin:
            problems.append(f"{name}={value:.3f}")
    for a, b in ANKLE_PAIRS:
        pitch, roll = ankle_pitch_roll(positions[a], positions[b])
        if abs(pitch) > PITCH_LIMIT - margin or abs(roll) > ROLL_LIMIT:
            problems.append(f"{JOINT_NAMES[a]} pitch={pitch:.3f} roll={roll:.3f}")
    return problems


def test_clamp_ankle_keeps_pitch_and_roll_within_their_limits() -> None:
    assert ankle_pitch_roll(*clamp_ankle(0.787, -0.787)) == pytest.approx((0.35, 0.0))
    assert ankle_pitch_roll(*clamp_ankle(0.3, 0.3)) == pytest.approx((0.0, -0.10))
    assert clamp_ankle(-0.202, 0.202) == pytest.approx((-0.202, 0.202))  # inside: unchanged


def test_the_stand_pose_pitches_the_ankles_with_no_roll() -> None:
    left = STAND_POSE[JOINT_INDEX["L_Ankle_A"]], STAND_POSE[JOINT_INDEX["L_Ankle_B"]]
    right = STAND_POSE[JOINT_INDEX["R_Ankle_A"]], STAND_POSE[JOINT_INDEX["R_Ankle_B"]]
    assert left == pytest.approx((-0.202, 0.202))
    assert right == pytest.approx((0.202, -0.202))  # mirrored
    assert ankle_pitch_roll(*left) == pytest.approx((-0.1, 0.0))


@pytest.mark.parametrize("name", ["STAND_POSE", "LIMP_POSE"])
def test_poses_are_inside_the_limits(name: str) -> None:
    assert outside_limits({"STAND_POSE": STAND_POSE, "LIMP_POSE": LIMP_POSE}[name]) == []


def test_gait_ankle_excursions_are_pitch_only() -> None:
    for a, b in ANKLE_PAIRS:
        amp_a, phase_a, turn_a = GAIT[a]
        amp_b, phase_b, turn_b = GAIT[b]
        assert amp_a == -amp_b != 0 and phase_a == phase_b and turn_a == turn_b == 0


@pytest.mark.parametrize("vyaw", [-codec.VYAW_LIMIT, 0.0, codec.VYAW_LIMIT])
def test_the_whole_gait_cycle_stays_inside_the_limits(vyaw: float) -> None:
    # The body's gait: stand pose + amplitude x min(1, speed) x wave + turn x vyaw x wave.
    for step in range(360):
        phase = 2 * math.pi * step / 360
        goal = list(STAND_POSE)
        for index, (amp, offset, turn) in GAIT.items():
            wave = math.sin(phase + offset)
            goal[index] += amp * wave + turn * vyaw * wave
        assert outside_limits(goal) == [], f"phase {phase:.2f}"


def test_walking_flat_out_and_turning_reports_positions_inside_the_limits() -> None:
    sim = SimRobot(SimConfig())
    encoder = codec.CommandEncoder()
    fast = codec.velocity(vx=codec.VX_LIMIT, vyaw=codec.VYAW_LIMIT)
    for _ in range(50):
        sim.handle_command(encoder.envelope(fast).SerializeToString(), codec.now_us())
        sim.step(0.1)
        assert outside_limits(sim.make_telemetry().joint_pos, margin=0.0) == []
