"""The simulator's test picture: a horizon that follows the IMU, the mode, a counter, a stamp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from asimov_cli.media.stamp import band_height, read_stamp
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.sim.camera import (
    GROUND,
    SKY,
    SimCamera,
    counter_box,
    horizon_rows,
    imu_roll_pitch,
    mode_box,
)
from asimov_cli.sim.camera import test_picture as picture

W, H = 320, 240
TIME_US = 1_767_225_600_000_000


def horizon_at(pixels: np.ndarray, column: int) -> int:
    """The first ground row of `column`, below the text panels and above the stamp."""
    top = mode_box(W, H)[3]
    for row in range(top, H - band_height(W)):
        colour = tuple(pixels[row, column])
        if colour == GROUND:
            return row
        assert colour == SKY, (row, column, colour)
    return H - band_height(W)


def test_level_and_upright_the_horizon_is_across_the_middle() -> None:
    pixels = picture(W, H, 0.0, 0.0, "STAND", 1, TIME_US)
    assert pixels.shape == (H, W, 3) and pixels.dtype == np.uint8
    for column in (0, 100, 160, 319):
        assert horizon_at(pixels, column) == H // 2
        assert tuple(pixels[H // 2 - 1, column]) == SKY
        assert tuple(pixels[H - band_height(W) - 1, column]) == GROUND


def test_rolled_right_the_horizon_rises_on_the_right_and_falls_on_the_left() -> None:
    level = picture(W, H, 0.0, 0.0, "STAND", 1, TIME_US)
    rolled = picture(W, H, math.radians(10), 0.0, "STAND", 1, TIME_US)
    assert horizon_at(rolled, 300) < horizon_at(level, 300) - 10
    assert horizon_at(rolled, 20) > horizon_at(level, 20) + 10
    assert abs(horizon_at(rolled, 160) - H // 2) <= 1
    expected = horizon_rows(W, H, math.radians(10), 0.0)
    assert horizon_at(rolled, 300) == math.ceil(expected[300] - 0.5)


def test_nose_down_the_horizon_rises_and_nose_up_it_falls() -> None:
    down = picture(W, H, 0.0, math.radians(10), "STAND", 1, TIME_US)
    up = picture(W, H, 0.0, math.radians(-10), "STAND", 1, TIME_US)
    shift = round(math.radians(10) * H / math.radians(60))
    assert horizon_at(down, 160) == H // 2 - shift
    assert horizon_at(up, 160) == H // 2 + shift


def test_the_mode_and_the_counter_are_written_in_their_boxes() -> None:
    stand = picture(W, H, 0.0, 0.0, "STAND", 7, TIME_US)
    damp = picture(W, H, 0.0, 0.0, "DAMP", 7, TIME_US)
    later = picture(W, H, 0.0, 0.0, "STAND", 8, TIME_US)

    def region(pixels: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
        x0, y0, x1, y1 = box
        return pixels[y0:y1, x0:x1]

    mode, counter = mode_box(W, H), counter_box(W, H)
    assert not np.array_equal(region(stand, mode), region(damp, mode))
    assert np.array_equal(region(stand, counter), region(damp, counter))
    assert not np.array_equal(region(stand, counter), region(later, counter))
    assert np.array_equal(region(stand, mode), region(later, mode))
    assert (region(stand, mode) == 255).any()  # white text on the dark panel


def test_the_picture_carries_the_stamp_and_is_the_same_for_the_same_state() -> None:
    pixels = picture(W, H, 0.1, -0.05, "MOVE", 42, TIME_US)
    assert read_stamp(pixels) == TIME_US % 2**48
    assert np.array_equal(pixels, picture(W, H, 0.1, -0.05, "MOVE", 42, TIME_US % 2**48))


def test_other_sizes_keep_the_same_layout() -> None:
    pixels = picture(640, 480, 0.0, 0.0, "DAMP", 1, TIME_US)
    assert pixels.shape == (480, 640, 3)
    assert tuple(pixels[239, 320]) == SKY and tuple(pixels[240, 320]) == GROUND
    assert read_stamp(pixels) == TIME_US % 2**48


def test_roll_and_pitch_come_from_the_imu_gravity() -> None:
    assert imu_roll_pitch((0.0, 0.0, -1.0)) == (0.0, 0.0)
    a = math.radians(20)
    assert imu_roll_pitch((0.0, -math.sin(a), -math.cos(a))) == pytest.approx((a, 0.0))
    assert imu_roll_pitch((math.sin(a), 0.0, -math.cos(a))) == pytest.approx((0.0, a))


def test_the_camera_draws_the_robot_as_the_picture_defines_it() -> None:
    standing = SimRobot(SimConfig())
    camera = SimCamera(W, H)
    drawn = camera.draw(standing, 3, TIME_US)
    assert np.array_equal(drawn, picture(W, H, 0.0, 0.0, "STAND", 3, TIME_US))

    leaning = SimRobot(SimConfig(lean_deg=20))
    roll, pitch = imu_roll_pitch(leaning.body.gravity())
    assert roll == pytest.approx(math.radians(20)) and pitch == pytest.approx(0.0)
    assert np.array_equal(
        camera.draw(leaning, 3, TIME_US), picture(W, H, roll, pitch, "STAND", 3, TIME_US)
    )

    lying = SimRobot(SimConfig(start_mode=RobotMode.DAMP))
    seen = camera.draw(lying, 1, TIME_US)
    assert horizon_at(seen, 160) == mode_box(W, H)[3]  # face down: ground only
