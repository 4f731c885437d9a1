"""The numbers that bound a motion: rates, durations and the default soft speed limits.

Kept apart (standard library only) so that command-line help can show them
without loading protobuf or the session.
"""

from __future__ import annotations

WALK_RATE_HZ = 10.0  # what the vendor SDK re-sends a held velocity at (facts §3)
WALK_MIN_RATE_HZ = 2.0
WALK_MAX_RATE_HZ = 50.0
WALK_DURATION_S = 3.0
WALK_MAX_DURATION_S = 60.0

# The maker's own SDK caps (facts §3): the default soft limits. The wire allows
# vx ±2, vy ±1, vyaw ±2; a user may raise a soft limit up to those, never past.
SDK_CAP_VX = 0.4
SDK_CAP_VY = 0.4
SDK_CAP_VYAW = 0.8
WIRE_VX = 2.0
WIRE_VY = 1.0
WIRE_VYAW = 2.0

FINAL_DEADLINE_S = 10.0
"""How long the command that ends a motion (a zero, STAND) is retried before it is reported.

Long enough to outlast the LiveKit SDK resuming a dropped connection (about 3 s
on these machines), so the zero goes out as soon as the link is back; a link
lost for good (the robot left and did not return) ends the retries at once."""

TRAJECTORY_RATE_HZ = 50.0  # what the robot's trajectory sessions expect (facts §3)
TRAJECTORY_MIN_RATE_HZ = 20.0  # a 50 ms gap: a quarter of the 200 ms session timeout
TRAJECTORY_MAX_RATE_HZ = 100.0  # the cross-process sequence rule holds up to 100 commands/s

# The dashboard's keyboard teleop (asimov_cli/motion/teleop.py).
TELEOP_RATE_HZ = WALK_RATE_HZ  # a held key re-sends its velocity as walk does
TELEOP_TAP_S = 0.7
"""How long one key press moves the robot when no repeat (or release) follows: a tap.

Longer than terminals' usual auto-repeat delay (0.25–0.66 s; X11's default is
the longest), so a key held down moves without a stutter before its first
repeat arrives."""
TELEOP_FIRST_REPEAT_S = 0.9
"""A second press of a key this soon after the first counts as its first auto-repeat."""
TELEOP_DEADMAN_S = 0.3
"""Once a key repeats, it counts as released this long after its last repeat (a deadman)."""
TELEOP_SPEED_STEPS = (0.25, 0.5, 0.75, 1.0)
"""The speed scale's steps, as fractions of the soft limits (the walk command's)."""
TELEOP_DEFAULT_STEP = 1  # half the soft limits: 0.2 m/s forward with the SDK caps
