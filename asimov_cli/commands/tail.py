"""`asimov tail telemetry|events`: follow the robot's streams, for people or for jq.

Human view: one compact line per frame or event on stdout, after a note on
stderr naming the robot's protocol; telemetry faster than 10 Hz (a robot on
the UDP lane sends 200 Hz) is shown about 10 lines a second, the newest frame
each time, with a one-time note on stderr (`tail_pace`). `--every N` prints
every Nth frame instead, in either view. `--json`: one JSON object per line
(NDJSON, flushed per line), every frame unless `--every`, the wire's field
names and enum names, plus `protocol` (cloud or sdk) and `received_us` (when
this machine received it, µs since the epoch). `--count` counts the lines
printed. A cloud robot's frames are EdgeTelemetry; an SDK robot's
are RobotState, with that message's names (base_quat, battery, ...). An SDK
robot has no system events: `tail events` says so and ends (exit 3).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable, Sequence
from enum import StrEnum
from typing import TYPE_CHECKING, Annotated, TypeVar

import typer
from rich.text import Text

from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import (
    stdout_console,
    user_errors,
    write_line,
)
from asimov_cli.commands.signals import run_motion  # SIGTERM too finishes a --record file
from asimov_cli.completion.values import StaticValues
from asimov_cli.config import ConnectionOptions
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from asimov_cli.commands.tail_pace import Pacing
    from asimov_cli.model.state import EventFrame, TelemetryFrame
    from asimov_cli.session.session import RobotSession

# The session, the views and protobuf load inside the commands: `asimov --help` needs none.

T = TypeVar("T")

RECEIVED_US = "received_us"
PROTOCOL = "protocol"


@functools.cache
def telemetry_fields() -> tuple[str, ...]:
    """EdgeTelemetry's field names in wire order, RobotState's others, protocol, received_us."""
    from asimov_cli.wire import edge_cloud_pb2 as pb
    from asimov_cli.wire import robot_io_pb2 as io

    cloud = [f.name for f in pb.EdgeTelemetry.DESCRIPTOR.fields]
    sdk = [f.name for f in io.RobotState.DESCRIPTOR.fields if f.name not in cloud]
    return (*cloud, *sdk, PROTOCOL, RECEIVED_US)


@functools.cache
def event_fields() -> tuple[str, ...]:
    """EdgeEvent's field names in wire order, then protocol (always cloud) and received_us."""
    from asimov_cli.wire import edge_cloud_pb2 as pb

    return (*(f.name for f in pb.EdgeEvent.DESCRIPTOR.fields), PROTOCOL, RECEIVED_US)


class EventKind(StrEnum):
    """Which EdgeEvent is set."""

    error = "error"
    diagnostics = "diagnostics"
    controller = "controller"


Json = Annotated[bool, typer.Option("--json", help="One JSON object per line (NDJSON) on stdout.")]
Count = Annotated[
    int | None, typer.Option("--count", "-n", min=1, metavar="N", help="Stop after N lines.")
]
TelemetryCount = Annotated[
    int | None,
    typer.Option(
        "--count",
        "-n",
        min=1,
        metavar="N",
        help="Stop after N printed lines (frames left out by pacing or --every do not count).",
    ),
]
Every = Annotated[
    int | None,
    typer.Option(
        "--every",
        min=1,
        metavar="N",
        help="Print the first frame and every Nth after it (with --json too), instead of "
        "about 10 lines a second; --every 1 prints every frame.",
    ),
]
Once = Annotated[bool, typer.Option("--once", help="Print one line and exit (= --count 1).")]
Timeout = Annotated[
    float,
    typer.Option("--timeout", min=0.001, metavar="S", help="Seconds to wait for the first one."),
]


def _field_option(message: str, names: Callable[[], Sequence[str]], example: str) -> object:
    # StaticValues: the names go into the completion tree, so TAB needs no protobuf.
    return typer.Option(
        "--field",
        "-f",
        metavar="NAME",
        help=f"Keep only this {message} field (repeatable), e.g. {example}; "
        "protocol and received_us are always kept.",
        autocompletion=StaticValues(names).complete,
    )


