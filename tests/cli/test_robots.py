"""`asimov robots live`: which participants are robots, how they are shown, and every refusal.

The server's answers are made up here (real livekit-api messages from a fake
RoomService), so these tests need no server; tests/e2e/test_robots_livekit.py
asks a real one. Two tests talk to a socket on 127.0.0.1 that never answers
as a server would: a closed port, and one that accepts and stays silent.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import pytest
from cli_helpers import Run, ndjson
from livekit import api

from asimov_cli.commands.robots_view import RobotRow, ago, find_robots, show_robots
from asimov_cli.transports import livekit_rooms
from asimov_cli.transports.livekit_rooms import (
    RoomParticipants,
    ServerAccess,
    fetch_room_participants,
)

URL = "ws://lk.example:7880"
KEYS = ("--url", URL, "--api-key", "key", "--api-secret", "secret")
JOINED_MS = 1_780_000_000_123  # 2026-05-28 20:26:40.123 UTC
JOINED_UTC = "2026-05-28T20:26:40.123+00:00"


def participant(
    identity: str,
    *tracks: str,
    attributes: Mapping[str, str] | None = None,
    joined_at_ms: int = JOINED_MS,
    joined_at: int = 0,
) -> api.ParticipantInfo:
    return api.ParticipantInfo(
        identity=identity,
        joined_at=joined_at or joined_at_ms // 1000,
        joined_at_ms=joined_at_ms,
        attributes=dict(attributes or {}),
        data_tracks=[api.DataTrackInfo(name=name) for name in tracks],
    )


@dataclass
class FakeRoomService:
    """A RoomService that answers from `rooms` (or raises the error set for a call)."""

    rooms: dict[str, list[api.ParticipantInfo]]
    errors: dict[str, Exception] = field(default_factory=dict)  # "list_rooms" or a room name
    calls: list[str] = field(default_factory=list)

    async def list_rooms(self, list: api.ListRoomsRequest) -> api.ListRoomsResponse:
        self.calls.append("ListRooms")
        if "list_rooms" in self.errors:
            raise self.errors["list_rooms"]
        return api.ListRoomsResponse(rooms=[api.Room(name=name) for name in self.rooms])

    async def list_participants(
        self,
        list: api.ListParticipantsRequest,
    ) -> api.ListParticipantsResponse:
        self.calls.append(f"ListParticipants {list.room}")
        if list.room in self.errors:
            raise self.errors[list.room]
        return api.ListParticipantsResponse(participants=self.rooms.get(list.room, []))


@pytest.fixture
def server(monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[FakeRoomService, list[ServerAccess]]]:
    """The fake service the CLI's listing reads, and every ServerAccess it was asked with."""
    fake = FakeRoomService(rooms={})
    seen: list[ServerAccess] = []

    async def listing(access: ServerAccess, room: str | None = None) -> list[RoomParticipants]:
        seen.append(access)
        return await fetch_room_participants(fake, access, room)

    monkeypatch.setattr(livekit_rooms, "list_room_participants", listing)
    yield fake, seen


def two_robots() -> dict[str, list[api.ParticipantInfo]]:
    return {
        "robot-b": [
            participant("operator"),  # no robot track: not a robot
            participant("sdk-bot", "state", attributes={"asimov.commands_track": "1"}),
        ],
        "robot-a": [participant("cloud-bot", "telemetry", attributes={"x": "y"})],
    }


# ---------------------------------------------------------------- which are robots
def test_find_robots_tells_the_protocol_by_track_and_skips_other_participants() -> None:
    rooms = [RoomParticipants(name, people) for name, people in two_robots().items()]
    assert find_robots(rooms) == [
        RobotRow("robot-a", "cloud-bot", "cloud", JOINED_MS, commands_track=False),
        RobotRow("robot-b", "sdk-bot", "sdk", JOINED_MS, commands_track=True),
    ]


