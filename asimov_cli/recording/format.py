"""What an asimov recording holds: its channels, schemas and metadata names.

A recording is an MCAP file (https://mcap.dev) with one channel per flow:

| topic       | schema (protobuf)           | log time            | publish time       |
|-------------|-----------------------------|---------------------|--------------------|
| `telemetry` | `menlo.edge.EdgeTelemetry`  | when it was received | its `timestamp_us` |
| `events`    | `menlo.edge.EdgeEvent`      | when it was received | its `timestamp_us` |
| `commands`  | `menlo.edge.CloudCommand`   | when it was sent     | its `timestamp_us` |

Each message's data is the payload exactly as it crossed the link. The
schemas are the maker's own `edge_cloud.proto` (package `asimov-protocol`) as
a full FileDescriptorSet, so Foxglove and the `mcap` tools decode them with
nothing from asimov. Metadata record `asimov` holds who was recorded (robot
identity, room, source, asimov version); `sim` holds the simulator's settings
when the source was `--sim`.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

TELEMETRY_TOPIC = "telemetry"
EVENTS_TOPIC = "events"
COMMANDS_TOPIC = "commands"
TOPICS = (TELEMETRY_TOPIC, EVENTS_TOPIC, COMMANDS_TOPIC)

SCHEMA_NAMES = {
    TELEMETRY_TOPIC: "menlo.edge.EdgeTelemetry",
    EVENTS_TOPIC: "menlo.edge.EdgeEvent",
    COMMANDS_TOPIC: "menlo.edge.CloudCommand",
}
MESSAGE_ENCODING = "protobuf"

ASIMOV_METADATA = "asimov"
SIM_METADATA = "sim"


class RecordedMessage(NamedTuple):
    """One message of a recording: its topic, times (ns since the epoch) and raw payload."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


@functools.cache
def file_descriptor_set() -> bytes:
    """The maker's edge_cloud.proto (and its imports) as a serialized FileDescriptorSet."""
    from asimov_protocol.v1 import edge_cloud_pb2 as maker
    from mcap_protobuf.schema import build_file_descriptor_set

    return build_file_descriptor_set(maker.EdgeTelemetry).SerializeToString()