TelemetryField = Annotated[
    list[str] | None, _field_option("telemetry", telemetry_fields, "joint_temp")
]
EventField = Annotated[list[str] | None, _field_option("EdgeEvent", event_fields, "diagnostics")]


def register(app: typer.Typer) -> None:
    """Add `tail telemetry` and `tail events` to the root app."""
    tail_app = typer.Typer(
        help="Follow the robot's telemetry or system events until Ctrl-C (or --count).",
        no_args_is_help=True,
    )
    tail_app.command("telemetry")(telemetry)
    tail_app.command("events")(events)
    app.add_typer(tail_app, name="tail")


def telemetry(
    ctx: typer.Context,
    as_json: Json = False,
    count: TelemetryCount = None,
    once: Once = False,
    every: Every = None,
    field: TelemetryField = None,
    timeout: Timeout = 10.0,
    gap_timeout: Annotated[
        float,
        typer.Option(
            "--gap-timeout",
            min=0.001,
            metavar="S",
            help="Seconds without a frame, after the first, before giving up (exit 1). "
            "A robot that left the room is given up on sooner: see --rejoin-timeout.",
        ),
    ] = 30.0,
) -> None:
    """Follow telemetry: sequence, mode, firmware age or battery, hottest motor, tilt, alerts.

    Frames come at 10 Hz over LiveKit, 200 Hz over UDP. Lines are printed
    about 10 a second, the newest frame each time (a one-time note on stderr
    says so when frames are left out), or the first and every Nth frame with
    --every N. --json prints every frame (every Nth with --every). --count
    counts the lines printed.

    When frames stop for 2 s (the link is lost) a warning goes to stderr and the
    tail keeps waiting: a restarted robot is picked up again by itself. After
    --gap-timeout seconds without a frame it ends with exit code 1.
    """
    with user_errors():
        limit = _limit(count, once)
        fields = _fields(field, telemetry_fields(), "telemetry")
    from asimov_cli.commands.tail_pace import telemetry_pacing
    from asimov_cli.commands.tail_view import TelemetryView

    options = connection_options(ctx)
    view = TelemetryView()
    emit = _emitter(lambda: _telemetry_dict(fields), view.line, as_json, bool(fields))
    pacing = telemetry_pacing(every, as_json, view.observe)
    run_motion(_follow_telemetry(options, emit, limit, timeout, gap_timeout, as_json, pacing))


def events(
    ctx: typer.Context,
    as_json: Json = False,
    count: Count = None,
    once: Once = False,
    kind: Annotated[
        list[EventKind] | None,
        typer.Option("--kind", "-k", case_sensitive=False, help="Only this kind (repeatable)."),
    ] = None,
    field: EventField = None,
    timeout: Timeout = 10.0,
) -> None:
    """Follow system events: errors, ~1/s diagnostics and controller changes.

    --timeout bounds the wait for the first event of any kind; --kind only filters
    what is printed (and counted).
    """
    with user_errors():
        limit = _limit(count, once)
        fields = _fields(field, event_fields(), "event")
    kinds = {str(k) for k in kind} if kind else None
    from asimov_cli.commands.tail_view import event_line

    options = connection_options(ctx)
    emit = _emitter(lambda: _event_dict(fields), event_line, as_json, bool(fields))
    run_motion(_follow_events(options, emit, limit, timeout, kinds))


# ------------------------------------------------------------------ input


def _limit(count: int | None, once: bool) -> int | None:
    if once and count is not None:
        raise UsageError("--once and --count cannot be used together")
    return 1 if once else count


def _fields(names: Sequence[str] | None, valid: Sequence[str], what: str) -> tuple[str, ...]:
    """The requested fields in wire order, received_us last; () means all.

    A field the robot's protocol does not have (imu_quat of a RobotState) is left out.
    """
    if not names:
        return ()
    for name in names:
        if name not in valid:
            raise UsageError(f"unknown {what} field {name!r}; valid fields: {', '.join(valid)}")
    return tuple(name for name in valid if name in names or name in (PROTOCOL, RECEIVED_US))


# ---------------------------------------------------------------- streams


