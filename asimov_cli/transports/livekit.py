"""The LiveKit transport: how the CLI reaches a real robot (and a simulated one on a real server).

    transport = LiveKitTransport(url, mint_token(key, secret, "robot-42", default_identity()))
    async with RobotSession(transport) as robot:
        ...

Importing this module loads the LiveKit SDK; the CLI imports it only when it
connects to a server.
"""

from __future__ import annotations

from asimov_cli.transports.livekit_client import LiveKitTransport
from asimov_cli.transports.livekit_robot import LiveKitRobotEndpoint
from asimov_cli.transports.livekit_token import (
    TokenClaims,
    check_token,
    default_identity,
    mint_token,
    read_claims,
)

__all__ = [
    "LiveKitRobotEndpoint",
    "LiveKitTransport",
    "TokenClaims",
    "check_token",
    "default_identity",
    "mint_token",
    "read_claims",
]
