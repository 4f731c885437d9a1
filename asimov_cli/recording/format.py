"""What an asimov recording holds: its channels, schemas and metadata names.

A recording is an MCAP file (https://mcap.dev) with one channel per flow, in
the protocol the robot spoke (asimov_cli/wire/protocols.py). Cloud protocol:

| topic       | schema (protobuf)           | log time             | publish time       |
|-------------|-----------------------------|----------------------|--------------------|
| `telemetry` | `menlo.edge.EdgeTelemetry`  | when it was received | its `timestamp_us` |
| `events`    | `menlo.edge.EdgeEvent`      | when it was received | its `timestamp_us` |
| `commands`  | `menlo.edge.CloudCommand`   | when it was sent     | its `timestamp_us` |

SDK protocol (no system events):

| topic       | schema (protobuf)           | log time             | publish time       |
|-------------|-----------------------------|----------------------|--------------------|
| `state`     | `asimov.io.RobotState`      | when it was received | its `timestamp_us` |
| `commands`  | `asimov.io.RobotCommand`    | when it was sent     | its `timestamp_us` |

Each message's data is the payload exactly as it crossed the link. The
schemas are the maker's own .proto files (package `asimov-protocol`:
`edge_cloud.proto`, or `asimov_state.proto` / `asimov_command.proto` and what
they import) as full FileDescriptorSets, so Foxglove and the `mcap` tools
decode them with nothing from asimov. Metadata record `asimov` holds who was
recorded (robot identity, room, source, `protocol`, asimov version); `sim`
holds the simulator's settings when the source was `--sim`. A file holds one
protocol's topics; one from before the SDK protocol has no `protocol` key and
is cloud.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

from asimov_cli.wire.protocols import WireProtocol

TELEMETRY_TOPIC = "telemetry"
EVENTS_TOPIC = "events"
COMMANDS_TOPIC = "commands"
STATE_TOPIC = "state"

SCHEMA_NAMES = {
    TELEMETRY_TOPIC: "menlo.edge.EdgeTelemetry",
    EVENTS_TOPIC: "menlo.edge.EdgeEvent",
    COMMANDS_TOPIC: "menlo.edge.CloudCommand",
}
"""The cloud protocol's topics and their schemas."""

SDK_SCHEMA_NAMES = {
    STATE_TOPIC: "asimov.io.RobotState",
    COMMANDS_TOPIC: "asimov.io.RobotCommand",
}
"""The SDK protocol's topics and their schemas."""

PROTOCOL_SCHEMAS: dict[WireProtocol, dict[str, str]] = {
    WireProtocol.CLOUD: SCHEMA_NAMES,
    WireProtocol.SDK: SDK_SCHEMA_NAMES,
}
"""Each protocol's topics, in the order their channels are registered, and their schemas."""

FRAMES_TOPIC = {WireProtocol.CLOUD: TELEMETRY_TOPIC, WireProtocol.SDK: STATE_TOPIC}
"""The topic of the robot's telemetry frames (EdgeTelemetry or RobotState) per protocol."""

MESSAGE_ENCODING = "protobuf"

ASIMOV_METADATA = "asimov"
SIM_METADATA = "sim"
PROTOCOL_KEY = "protocol"
"""The key of the `asimov` metadata that names the protocol: `cloud` or `sdk`."""


class RecordedMessage(NamedTuple):
    """One message of a recording: its topic, times (ns since the epoch) and raw payload."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


def protocol_of_channel(topic: str, schema_name: str) -> WireProtocol | None:
    """The protocol whose channel this is; None for a channel that is not asimov's."""
    for protocol, schemas in PROTOCOL_SCHEMAS.items():
        if schemas.get(topic) == schema_name:
            return protocol
    return None


@functools.cache
def file_descriptor_set(schema_name: str) -> bytes:
    """The maker's .proto that defines `schema_name` (and its imports) as a FileDescriptorSet."""
    from mcap_protobuf.schema import build_file_descriptor_set

    return build_file_descriptor_set(_maker_class(schema_name)).SerializeToString()


def _maker_class(schema_name: str) -> Any:
    from asimov_protocol.v1 import asimov_command_pb2, asimov_state_pb2, edge_cloud_pb2

    return {
        "menlo.edge.EdgeTelemetry": edge_cloud_pb2.EdgeTelemetry,
        "menlo.edge.EdgeEvent": edge_cloud_pb2.EdgeEvent,
        "menlo.edge.CloudCommand": edge_cloud_pb2.CloudCommand,
        "asimov.io.RobotState": asimov_state_pb2.RobotState,
        "asimov.io.RobotCommand": asimov_command_pb2.RobotCommand,
    }[schema_name]
