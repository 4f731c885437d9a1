"""The simulated robot's camera: a test picture of its state, drawn fresh for each frame.

The picture (`test_picture`) is defined so that a test can check its pixels:

- sky (`SKY`) above the horizon and ground (`GROUND`) below it. Level and
  upright, the horizon runs across the middle (`height / 2`). It turns with
  the IMU's roll as a head camera's would (rolled right, its right end rises)
  and moves with the pitch (nose down, it rises: `height / VERTICAL_FOV_RAD`
  pixels per radian). A pixel is ground when its centre is on or below the
  line.
- the robot's mode as text at the top left (`mode_box`), the frame counter at
  the top right (`counter_box`), each white (`TEXT`) on a dark panel (`PANEL`);
- the stamp of the send time (`asimov_cli.media.stamp`) along the bottom.

Roll and pitch are those of the IMU's projected gravity (`imu_roll_pitch`):
what a real robot's camera would show of the same body. Drawing reads only
what `CameraSubject` names, so this module never imports the robot.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt

from asimov_cli.media.stamp import write_stamp
from asimov_cli.model.modes import RobotMode
from asimov_cli.sim.body import Body

if TYPE_CHECKING:
    from PIL import ImageFont

SKY = (96, 160, 224)
GROUND = (112, 84, 48)
PANEL = (16, 16, 16)
TEXT = (255, 255, 255)
VERTICAL_FOV_RAD = math.radians(60.0)
MAX_ROLL_RAD = math.radians(89.0)  # a steeper line is drawn as this one (tan grows without end)

Pixels = npt.NDArray[np.uint8]
_PALETTE = np.array([SKY, GROUND], dtype=np.uint8)
Box = tuple[int, int, int, int]  # x0, y0, x1, y1: columns x0..x1-1, rows y0..y1-1


class CameraSubject(Protocol):
    """What the camera reads of the robot (`SimRobot` is one, never imported here)."""

    @property
    def mode(self) -> RobotMode: ...
    @property
    def body(self) -> Body: ...


def imu_roll_pitch(gravity: tuple[float, float, float]) -> tuple[float, float]:
    """Roll and pitch in radians from the projected gravity (body frame, pointing down)."""
    gx, gy, gz = gravity
    return math.atan2(-gy, -gz), math.atan2(gx, math.hypot(gy, gz))


def horizon_rows(width: int, height: int, roll: float, pitch: float) -> npt.NDArray[np.float64]:
    """Where the horizon crosses the centre of each pixel column, in rows from the top."""
    roll = max(-MAX_ROLL_RAD, min(MAX_ROLL_RAD, roll))
    centre = height / 2 - pitch * height / VERTICAL_FOV_RAD
    columns = np.arange(width, dtype=np.float64) + 0.5
    rows: npt.NDArray[np.float64] = centre - (columns - width / 2) * math.tan(roll)
    return rows


def _panel_height(height: int) -> int:
    return max(12, round(height * 0.125))


def mode_box(width: int, height: int) -> Box:
    """Where the mode's name is written."""
    return 0, 0, width // 2, _panel_height(height)


def counter_box(width: int, height: int) -> Box:
    """Where the frame counter is written."""
    return width - width * 3 // 10, 0, width, _panel_height(height)


@functools.lru_cache(maxsize=8)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    from PIL import ImageFont  # here: a robot without a camera never loads Pillow

    return ImageFont.load_default(size=size)


@functools.lru_cache(maxsize=64)
def _text_mask(text: str, box_width: int, box_height: int) -> npt.NDArray[np.bool_]:
    """Which pixels of a box of that size the text covers (kept: a mode's name is reused)."""
    from PIL import Image, ImageDraw

    image = Image.new("L", (box_width, box_height), 0)
    size = max(8, round(box_height * 0.75))
    pad = max(1, (box_height - size) // 2)
    ImageDraw.Draw(image).text((pad * 2, pad), text, fill=255, font=_font(size))
    mask: npt.NDArray[np.bool_] = np.asarray(image) > 127
    mask.flags.writeable = False
    return mask


def _write(pixels: Pixels, box: Box, text: str) -> None:
    x0, y0, x1, y1 = box
    region = pixels[y0:y1, x0:x1]
    region[:] = PANEL
    region[_text_mask(text, x1 - x0, y1 - y0)] = TEXT


def test_picture(
    width: int,
    height: int,
    roll: float,
    pitch: float,
    mode_name: str,
    frame_no: int,
    time_us: int,
) -> Pixels:
    """The camera's picture for this state, as a (height, width, 3) uint8 array.

    The same arguments always give the same pixels: what a test compares a
    received frame against (`time_us` may be the stamp read back from it).
    """
    rows = np.arange(height, dtype=np.float64)[:, None] + 0.5
    ground = rows >= horizon_rows(width, height, roll, pitch)[None, :]
    pixels: Pixels = np.take(_PALETTE, ground.view(np.uint8), axis=0)  # the cheapest fill
    _write(pixels, mode_box(width, height), mode_name)
    _write(pixels, counter_box(width, height), f"#{frame_no}")
    write_stamp(pixels, time_us)
    return pixels


test_picture.__test__ = False  # type: ignore[attr-defined]  # not a pytest test when imported


class SimCamera:
    """Draws the robot's frames at `width` x `height`."""

    def __init__(self, width: int, height: int) -> None:
        self.width = width
        self.height = height

    @staticmethod
    def view(robot: CameraSubject) -> tuple[float, float, str]:
        """What the picture shows of `robot` now: roll, pitch and the mode's name."""
        roll, pitch = imu_roll_pitch(robot.body.gravity())
        return roll, pitch, robot.mode.value

    def picture(self, view: tuple[float, float, str], frame_no: int, time_us: int) -> Pixels:
        """The picture of a `view` as frame `frame_no` sent at `time_us` (any thread)."""
        roll, pitch, mode_name = view
        return test_picture(self.width, self.height, roll, pitch, mode_name, frame_no, time_us)

    def draw(self, robot: CameraSubject, frame_no: int, time_us: int) -> Pixels:
        """The picture of `robot` now, as frame `frame_no` sent at `time_us`."""
        return self.picture(self.view(robot), frame_no, time_us)
