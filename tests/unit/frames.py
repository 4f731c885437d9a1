"""Hand-made telemetry frames for the Board and panel tests (tests/tui imports it too)."""

from __future__ import annotations

from asimov_cli.model.state import TelemetryFrame
from asimov_cli.wire import edge_cloud_pb2 as pb

WALL_US = 1_700_000_000_000_000  # the wall clock the frames are received on, at 0 s


def frame(sequence: int, at_s: float, **fields: object) -> TelemetryFrame:
    """A frame received at `at_s` (monotonic), with 25 joints unless told otherwise."""
    values: dict[str, object] = {
        "joint_pos": [0.0] * 25,
        "joint_vel": [0.0] * 25,
        "joint_current": [0.0] * 25,
        "joint_temp": [35.0] * 25,
        "imu_quat": [1.0, 0.0, 0.0, 0.0],
        "imu_gravity": [0.0, 0.0, -1.0],
        "imu_gyro": [0.0, 0.0, 0.0],
        "fw_mode": pb.FW_MODE_STAND,
    }
    values.update(fields)
    message = pb.EdgeTelemetry(
        sequence=sequence,
        fw_timestamp_us=42_000_000 + round(at_s * 1e6),
        **values,  # type: ignore[arg-type]
    )
    return TelemetryFrame(message, WALL_US + round(at_s * 1e6), at_s)
