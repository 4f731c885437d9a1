"""The precedence table of where the robot comes from (asimov_cli.access.resolve follows it).

A module of its own, importing nothing, so that `asimov --help` can show it
without loading the resolution.
"""

from __future__ import annotations

PRECEDENCE: tuple[tuple[str, str], ...] = (
    ("--sim, --replay", "the built-in simulator, or a recording"),
    (
        "--manager URL (+ --credential or MENLO_CREDENTIAL), --udp HOST",
        "sign in through the robot's manager, or reach it on its LAN (both: hybrid)",
    ),
    ("--robot NAME", "that saved robot"),
    ("--url, --token, --api-key/--api-secret, --profile", "a LiveKit room"),
    (
        "MENLO_MANAGER_URL + MENLO_CREDENTIAL, MENLO_UDP_HOST",
        "sign in through the robot's manager, or reach it on its LAN (both: hybrid)",
    ),
    ("MENLO_ROBOT", "that saved robot"),
    ("LIVEKIT_URL, LIVEKIT_TOKEN, ASIMOV_PROFILE", "a LiveKit room"),
    ("the saved robots' default, else the only one", "that saved robot"),
    ("profiles.toml's default profile", "a LiveKit room"),
)
"""Where the robot comes from, first match wins (shown by `asimov --help` and the README)."""

LANE_NOTE = (
    "Then --mode (MENLO_MODE, else the saved robot's mode) picks the lane: udp, hybrid or "
    "livekit; an address alone is udp, an address with a manager hybrid."
)
"""How the lane is chosen once a row won (asimov_cli.access.lanes)."""


def precedence_text() -> str:
    """The table as numbered lines, for `--help`."""
    rows = enumerate(PRECEDENCE, 1)
    table = "\n".join(f"{n}. {source}: {gives}." for n, (source, gives) in rows)
    return f"{table}\n{LANE_NOTE}"
