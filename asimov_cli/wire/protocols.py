"""The two protocols an Asimov speaks, by name (standard library only, for option parsing).

- `cloud`: the seed's protocol. CloudCommand on the reliable topic `commands`,
  EdgeTelemetry on the data track `telemetry`, EdgeEvent on `system`
  (edge_cloud.proto, codec.py).
- `sdk`: the vendor SDK's, which the firmware speaks natively. Bare
  RobotCommand on the reliable topic `commands` (and, for streamed setpoints,
  the lossy data track `commands`), RobotState on the data track `state`, no
  system events (robot_io.proto, robot_io.py).

A robot is recognised by the name of its data track (`TRACK_PROTOCOL`).
"""

from __future__ import annotations

from enum import StrEnum


class WireProtocol(StrEnum):
    """Which protocol a robot speaks."""

    CLOUD = "cloud"
    SDK = "sdk"


TRACK_PROTOCOL: dict[str, WireProtocol] = {
    "telemetry": WireProtocol.CLOUD,
    "state": WireProtocol.SDK,
}
"""The robot's data track name -> the protocol it speaks."""

PROTOCOL_CHOICES = ("auto", "cloud", "sdk")
"""What `--protocol` and the profile key `protocol` accept; auto finds it from the track."""

COMMANDS_TRACK_ATTRIBUTE = "asimov.commands_track"
"""The robot's participant attribute that, when "1", lets streamed setpoints use the lossy track."""

SYSTEM_INFO_RPC = "edge.getSystemInfo"
"""The robot's RPC method (payload "{}") that returns {robot_model, robot_os_version} as JSON."""
