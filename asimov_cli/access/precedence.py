"""The precedence table of where the robot comes from (asimov_cli.access.resolve follows it).

A module of its own, importing nothing, so that `asimov --help` can show it
without loading the resolution.
"""

from __future__ import annotations

PRECEDENCE: tuple[tuple[str, str], ...] = (
    ("--sim, --replay", "the built-in simulator, or a recording"),
    ("--manager URL (+ --credential or MENLO_CREDENTIAL)", "sign in through the robot's manager"),
    ("--robot NAME", "that saved robot"),
    ("--url, --token, --api-key/--api-secret, --profile", "a LiveKit room"),
    ("MENLO_MANAGER_URL + MENLO_CREDENTIAL", "sign in through the robot's manager"),
    ("MENLO_ROBOT", "that saved robot"),
    ("LIVEKIT_URL, LIVEKIT_TOKEN, ASIMOV_PROFILE", "a LiveKit room"),
    ("the saved robots' default, else the only one", "that saved robot"),
    ("profiles.toml's default profile", "a LiveKit room"),
)
"""Where the robot comes from, first match wins (shown by `asimov --help` and the README)."""


def precedence_text() -> str:
    """The table as numbered lines, for `--help`."""
    rows = enumerate(PRECEDENCE, 1)
    return "\n".join(f"{n}. {source}: {gives}." for n, (source, gives) in rows)
