"""The IMU panel: roll, pitch and yaw from the quaternion, the gravity vector and the gyro."""

from __future__ import annotations

from collections.abc import Hashable, Sequence

from rich.text import Text

from asimov_cli.tui.board import Board
from asimov_cli.tui.widgets.panel import (
    INVALID_STYLE,
    LABEL_STYLE,
    MUTED_STYLE,
    BoardPanel,
    number,
)

_LABEL_WIDTH = 5


def _angles(out: Text, values: Sequence[float]) -> None:
    for index, (name, value) in enumerate(zip(("roll", "pitch", "yaw"), values, strict=True)):
        out.append(f"{'  ' if index else ''}{name} ", style=LABEL_STYLE)
        out.append_text(number(value, 6, 1, sign=True, pad=False))
        out.append("°")


def _vector(out: Text, values: Sequence[float]) -> None:
    for index, value in enumerate(values):
        out.append(" " if index else "")
        out.append_text(number(value, 6, 3, sign=True))


def _bad(out: Text, field: str, values: Sequence[float], expected: int) -> None:
    if len(values) != expected:
        out.append(f"{field}: {len(values)} values, expected {expected}", style=INVALID_STYLE)
    else:
        shown = ", ".join(f"{value:g}" for value in values)
        out.append(f"{field} [{shown}]: not a rotation", style=INVALID_STYLE)


class ImuPanel(BoardPanel):
    """Roll, pitch and yaw (degrees, from imu_quat [w, x, y, z]); gravity; gyro (rad/s)."""

    PANEL_ID = "imu"
    TITLE = "IMU"
    REFRESH_S = 0.5

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        imu = board.imu
        if imu is None:
            return None
        return (imu.roll_pitch_yaw_deg is None, imu.gravity is None, imu.gyro is None)

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        return board.frames

    def _build(self, board: Board, now_mono: float) -> Text:
        out = Text()
        imu = board.imu
        latest = board.latest
        if imu is None or latest is None:
            return out.append("waiting for telemetry", style=MUTED_STYLE)
        message = latest.message
        if imu.roll_pitch_yaw_deg is None:
            _bad(out, "imu_quat", imu.quat, 4)
        else:
            _angles(out, imu.roll_pitch_yaw_deg)
        out.append(f"\n{'grav':<{_LABEL_WIDTH}}", style=LABEL_STYLE)
        if imu.gravity is None:
            _bad(out, "imu_gravity", message.imu_gravity, 3)
        else:
            _vector(out, imu.gravity)
            out.append("  x y z", style=MUTED_STYLE)
        out.append(f"\n{'gyro':<{_LABEL_WIDTH}}", style=LABEL_STYLE)
        if imu.gyro is None:
            _bad(out, "imu_gyro", message.imu_gyro, 3)
        else:
            _vector(out, imu.gyro)
            out.append("  rad/s", style=MUTED_STYLE)
        return out
