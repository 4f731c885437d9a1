"""Recordings for the SDK-protocol tests: RobotState frames and MCAP files made by hand.

`robot_state` builds a frame with the maker's own class. `write_mcap` writes a
file with the MCAP project's writer and the maker's schemas, as an older asimov
or another tool would, so the reader is tested on files the Recorder never makes
(one from before the SDK protocol, one that mixes the two).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from asimov_protocol.v1 import asimov_common_pb2 as maker_common
from asimov_protocol.v1 import asimov_state_pb2 as maker_state
from mcap.writer import CompressionType, Writer

from asimov_cli.recording.format import file_descriptor_set

T0_US = 1_700_000_000_000_000
EPOCH = 41

CLOUD_CHANNELS = (
    ("telemetry", "menlo.edge.EdgeTelemetry"),
    ("events", "menlo.edge.EdgeEvent"),
    ("commands", "menlo.edge.CloudCommand"),
)
SDK_CHANNELS = (("state", "asimov.io.RobotState"), ("commands", "asimov.io.RobotCommand"))


def robot_state(sequence: int, stamp_us: int = T0_US) -> maker_state.RobotState:
    """A standing robot's RobotState, with a battery and diagnostics, as the firmware sends it."""
    state = maker_state.RobotState(
        timestamp_us=stamp_us,
        sequence=sequence,
        current_mode=maker_common.CONTROL_MODE_STAND,
        joint_pos=[0.01 * i for i in range(25)],
        joint_vel=[0.0] * 25,
        joint_current=[0.5] * 25,
        joint_temp=[35.0] * 25,
        base_ang_vel=[0.0, 0.0, 0.01],
        projected_gravity=[0.0, 0.0, -1.0],
        base_quat=[1.0, 0.0, 0.0, 0.0],
        protocol_version=1,
        firmware_epoch_id=EPOCH,
        last_cmd_sequence=sequence // 2,
    )
    state.battery.voltage_v = 50.4
    state.battery.soc_percent = 87.0
    state.onnx_metrics.avg_inference_ms = 1.25
    state.onnx_metrics.inference_count = 1000 + sequence
    state.active_alerts.add(id=17, severity=1, value=61, threshold=60)
    return state


def write_mcap(
    path: Path,
    chunks: Sequence[Sequence[tuple[str, str, bytes]]],
    metadata: Mapping[str, str] | None = None,
) -> None:
    """A finished MCAP file: each chunk is (topic, schema name, payload) messages.

    A channel is registered where its topic first appears, so a later chunk can
    bring a channel the file did not have before. `metadata` is the `asimov` record,
    written first, as asimov writes it.
    """
    with path.open("wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile="", library="test")
        if metadata is not None:
            writer.add_metadata("asimov", dict(metadata))
        channels: dict[tuple[str, str], int] = {}
        stamp = T0_US * 1000
        for chunk in chunks:
            for topic, schema_name, payload in chunk:
                key = (topic, schema_name)
                if key not in channels:
                    schema = writer.register_schema(
                        schema_name, "protobuf", file_descriptor_set(schema_name)
                    )
                    channels[key] = writer.register_channel(topic, "protobuf", schema)
                stamp += 1000
                writer.add_message(channels[key], log_time=stamp, data=payload, publish_time=stamp)
            writer.flush()  # type: ignore[no-untyped-call]
        writer.finish()  # type: ignore[no-untyped-call]
