"""The verbs of `asimov`, in help order: the name, the module, and the line `asimov --help` shows.

`asimov --help` lists the verbs from this table alone; a verb's module loads
when that verb is asked for (its `--help`, a run, a TAB Typer answers). So the
root help costs the same however many verbs there are. A new verb is a module
with `register(app)` and a row here; tests/cli/test_lazy_verbs.py fails if the
row's summary is not the first paragraph of the command's own help.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Verb:
    """One verb: `register(app)` in `module` adds the command `name` to the root app."""

    name: str
    module: str
    summary: str  # the first paragraph of the command's help, as `asimov --help` shows it
    panel: str | None = None  # the command's rich_help_panel (None: "Commands")


_PACKAGE = "asimov_cli.commands."

VERBS: tuple[Verb, ...] = (
    Verb(
        "status",
        _PACKAGE + "status",
        "Say whether the robot is ready (READY, NOT READY or FAULTED) and why; sends nothing.",
    ),
    Verb(
        "alerts",
        _PACKAGE + "alerts",
        "Show the robot's active alerts from the next telemetry frame, and its error_flags.",
    ),
    Verb(
        "diag",
        _PACKAGE + "diag",
        "Show the edge's next diagnostics snapshot and the link's health measured here.",
    ),
    Verb(
        "stats",
        _PACKAGE + "stats",
        "Measure the telemetry link over --duration seconds: rate, loss, bandwidth, ages.",
    ),
    Verb(
        "dashboard",
        _PACKAGE + "dashboard",
        "Live view of the robot (joints, mode, alerts, IMU, diagnostics, link) with keyboard "
        "teleop.",
    ),
    Verb(
        "stand",
        _PACKAGE + "stand",
        "Send STAND once; wait until the robot reports STAND and its ~2 s stand ramp is over.",
    ),
    Verb(
        "balance",
        _PACKAGE + "balance",
        "Balance in place: from STAND wait until armed, then MOVE at zero velocity.",
    ),
    Verb(
        "walk",
        _PACKAGE + "walk",
        "Walk at a velocity, re-sent at --rate, for --duration seconds; then send a zero.",
    ),
    Verb(
        "stop",
        _PACKAGE + "stop",
        "Stop the robot's motion now: a zero velocity, and a stop to every asimov client in "
        "the room.",
    ),
    Verb(
        "damp",
        _PACKAGE + "damp",
        "Send DAMP (every joint goes limp) and wait until the robot reports DAMP.",
    ),
    Verb(
        "play-trajectory",
        _PACKAGE + "play_trajectory",
        "Play joint keyframes from FILE on the robot, then send STAND.",
    ),
    Verb(
        "record",
        _PACKAGE + "record",
        "Record the robot's telemetry and system events to an MCAP file until Ctrl-C.",
    ),
    Verb(
        "photo",
        _PACKAGE + "photo",
        "Save the camera's next frame (never an earlier one) as a PNG or JPEG file.",
    ),
    Verb(
        "listen",
        _PACKAGE + "listen",
        "Record the robot's microphone to a WAV file until Ctrl-C (or --duration).",
    ),
    Verb(
        "play-sound",
        _PACKAGE + "play_sound",
        "Play a PCM WAV file on the robot's speaker, at the file's own rate and channels.",
    ),
    Verb(
        "sim",
        _PACKAGE + "sim",
        "Run the simulated robot in a LiveKit room, or on its UDP lane (--udp), until Ctrl-C.",
    ),
    Verb(
        "robots",
        _PACKAGE + "robots",
        "List the saved robots (add, use, remove them); `robots live` lists a LiveKit project's.",
    ),
    Verb(
        "setup",
        _PACKAGE + "setup",
        "Save a robot by answering questions on the terminal, then check that it answers.",
    ),
    Verb(
        "tail",
        _PACKAGE + "tail",
        "Follow the robot's telemetry or system events until Ctrl-C (or --count).",
    ),
)