def test_a_participant_with_both_tracks_is_ambiguous() -> None:
    rooms = [RoomParticipants("r", [participant("both", "telemetry", "state", "video")])]
    assert [row.protocol for row in find_robots(rooms)] == ["ambiguous"]


@pytest.mark.parametrize(("value", "takes"), [("1", True), ("0", False), ("true", False)])
def test_the_commands_track_needs_the_attribute_set_to_1(value: str, takes: bool) -> None:
    rooms = [
        RoomParticipants(
            "r", [participant("b", "state", attributes={"asimov.commands_track": value})]
        )
    ]
    assert find_robots(rooms)[0].commands_track is takes


def test_joined_at_seconds_stand_in_when_the_server_gives_no_milliseconds() -> None:
    rooms = [
        RoomParticipants("r", [participant("b", "state", joined_at_ms=0, joined_at=1_700_000_000)])
    ]
    assert find_robots(rooms)[0].joined_at_ms == 1_700_000_000_000


@pytest.mark.parametrize(
    ("elapsed_ms", "text"),
    [
        (-5_000, "0s ago"),  # a server clock ahead of ours
        (42_999, "42s ago"),
        (5 * 60_000 + 3_000, "5m 03s ago"),
        (3 * 3_600_000 + 7 * 60_000, "3h 07m ago"),
        (2 * 86_400_000 + 4 * 3_600_000 + 59_000, "2d 4h ago"),
    ],
)
def test_how_long_ago(elapsed_ms: int, text: str) -> None:
    assert ago(elapsed_ms) == text


# ---------------------------------------------------------------- what is printed
def test_the_table_shows_room_identity_protocol_since_and_the_commands_track(
    capsys: pytest.CaptureFixture[str],
) -> None:
    rows = [
        RobotRow("robot-a", "cloud-bot", "cloud", JOINED_MS, commands_track=False),
        RobotRow("robot-b", "sdk-bot", "sdk", JOINED_MS, commands_track=True),
    ]
    show_robots(rows, "2 rooms", as_json=False, now_ms=JOINED_MS + 5 * 60_000 + 3_000)
    out, err = capsys.readouterr()
    lines = [line.split() for line in out.splitlines()]
    assert lines[0] == ["ROOM", "IDENTITY", "PROTOCOL", "SINCE", "COMMANDS", "TRACK"]
    since = ["2026-05-28", "20:26:40", "UTC", "(5m", "03s", "ago)"]
    assert lines[1] == ["robot-a", "cloud-bot", "cloud", *since, "no"]
    assert lines[2] == ["robot-b", "sdk-bot", "sdk", *since, "yes"]
    assert err == ""


