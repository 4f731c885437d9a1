"""The joint table: published limits, the ankle geometry and both-space checks."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model import joints
from asimov_cli.model.joints import (
    ANKLE_PITCH_LIMIT,
    JOINT_INDEX,
    JointLimitError,
    ankle_motors,
    ankle_pitch_roll,
    check_named_positions,
    check_positions,
)

PITCH = st.floats(-0.35, 0.35)
ROLL = st.floats(-0.10, 0.10)
MOTOR = st.floats(-0.787, 0.787)


def pose(**values: float) -> list[float]:
    positions = [0.0] * joints.JOINT_COUNT
    for name, value in values.items():
        positions[JOINT_INDEX[name]] = value
    return positions


def test_ankle_formulas_match_the_published_ones() -> None:
    assert ankle_motors(0.1, 0.0) == pytest.approx((0.202, -0.202))
    assert ankle_motors(0.0, 0.1) == pytest.approx((-0.08, -0.08))
    assert ankle_pitch_roll(-0.2, 0.2) == pytest.approx((-0.4 / 4.04, 0.0))
    assert ankle_pitch_roll(-0.08, -0.08) == pytest.approx((0.0, 0.1))


@given(PITCH, ROLL)
def test_pitch_roll_to_motors_and_back_is_the_identity(pitch: float, roll: float) -> None:
    back = ankle_pitch_roll(*ankle_motors(pitch, roll))
    assert back == pytest.approx((pitch, roll), abs=1e-12)


@given(MOTOR, MOTOR)
def test_motors_to_pitch_roll_and_back_is_the_identity(a: float, b: float) -> None:
    assert ankle_motors(*ankle_pitch_roll(a, b)) == pytest.approx((a, b), abs=1e-12)


@given(PITCH, ROLL)
def test_every_pitch_roll_in_range_fits_the_motor_range(pitch: float, roll: float) -> None:
    a, b = ankle_motors(pitch, roll)
    check_positions(pose(L_Ankle_A=a, L_Ankle_B=b, R_Ankle_A=a, R_Ankle_B=b))


def test_the_motor_range_is_the_one_pitch_and_roll_imply() -> None:
    limit = joints.DEFAULT_LIMITS["L_Ankle_A"]
    assert limit == joints.JointLimit(-0.787, 0.787)
    assert max(abs(v) for v in ankle_motors(0.35, -0.10)) == pytest.approx(0.787)
    assert all(joints.DEFAULT_LIMITS[joints.JOINT_NAMES[i]] == limit for i in (5, 10, 11))


def test_an_ankle_inside_the_motor_range_but_past_its_roll_is_refused() -> None:
    # Both motors at -0.2 are well inside ±0.787, yet mean a roll of 0.25 rad.
    message = r"^L_Ankle roll=0\.250 rad is outside its limit -0\.1\.\.0\.1 "
    message += r"\(from L_Ankle_A=-0\.200, L_Ankle_B=-0\.200\)$"
    with pytest.raises(JointLimitError, match=message):
        check_positions(pose(L_Ankle_A=-0.2, L_Ankle_B=-0.2))


def test_an_ankle_past_its_pitch_names_the_right_ankle() -> None:
    a, b = ankle_motors(0.38, 0.0)
    with pytest.raises(JointLimitError, match=r"^R_Ankle pitch=0\.380 rad .* -0\.35\.\.0\.35"):
        check_positions(pose(R_Ankle_A=a, R_Ankle_B=b))


def test_the_motor_range_is_checked_before_pitch_and_roll() -> None:
    with pytest.raises(JointLimitError, match=r"^L_Ankle_B=0\.800 rad is outside"):
        check_positions(pose(L_Ankle_B=0.8))


def test_ankle_limits_keep_the_float32_slack() -> None:
    a, b = ankle_motors(ANKLE_PITCH_LIMIT.high + 5e-7, 0.0)
    check_positions(pose(L_Ankle_A=a, L_Ankle_B=b))
    a, b = ankle_motors(ANKLE_PITCH_LIMIT.high + 1e-4, 0.0)
    with pytest.raises(JointLimitError, match="L_Ankle pitch"):
        check_positions(pose(L_Ankle_A=a, L_Ankle_B=b))


def test_named_check_skips_an_ankle_with_one_motor_named() -> None:
    check_named_positions({"L_Ankle_A": 0.7})  # pitch/roll need both motors
    with pytest.raises(JointLimitError, match="L_Ankle roll"):
        check_named_positions({"L_Ankle_A": 0.7, "L_Ankle_B": 0.7})


@pytest.mark.parametrize(
    ("name", "value"),
    [("L_Shoulder_Roll", 0.1), ("R_Elbow", 0.05), ("Waist_Yaw", 1.6), ("Neck_Pitch", -0.8)],
)
def test_upper_body_limits_are_now_enforced(name: str, value: float) -> None:
    with pytest.raises(JointLimitError, match=rf"^{name}="):
        check_positions(pose(**{name: value}))


def test_velocity_limits_are_published_except_neck_and_ankle_motors() -> None:
    unknown = {n for n, v in joints.VELOCITY_LIMITS.items() if v is None}
    assert unknown == {"Neck_Yaw", "Neck_Pitch", "L_Ankle_A", "L_Ankle_B", "R_Ankle_A", "R_Ankle_B"}
    assert set(joints.VELOCITY_LIMITS) == set(joints.JOINT_NAMES)
    assert joints.VELOCITY_LIMITS["R_Shoulder_Pitch"] == 3.98
    assert joints.ANKLE_VELOCITY_LIMIT == 9.32


def test_limbs_cover_every_joint_once_in_firmware_order() -> None:
    flat = [i for _, indices in joints.LIMBS for i in indices]
    assert flat == list(range(joints.JOINT_COUNT))
    assert joints.LIMBS[0][0] == "Left leg"


def test_ankle_pairs_are_the_a_b_motors() -> None:
    for pair in joints.ANKLE_PAIRS:
        a, b = (joints.JOINT_NAMES[i] for i in pair)
        assert a.endswith("_Ankle_A") and b.endswith("_Ankle_B") and a[:2] == b[:2]
    assert joints.CLOUD_ANKLE_SPACE == "motor"