async def _follow_telemetry(
    options: ConnectionOptions,
    emit: Callable[[TelemetryFrame], None],
    limit: int | None,
    timeout: float,
    gap_timeout: float,
    as_json: bool,
    pacing: Pacing,
) -> None:
    from asimov_cli.commands.connection import open_session
    from asimov_cli.commands.follow import Gaps, Undecodable, follow

    async with open_session(options) as session:
        stream = pacing(session.telemetry())
        if not as_json:
            emit = _noting_protocol(session, emit)
        gaps = Gaps(session.lost_after, gap_timeout)
        notice = Undecodable(session.telemetry_stats, "telemetry")
        ended = lambda: session.source_ended  # noqa: E731
        await follow(stream, emit, limit, timeout, gaps, "telemetry", notice, ended=ended)


async def _follow_events(
    options: ConnectionOptions,
    emit: Callable[[EventFrame], None],
    limit: int | None,
    timeout: float,
    kinds: set[str] | None,
) -> None:
    from asimov_cli.commands.connection import open_session
    from asimov_cli.commands.follow import Undecodable, follow

    def keep(event: EventFrame) -> bool:
        return kinds is None or event.kind in kinds

    async with open_session(options) as session:
        refuse_sdk_events(session)
        notice = Undecodable(session.event_stats, "event")
        ended = lambda: session.source_ended  # noqa: E731
        await follow(session.events(), emit, limit, timeout, None, "events", notice, keep, ended)


def refuse_sdk_events(session: RobotSession) -> None:
    """NotReached (exit 3): a robot on the SDK protocol has no system events to follow."""
    from asimov_cli.session.errors import NotReached
    from asimov_cli.wire.protocols import WireProtocol

    if session.protocol is WireProtocol.SDK:
        raise NotReached(
            f"{session.transport.description} speaks the sdk protocol, which has no system "
            "events; its diagnostics come in each RobotState: see `asimov diag` or "
            "`asimov tail telemetry --json`"
        )


def _noting_protocol(
    session: RobotSession, emit: Callable[[TelemetryFrame], None]
) -> Callable[[TelemetryFrame], None]:
    """`emit`, after one dim line on stderr before the first frame: the robot and its protocol."""
    from asimov_cli.commands.output import stderr_console
    from asimov_cli.model.text import escape_control

    first = True

    def noted(frame: TelemetryFrame) -> None:
        nonlocal first
        if first:
            first = False
            where = escape_control(session.transport.description)
            console = stderr_console()
            console.print(Text(f"{where}: {frame.protocol} protocol", style="dim"))
            console.file.flush()
        emit(frame)

    return noted


# ----------------------------------------------------------------- output


def _telemetry_dict(fields: tuple[str, ...]) -> Callable[[TelemetryFrame], dict[str, object]]:
    from asimov_cli.wire import jsonify

    def convert(frame: TelemetryFrame) -> dict[str, object]:
        state = frame.state
        if state is None:
            data = jsonify.telemetry_dict(frame.message)
        else:
            data = jsonify.message_dict(state)
        data[PROTOCOL] = str(frame.protocol)
        data[RECEIVED_US] = frame.received_us
        return {name: data[name] for name in fields if name in data} if fields else data

    return convert


def _event_dict(fields: tuple[str, ...]) -> Callable[[EventFrame], dict[str, object]]:
    from asimov_cli.wire import jsonify

    def convert(event: EventFrame) -> dict[str, object]:
        data = jsonify.event_dict(event.message)
        data[PROTOCOL] = "cloud"  # only the cloud protocol has system events
        data[RECEIVED_US] = event.received_us
        return {name: data[name] for name in fields} if fields else data

    return convert


def _emitter(
    make_convert: Callable[[], Callable[[T], dict[str, object]]],
    view: Callable[[T], Text],
    as_json: bool,
    selected: bool,
) -> Callable[[T], None]:
    """NDJSON lines, `name=value` pairs for selected fields, or the human view."""
    convert = make_convert() if as_json or selected else None
    if convert is not None and as_json:
        from asimov_cli.wire.jsonify import dumps_line

        return lambda item: write_line(dumps_line(convert(item)))
    console = stdout_console()

    def show(item: T) -> None:
        if convert is not None:
            pairs = (
                f"{k}={json.dumps(v, separators=(',', ':'))}" for k, v in convert(item).items()
            )
            console.print(Text("  ".join(pairs)))
        else:
            console.print(view(item))
        console.file.flush()

    return show