def test_json_is_one_object_per_robot_and_nothing_else(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    fake, _ = server
    fake.rooms = two_robots()
    result = run(*KEYS, "robots", "live", "--json")
    assert result.exit_code == 0, result.stderr
    assert ndjson(result.stdout) == [
        {
            "room": "robot-a",
            "identity": "cloud-bot",
            "protocol": "cloud",
            "joined_at_ms": JOINED_MS,
            "joined_utc": JOINED_UTC,
            "commands_track": False,
        },
        {
            "room": "robot-b",
            "identity": "sdk-bot",
            "protocol": "sdk",
            "joined_at_ms": JOINED_MS,
            "joined_utc": JOINED_UTC,
            "commands_track": True,
        },
    ]
    assert result.stderr == ""


def test_an_ambiguous_robot_is_shown_and_said_so(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    fake, _ = server
    fake.rooms = {"lab": [participant("twin", "telemetry", "state")]}
    human = run(*KEYS, "robots", "live")
    as_json = run(*KEYS, "robots", "live", "--json")
    assert human.exit_code == as_json.exit_code == 0
    assert human.stdout.splitlines()[1].split()[:3] == ["lab", "twin", "ambiguous"]
    assert [line["protocol"] for line in ndjson(as_json.stdout)] == ["ambiguous"]
    for result in (human, as_json):
        assert result.stderr == (
            "asimov: warning: twin in room lab publishes both the telemetry and the state "
            "track, so its protocol is ambiguous: pick one with --protocol cloud or sdk\n"
        )


def test_no_robots_is_one_clear_line_and_exit_0(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    fake, _ = server
    fake.rooms = {"empty": [], "people": [participant("operator")]}
    human = run(*KEYS, "robots", "live")
    as_json = run(*KEYS, "robots", "live", "--json")
    one_room = run(*KEYS, "robots", "live", "--room", "nowhere")
    assert (human.exit_code, as_json.exit_code, one_room.exit_code) == (0, 0, 0)
    assert human.stdout == "no robots found in 2 rooms\n"
    assert as_json.stdout == as_json.stderr == ""
    assert one_room.stdout == "no robots found in room nowhere\n"


def test_room_asks_only_for_that_rooms_participants(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    fake, _ = server
    fake.rooms = two_robots()
    result = run(*KEYS, "robots", "live", "--room", "robot-b", "--json")
    assert result.exit_code == 0, result.stderr
    assert [line["identity"] for line in ndjson(result.stdout)] == ["sdk-bot"]
    assert fake.calls == ["ListParticipants robot-b"]  # no ListRooms: roomAdmin is enough


def test_the_connection_options_room_and_robot_are_not_used(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    fake, seen = server
    fake.rooms = two_robots()
    env = {"ASIMOV_ROOM": "robot-a", "ASIMOV_IDENTITY": "cloud-bot"}
    result = run(*KEYS, "--connect-timeout", "2.5", "robots", "live", "--json", env=env)
    assert result.exit_code == 0, result.stderr
    assert [line["room"] for line in ndjson(result.stdout)] == ["robot-a", "robot-b"]
    assert fake.calls[0] == "ListRooms"
    assert seen == [ServerAccess(URL, "key", "secret", None, timeout_s=2.5)]


def test_a_token_is_used_as_given(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    _, seen = server
    result = run("--url", URL, "--token", "a.b.c", "robots", "live", env={"LIVEKIT_API_KEY": "key"})
    assert result.exit_code == 0, result.stderr
    assert seen[0].token == "a.b.c"


HOSTILE_ROOM = "lab\x1b[2J[bold]x[/bold]"
HOSTILE_IDENTITY = "bot\u202e\x07"


def test_room_and_identity_are_escaped_for_people_and_exact_in_json(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    fake, _ = server
    fake.rooms = {HOSTILE_ROOM: [participant(HOSTILE_IDENTITY, "telemetry", "state")]}
    human = run(*KEYS, "robots", "live")
    as_json = run(*KEYS, "robots", "live", "--json")
    row = human.stdout.splitlines()[1].split()
    assert row[:2] == ["lab\\x1b[2J[bold]x[/bold]", "bot\\u202e\\x07"]
    for text in (human.stdout, human.stderr, as_json.stderr):
        assert not {"\x1b", "\x07", "\u202e"} & set(text)
    (line,) = ndjson(as_json.stdout)
    assert (line["room"], line["identity"]) == (HOSTILE_ROOM, HOSTILE_IDENTITY)


# ---------------------------------------------------------------- refusals
def server_error(code: str, message: str, status: int) -> api.ServerError:
    return api.ServerError(code, message, status=status)


DENIED = server_error("unauthenticated", "permissions denied", 401)  # what livekit-server says


@pytest.mark.parametrize(
    ("failing", "error", "line"),
    [
        ("list_rooms", DENIED, f"the credentials for {URL} lack the roomList grant"),
        (
            "robot-b",
            server_error("permission_denied", "no", 403),
            f"the credentials for {URL} lack the roomAdmin grant for room robot-b",
        ),
        (
            "list_rooms",
            server_error("unknown", "", 401),
            f"the LiveKit server at {URL} refused the API key, secret or token",
        ),
        (
            "robot-a",
            server_error("internal", "boom", 500),
            f"the LiveKit server at {URL} answered HTTP 500 (internal: boom)",
        ),
    ],
)
def test_a_refusal_is_one_line_and_exit_1(
    run: Run,
    server: tuple[FakeRoomService, list[ServerAccess]],
    failing: str,
    error: Exception,
    line: str,
) -> None:
    fake, _ = server
    fake.rooms = two_robots()
    fake.errors[failing] = error
    result = run(*KEYS, "robots", "live", "--json")
    assert result.exit_code == 1
    assert result.stdout == ""
    (shown,) = result.stderr.splitlines()
    assert shown.startswith(f"asimov: error: {line}")


def test_a_room_that_closed_while_listing_is_left_out(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    fake, _ = server
    fake.rooms = two_robots()
    fake.errors["robot-a"] = server_error("not_found", "room not found", 404)
    result = run(*KEYS, "robots", "live", "--json")
    assert result.exit_code == 0, result.stderr
    assert [line["room"] for line in ndjson(result.stdout)] == ["robot-b"]


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            (),
            "`asimov robots live` needs the LiveKit server: pass --url (LIVEKIT_URL) or a "
            "--profile",
        ),
        (("--url", URL), f"no credentials for {URL}: pass --api-key and --api-secret"),
        (("--url", URL, "--api-key", "k"), "`asimov robots live` needs --api-secret"),
        (("--url", URL, "--api-secret", "s"), "`asimov robots live` needs --api-key"),
        (("--url", "ftp://x", "--token", "t"), "--url must start with ws://"),
        (("--sim",), "`asimov robots live` asks a LiveKit server for its rooms; --sim has none"),
        ((*KEYS, "--record", "x.mcap"), "`asimov robots live` opens no robot session"),
    ],
)
def test_missing_credentials_or_server_is_a_usage_error(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]], args: Sequence[str], line: str
) -> None:
    fake, seen = server
    result = run(*args, "robots", "live")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"asimov: error: {line}")
    assert len(result.stderr.splitlines()) == 1
    assert seen == [] and fake.calls == []


def test_an_empty_room_name_is_a_usage_error(
    run: Run, server: tuple[FakeRoomService, list[ServerAccess]]
) -> None:
    result = run(*KEYS, "robots", "live", "--room", " ")
    assert result.exit_code == 2
    assert result.stderr == "asimov: error: --room needs a room name\n"


# ---------------------------------------------------------------- no server there
@pytest.fixture
def closed_port() -> Iterator[int]:
    """A port on 127.0.0.1 that refuses connections: bound, never listening."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        yield sock.getsockname()[1]


@pytest.fixture
def silent_port() -> Iterator[int]:
    """A port on 127.0.0.1 that accepts connections (the kernel's backlog) and never answers."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen(8)
        yield sock.getsockname()[1]


def test_a_closed_port_is_one_line_and_exit_1(run: Run, closed_port: int) -> None:
    url = f"ws://127.0.0.1:{closed_port}"
    result = run("--url", url, "--api-key", "key", "--api-secret", "secret", "robots", "live")
    assert result.exit_code == 1
    assert result.stdout == ""
    assert result.stderr == (
        f"asimov: error: cannot reach the LiveKit server at {url}: Connection refused\n"
    )


def test_a_server_that_never_answers_is_given_up_after_the_connect_timeout(
    run: Run, silent_port: int
) -> None:
    url = f"http://127.0.0.1:{silent_port}"
    args = ("--url", url, "--token", "a.b.c", "--connect-timeout", "0.3")
    result = run(*args, "robots", "live")
    assert result.exit_code == 1
    assert result.stderr == (
        f"asimov: error: the LiveKit server at {url} did not answer within 0.3 s\n"
    )
