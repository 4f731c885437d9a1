"""The link figures of an SDK robot: its RobotState has no fw_age_ms, so none is measured."""

from __future__ import annotations

from frames import WALL_US

from asimov_cli.model.link_stats import LinkStats
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.stats.link_window import LinkWindow
from asimov_cli.wire import robot_io
from asimov_cli.wire import robot_io_pb2 as io


def state_frame(sequence: int, at_s: float) -> TelemetryFrame:
    state = io.RobotState(sequence=sequence, timestamp_us=WALL_US + round(at_s * 1e6))
    telemetry = robot_io.state_as_telemetry(state)
    return TelemetryFrame(telemetry, WALL_US + round(at_s * 1e6), at_s, 100, state)


def test_diag_and_the_dashboard_measure_no_firmware_age_for_an_sdk_robot() -> None:
    stats = LinkStats()
    for sequence in range(1, 6):
        stats.add(state_frame(sequence, sequence * 0.1))
    summary = stats.summary()
    assert summary["frames"] == 5 and summary["fw_age_ms"] is None


def test_stats_measures_no_firmware_age_for_an_sdk_robot() -> None:
    window = LinkWindow()
    for sequence in range(1, 6):
        window.add(state_frame(sequence, sequence * 0.1))
    summary = window.summary(WALL_US + 600_000, source="live", undecodable=0)
    assert summary["frames"] == 5 and summary["fw_age_ms"] is None
