"""The UDP lane's fixed facts (standard library only, for option parsing).

On the robot's own network the edge takes one bare `RobotCommand` per
datagram on its command port and sends one bare `RobotState` per datagram to
the one address set as its `udp-state-host`, on the state port, at 200 Hz. No
envelope, no acks, no sign-in: UDP is unauthenticated. Before a socket opens a
client asks the edge's HTTP endpoint `/api/version` which robot and Robot OS
it is (facts §7).
"""

from __future__ import annotations

COMMAND_PORT = 8850
"""The edge's port for RobotCommand datagrams (`--udp-command-port`)."""

STATE_PORT = 8851
"""The client's port the edge sends RobotState datagrams to (`--udp-state-port`)."""

VERSION_PORT = 3000
"""The edge's HTTP port for `GET /api/version`."""

VERSION_PATH = "/api/version"

VERSION_MAX_BYTES = 4096
"""A version answer longer than this is refused."""

STATE_HZ = 200.0
"""How often the edge sends state on this lane (10 Hz over LiveKit)."""

VELOCITY_HOLD_S = 2.0
"""The edge zeroes a velocity this long after the last command packet."""

TRAJECTORY_HOLD_S = 2.0
"""The edge DAMPs this long after the last trajectory setpoint."""
