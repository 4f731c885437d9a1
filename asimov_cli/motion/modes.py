"""Mode changes that are more than one command: waiting out the STAND ramp.

STAND ramps the joints to the stand pose over about 2 s (facts §3, "Robot
Control"). The firmware accepts MOVE at once, but the maker advises waiting for
a settled pose before walking, so `asimov stand` returns only once the ramp is
over: STAND_RAMP_S after STAND is reported, or sooner when every joint has
been still (below SETTLED_SPEED) for SETTLED_FRAMES frames in a row.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass

from asimov_cli.model.state import TelemetryFrame
from asimov_cli.session.session import RobotSession

STAND_RAMP_S = 2.0
SETTLED_SPEED = 0.1  # rad/s, every joint; well above sensor noise, well below any ramp
SETTLED_FRAMES = 3


@dataclass(frozen=True)
class Settled:
    """How the wait for a settled pose ended."""

    after_s: float
    joints_still: bool  # False: the ramp time ran out first


def is_still(frame: TelemetryFrame) -> bool:
    """True when every joint moves slower than SETTLED_SPEED (and the frame has joints)."""
    velocities = frame.message.joint_vel
    return len(velocities) > 0 and max(abs(v) for v in velocities) < SETTLED_SPEED


async def wait_until_settled(session: RobotSession, ramp_s: float = STAND_RAMP_S) -> Settled:
    """Wait up to `ramp_s` for the joints to be still for SETTLED_FRAMES frames in a row."""
    start = time.monotonic()
    still = 0
    try:
        async with asyncio.timeout(ramp_s):
            async for frame in session.telemetry():
                still = still + 1 if is_still(frame) else 0
                if still >= SETTLED_FRAMES:
                    return Settled(time.monotonic() - start, True)
    except TimeoutError:
        pass
    return Settled(time.monotonic() - start, False)
