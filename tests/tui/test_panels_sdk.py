"""The dashboard's panels for a robot on the SDK protocol: RobotState, as the session makes it."""

from __future__ import annotations

import sys
from pathlib import Path

from asimov_protocol.v1 import asimov_common_pb2 as common
from asimov_protocol.v1 import asimov_state_pb2 as maker

from asimov_cli.model.state import TelemetryFrame
from asimov_cli.tui.board import Board
from asimov_cli.tui.widgets import DiagnosticsPanel, LinkPanel, ModePanel
from asimov_cli.wire import robot_io
from asimov_cli.wire import robot_io_pb2 as io

sys.path.insert(0, str(Path(__file__).parent))
from test_panels import shown, style_of

WALL_US = 1_800_000_000_000_000


def state_frame(sequence: int, at: float, **fields: object) -> TelemetryFrame:
    """A RobotState made with the maker's classes, decoded as the session decodes it."""
    values: dict[str, object] = {
        "sequence": sequence,
        "timestamp_us": WALL_US + int(at * 1e6),
        "joint_pos": [0.0] * 25,
        "joint_temp": [35.0] * 25,
        "protocol_version": 1,
        "firmware_epoch_id": 77,
        **fields,
    }
    payload = maker.RobotState(**values).SerializeToString()
    state = io.RobotState.FromString(payload)
    telemetry = robot_io.state_as_telemetry(state)
    return TelemetryFrame(telemetry, WALL_US + int(at * 1e6), at, len(payload), state)


async def test_fault_damp_is_shown_by_name_in_red() -> None:
    board = Board()
    board.add_telemetry(state_frame(1, 0.0, current_mode=common.CONTROL_MODE_FAULT_DAMP))
    text = await shown(ModePanel(), board, 0.5)
    assert "FAULT_DAMP" in text.plain and "red" in style_of(text, "FAULT_DAMP")


async def test_diagnostics_come_from_the_state_with_the_battery() -> None:
    board = Board()
    board.add_telemetry(
        state_frame(
            1,
            0.0,
            current_mode=common.CONTROL_MODE_STAND,
            onnx_metrics={
                "avg_inference_ms": 1.25, "max_inference_ms": 3.5, "inference_count": 900
            },
            policy_timing={"avg_cycle_us": 20000, "max_cycle_us": 21000, "jitter_us": -40},
            can_health=[{"frames_sent": 10, "frames_received": 9, "errors": 2, "bus_offs": 0}],
            battery={"voltage_v": 50.4, "current_a": 3.2, "soc_percent": 87.0,
                     "max_cell_temp_c": 31.0, "protection_flags": 4},
        )
    )  # fmt: skip
    text = await shown(DiagnosticsPanel(), board, 0.5)
    plain = text.plain
    assert "waiting for diagnostics" not in plain
    assert "1.25" in plain and "3.50" in plain and "900" in plain
    assert "jitter -40 µs" in plain
    assert "87% " in plain and "50.4 V" in plain and "protect 0x4" in plain
    assert "red" in style_of(text, "protect 0x4")
    assert "sdk v1" in plain and "epoch 77" in plain


async def test_a_skewed_protocol_version_is_red_and_fw_age_is_not_made_up() -> None:
    board = Board()
    board.add_telemetry(state_frame(1, 0.0, protocol_version=2))
    text = await shown(DiagnosticsPanel(), board, 0.5)
    assert "sdk v2" in text.plain and "red" in style_of(text, "sdk v2")
    link = await shown(LinkPanel(), board, 0.5)
    assert "n/a (sdk protocol)" in link.plain


async def test_an_all_zero_battery_is_not_a_flat_one() -> None:
    board = Board()
    frame = state_frame(1, 0.0)
    assert frame.state is not None
    frame.state.battery.SetInParent()  # present but all zero: no BMS fitted
    board.add_telemetry(frame)
    text = await shown(DiagnosticsPanel(), board, 0.5)
    assert "not reported" in text.plain and "0% " not in text.plain
