"""Reaching a real robot as its owner does: the robot's manager and the saved robots.

- `store.py`: the vendor's saved robots, `$MENLO_HOME/robots.toml` (shared with `menlo`).
- `manager.py`: the robot's manager swaps an SDK credential for a LiveKit URL, room and token.
- `resolve.py`: where a session's connection comes from (flags, environment, saved robots,
  profiles), in one precedence table.
"""
