"""What `asimov robots` shows: which participants are robots, as a table or as NDJSON.

A participant is a robot when it publishes a data track named `telemetry` (the
cloud protocol) or `state` (the SDK's; see TRACK_PROTOCOL). One that publishes
both cannot be told apart: it is listed as `ambiguous`, with a warning.

The input is the server's answer as it came (rooms and their ParticipantInfo
messages), read through the few fields used here, so tests feed it made-up
answers. Every string in it was chosen by whoever joined the room: the table
shows it as Rich `Text` (never markup) passed through `escape_control`; the
JSON lines carry it exactly, escaped by the JSON encoder.
"""

from __future__ import annotations

import datetime
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Protocol

from rich.table import Table
from rich.text import Text

from asimov_cli.commands.output import stdout_console, warn, write_line
from asimov_cli.model.text import escape_control
from asimov_cli.wire.protocols import COMMANDS_TRACK_ATTRIBUTE, TRACK_PROTOCOL

AMBIGUOUS = "ambiguous"
"""The protocol shown for a participant that publishes both robot tracks."""


class NamedTrack(Protocol):
    """A data track as the server lists it (DataTrackInfo)."""

    @property
    def name(self) -> str: ...


class ListedParticipant(Protocol):
    """The fields of a ParticipantInfo that tell a robot and since when it is there."""

    @property
    def identity(self) -> str: ...
    @property
    def joined_at(self) -> int: ...
    @property
    def joined_at_ms(self) -> int: ...
    @property
    def attributes(self) -> Mapping[str, str]: ...
    @property
    def data_tracks(self) -> Iterable[NamedTrack]: ...


class ListedRoom(Protocol):
    """A room's name and its participants."""

    @property
    def room(self) -> str: ...
    @property
    def participants(self) -> Iterable[ListedParticipant]: ...


@dataclass(frozen=True)
class RobotRow:
    """One robot: where it is, what it speaks, since when, and if it takes the lossy track."""

    room: str
    identity: str
    protocol: str  # "cloud", "sdk" or AMBIGUOUS
    joined_at_ms: int
    commands_track: bool

    def record(self) -> dict[str, object]:
        """The row as the JSON object `--json` prints."""
        return {
            "room": self.room,
            "identity": self.identity,
            "protocol": self.protocol,
            "joined_at_ms": self.joined_at_ms,
            "joined_utc": _utc(self.joined_at_ms).isoformat(timespec="milliseconds"),
            "commands_track": self.commands_track,
        }


def find_robots(rooms: Iterable[ListedRoom]) -> list[RobotRow]:
    """The robots among the rooms' participants, sorted by room, then identity."""
    rows = []
    for entry in rooms:
        for participant in entry.participants:
            tracks = {track.name for track in participant.data_tracks}
            protocols = sorted({TRACK_PROTOCOL[name] for name in tracks & TRACK_PROTOCOL.keys()})
            if not protocols:
                continue
            rows.append(
                RobotRow(
                    room=entry.room,
                    identity=participant.identity,
                    protocol=protocols[0].value if len(protocols) == 1 else AMBIGUOUS,
                    joined_at_ms=participant.joined_at_ms or participant.joined_at * 1000,
                    commands_track=participant.attributes.get(COMMANDS_TRACK_ATTRIBUTE) == "1",
                )
            )
    return sorted(rows, key=lambda row: (row.room, row.identity))


def show_robots(rows: list[RobotRow], searched: str, *, as_json: bool, now_ms: int) -> None:
    """Print `rows`: NDJSON, or a table (a line saying none were found in `searched`).

    Warnings about ambiguous robots go to stderr either way.
    """
    if as_json:
        for row in rows:
            write_line(json.dumps(row.record(), separators=(",", ":")))
    elif rows:
        console = stdout_console()
        table = robots_table(rows, now_ms)
        # On a terminal the room and identity columns fold to fit; piped, nothing is cut.
        if not console.is_terminal:
            unbounded = console.options.update(max_width=1_000_000)
            console.width = max(console.width, console.measure(table, options=unbounded).maximum)
        console.print(table)
    else:
        write_line(f"no robots found in {escape_control(searched)}")
    for row in rows:
        if row.protocol == AMBIGUOUS:
            warn(
                f"{row.identity} in room {row.room} publishes both the telemetry and the state "
                "track, so its protocol is ambiguous: pick one with --protocol cloud or sdk"
            )


def robots_table(rows: list[RobotRow], now_ms: int) -> Table:
    """The human table: room, identity, protocol, since (UTC, and how long ago), commands track."""
    table = Table(box=None, pad_edge=False, header_style="bold")
    table.add_column("ROOM", overflow="fold")
    table.add_column("IDENTITY", overflow="fold")
    for header in ("PROTOCOL", "SINCE", "COMMANDS TRACK"):
        table.add_column(header, no_wrap=True)
    for row in rows:
        since = f"{_utc(row.joined_at_ms):%Y-%m-%d %H:%M:%S} UTC ({ago(now_ms - row.joined_at_ms)})"
        table.add_row(
            Text(escape_control(row.room)),
            Text(escape_control(row.identity)),
            Text(row.protocol, style="yellow" if row.protocol == AMBIGUOUS else ""),
            Text(since),
            Text("yes" if row.commands_track else "no"),
        )
    return table


def ago(elapsed_ms: int) -> str:
    """`elapsed_ms` as the two largest units, e.g. "42s ago", "5m 03s ago", "2d 4h ago"."""
    seconds = max(0, elapsed_ms) // 1000
    minutes, seconds = divmod(seconds, 60)
    hours, minutes = divmod(minutes, 60)
    days, hours = divmod(hours, 24)
    if days:
        return f"{days}d {hours}h ago"
    if hours:
        return f"{hours}h {minutes:02d}m ago"
    if minutes:
        return f"{minutes}m {seconds:02d}s ago"
    return f"{seconds}s ago"


def searched_rooms(count: int) -> str:
    """What was searched, for the "no robots found in ..." line: "3 rooms", "1 room"."""
    return f"{count} room{'' if count == 1 else 's'}"


def _utc(ms: int) -> datetime.datetime:
    return datetime.datetime.fromtimestamp(ms / 1000, datetime.UTC)
