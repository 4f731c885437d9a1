"""Arming from the state stream: gravity z below -0.87 held 0.5 s, restarted by gaps and tilts."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model.arming import (
    ARM_GRAVITY_Z,
    ARM_HOLD_S,
    ArmingWatch,
    gravity_z,
    is_upright,
)
from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.wire import edge_cloud_pb2 as pb

STAND = RobotMode.STAND
UPRIGHT = -0.99


def feed(watch: ArmingWatch, times: list[float], z: float = UPRIGHT, mode: RobotMode = STAND):
    """Observe one frame at each time; the answers, in order."""
    return [watch.observe(t, z, mode) for t in times]


def ticks(start: float, stop: float, step: float = 0.1) -> list[float]:
    return [round(start + i * step, 6) for i in range(round((stop - start) / step) + 1)]


def test_upright_stand_is_armed_once_held_for_half_a_second() -> None:
    watch = ArmingWatch()
    answers = feed(watch, ticks(0.0, 0.6))
    # 0.0 starts the hold; 0.5 s later it is held.
    assert answers == [False, False, False, False, False, True, True]
    assert watch.armed is True
    assert watch.armed_at == pytest.approx(0.5)


def test_a_gap_longer_than_a_quarter_second_restarts_the_hold() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.4))
    assert watch.observe(0.7, UPRIGHT, STAND) is False  # a 0.3 s gap: the hold starts at 0.7
    assert feed(watch, ticks(0.8, 1.1)) == [False, False, False, False]
    assert watch.observe(1.2, UPRIGHT, STAND) is True


def test_a_gap_disarms_an_armed_robot_until_it_is_held_again() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.6))
    assert watch.observe(1.0, UPRIGHT, STAND) is False
    assert watch.upright_for_s(1.0) == 0.0
    assert feed(watch, ticks(1.1, 1.5))[-1] is True


def test_a_frame_above_the_threshold_restarts_the_hold() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.4))
    assert watch.observe(0.5, ARM_GRAVITY_Z, STAND) is False  # at the threshold is not below it
    assert watch.upright_for_s(0.5) == 0.0
    assert feed(watch, ticks(0.6, 1.0)) == [False] * 5
    assert watch.observe(1.1, UPRIGHT, STAND) is True


def test_a_tilt_disarms_an_armed_robot() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.6))
    assert watch.observe(0.7, -0.5, STAND) is False
    assert watch.armed_at is None


def test_nan_or_no_gravity_is_unknown_and_restarts_the_hold() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.4))
    assert watch.observe(0.5, math.nan, STAND) is None
    assert watch.observe(0.6, None, STAND) is None
    assert feed(watch, ticks(0.7, 1.1)) == [False, False, False, False, False]
    assert watch.observe(1.2, UPRIGHT, STAND) is True


def test_a_clock_that_goes_back_restarts_the_hold() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.4))
    assert watch.observe(0.2, UPRIGHT, STAND) is False
    assert watch.upright_for_s(0.2) == 0.0


def test_move_is_armed_and_move_to_stand_keeps_it() -> None:
    watch = ArmingWatch()
    assert watch.observe(0.0, UPRIGHT, RobotMode.MOVE) is True
    assert watch.observe(0.1, UPRIGHT, STAND) is True


def test_limp_modes_are_never_armed_and_stand_after_them_holds_again() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.6))
    assert watch.observe(0.7, UPRIGHT, RobotMode.DAMP) is False
    assert watch.observe(0.8, UPRIGHT, RobotMode.FAULT_DAMP) is False
    assert feed(watch, ticks(1.0, 1.4)) == [False] * 5
    assert watch.observe(1.5, UPRIGHT, STAND) is True


def test_an_unknown_mode_is_unknown() -> None:
    watch = ArmingWatch()
    assert watch.armed is None
    assert watch.observe(0.0, UPRIGHT, RobotMode.UNKNOWN) is None


def test_reset_forgets_the_hold() -> None:
    watch = ArmingWatch()
    feed(watch, ticks(0.0, 0.6))
    watch.reset()
    assert watch.armed is None
    assert watch.observe(0.7, UPRIGHT, STAND) is False


def test_a_frame_is_read_at_its_monotonic_time_with_its_gravity_and_mode() -> None:
    watch = ArmingWatch()
    for i in range(6):
        message = pb.EdgeTelemetry(fw_mode=pb.FW_MODE_STAND, imu_gravity=[0.0, 0.01, -1.0])
        watch.observe_frame(TelemetryFrame(message, received_us=0, received_mono=i * 0.1))
    assert watch.armed is True


@pytest.mark.parametrize(
    ("vector", "z"),
    [([0.0, 0.0, -1.0], -1.0), ([0.0, 0.0], None), ([], None), ([0.0, math.nan, -1.0], None)],
)
def test_gravity_z_needs_three_finite_components(vector: list[float], z: float | None) -> None:
    assert gravity_z(vector) == z


@given(st.floats(allow_nan=True))
def test_upright_is_strictly_below_the_threshold(z: float) -> None:
    assert is_upright(z) == (z < ARM_GRAVITY_Z)


@given(st.lists(st.floats(min_value=0.0, max_value=0.24), min_size=1, max_size=40))
def test_armed_exactly_when_the_watched_upright_time_reaches_the_hold(steps: list[float]) -> None:
    watch = ArmingWatch()
    at = 0.0
    watch.observe(at, UPRIGHT, STAND)
    for step in steps:
        at += step
        assert watch.observe(at, UPRIGHT, STAND) is (at >= ARM_HOLD_S)
