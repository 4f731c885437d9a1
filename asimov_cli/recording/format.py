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

The robot's camera and microphone, when its link carries them (either protocol):

| topic         | schema (protobuf)          | log time                 | publish time        |
|---------------|----------------------------|--------------------------|---------------------|
| `/camera`     | `foxglove.CompressedImage` | when the frame came      | the same            |
| `/microphone` | `foxglove.RawAudio`        | when its last audio came | its first sample's  |

Their schemas are Foxglove's own (`foxglove-schemas-protobuf`), so Foxglove's
Image panel shows them. A `/camera` image is a JPEG of one frame
(`frame_id`: the video track's name), at most `camera_fps` a second; a
`/microphone` message is about 100 ms of the track's int16 PCM as it came
(`pcm-s16`, its rate and channel count). Each channel's metadata names its
track; metadata record `media` says what was recorded (track names, the
frame limit, the counts) once the recording ends.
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

CAMERA_TOPIC = "/camera"
MICROPHONE_TOPIC = "/microphone"
MEDIA_SCHEMA_NAMES = {
    CAMERA_TOPIC: "foxglove.CompressedImage",
    MICROPHONE_TOPIC: "foxglove.RawAudio",
}
"""The camera's and microphone's topics and their (Foxglove) schemas, in either protocol."""
TRACK_KEY = "track"
"""The key of a media channel's metadata that names its track on the robot's link."""

MESSAGE_ENCODING = "protobuf"

ASIMOV_METADATA = "asimov"
SIM_METADATA = "sim"
MEDIA_METADATA = "media"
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
    """The .proto that defines `schema_name` (and its imports) as a FileDescriptorSet.

    The maker's for asimov's topics, Foxglove's for the camera and microphone.
    """
    from mcap_protobuf.schema import build_file_descriptor_set

    return build_file_descriptor_set(_maker_class(schema_name)).SerializeToString()


def is_media_channel(topic: str, schema_name: str) -> bool:
    """True for the camera's or microphone's channel, with the schema it must have."""
    return MEDIA_SCHEMA_NAMES.get(topic) == schema_name


def _maker_class(schema_name: str) -> Any:
    from asimov_protocol.v1 import asimov_command_pb2, asimov_state_pb2, edge_cloud_pb2
    from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
    from foxglove_schemas_protobuf.RawAudio_pb2 import RawAudio

    return {
        "foxglove.CompressedImage": CompressedImage,
        "foxglove.RawAudio": RawAudio,
        "menlo.edge.EdgeTelemetry": edge_cloud_pb2.EdgeTelemetry,
        "menlo.edge.EdgeEvent": edge_cloud_pb2.EdgeEvent,
        "menlo.edge.CloudCommand": edge_cloud_pb2.CloudCommand,
        "asimov.io.RobotState": asimov_state_pb2.RobotState,
        "asimov.io.RobotCommand": asimov_command_pb2.RobotCommand,
    }[schema_name]
