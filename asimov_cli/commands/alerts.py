"""`asimov alerts`: the robot's active alerts, their changes, or the maker's catalog.

Output shapes (`--json`):
- snapshot: one JSON object, {received_us, sequence, fw_timestamp_us, fw_mode,
  critical, alerts: [...], error_flags: {value, damp_latched, faults}};
- `--watch`: NDJSON, one object per change, {change, received_us, sequence,
  fw_timestamp_us, alert, error_flags} with `alert` or `error_flags` null;
- `--catalog`: NDJSON, one object per alert the catalog defines
  ({id, name, severity, description}); `jq -s` makes it an array.

Exit codes: 0 no active alert is critical, 5 (EXIT_CRITICAL) one is, 3 no
telemetry, 1 a lost link, 2 bad input, 130 Ctrl-C.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import stdout_console, user_errors, write_line
from asimov_cli.commands.signals import run_motion
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from collections.abc import Callable

    from asimov_cli.config import ConnectionOptions
    from asimov_cli.model.active_alerts import AlertChange
    from asimov_cli.model.alerts import FaultSummary
    from asimov_cli.model.state import TelemetryFrame

EXIT_CRITICAL = 5
"""Exit code when a critical alert is active (so scripts can gate on it)."""


def register(app: typer.Typer) -> None:
    """Add `alerts` to the root app."""
    app.command("alerts")(alerts)


def alerts(
    ctx: typer.Context,
    watch: Annotated[
        bool,
        typer.Option("--watch", "-w", help="Stream alerts as they are raised and cleared."),
    ] = False,
    catalog: Annotated[
        bool,
        typer.Option(
            "--catalog", help="List every alert the maker's catalog defines (no robot needed)."
        ),
    ] = False,
    as_json: Annotated[
        bool,
        typer.Option(
            "--json",
            help="One JSON object; NDJSON (one object per line) with --watch or --catalog.",
        ),
    ] = False,
    count: Annotated[
        int | None,
        typer.Option(
            "--count", "-n", min=1, metavar="N", help="With --watch: stop after N changes."
        ),
    ] = None,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout", min=0.001, max=86_400.0, metavar="S", help="Seconds to wait for telemetry."
        ),
    ] = 10.0,
    gap_timeout: Annotated[
        float,
        typer.Option(
            "--gap-timeout",
            min=0.001,
            max=86_400.0,
            metavar="S",
            help="With --watch: seconds without a frame, after the first, before giving up "
            "(exit 1).",
        ),
    ] = 30.0,
) -> None:
    """Show the robot's active alerts from the next telemetry frame, and its error_flags.

    Each alert with its severity, joint or source, value against threshold and
    how long it has been active (on the firmware clock), critical first; then
    the sticky error_flags word decoded (DAMP latched, critical faults).

    --watch prints one line per change (active at start, raised, cleared,
    error_flags) until Ctrl-C or --count. --catalog lists the maker's alert
    catalog without connecting.

    Exit codes: 0 when no active alert is critical, 5 when one is (for --watch:
    at the end), 3 no telemetry within --timeout.
    """
    with user_errors():
        if catalog and watch:
            raise UsageError("--catalog and --watch cannot be used together")
        if count is not None and not watch:
            raise UsageError("--count needs --watch")
    if catalog:
        _print_catalog(as_json)
        return
    options = connection_options(ctx)
    if watch:
        critical = run_motion(_watch(options, as_json, count, timeout, gap_timeout))
    else:
        critical = _print_snapshot(run_motion(_next_frame(options, timeout)), as_json)
    if critical:
        raise typer.Exit(EXIT_CRITICAL)


# ---------------------------------------------------------------- catalog


def _print_catalog(as_json: bool) -> None:
    from asimov_cli.model.alerts import catalog

    entries = catalog()
    if as_json:
        from asimov_cli.wire.jsonify import dumps_line

        for entry in entries:
            write_line(
                dumps_line(
                    {
                        "id": entry.id,
                        "name": entry.name,
                        "severity": entry.severity.name,
                        "description": entry.description,
                    }
                )
            )
        return
    from asimov_cli.commands.alerts_view import catalog_lines

    console = stdout_console()
    with user_errors():
        for line in catalog_lines(entries):
            console.print(line)


# --------------------------------------------------------------- snapshot


async def _next_frame(options: ConnectionOptions, timeout: float) -> TelemetryFrame:
    from asimov_cli.commands.connection import open_session
    from asimov_cli.commands.follow import Undecodable, follow

    frames: list[TelemetryFrame] = []
    async with open_session(options) as session:
        notice = Undecodable(session.telemetry_stats, "telemetry")
        ended = lambda: session.source_ended  # noqa: E731
        await follow(
            session.telemetry(), frames.append, 1, timeout, None, "telemetry", notice, ended=ended
        )
    return frames[0]


def _print_snapshot(frame: TelemetryFrame, as_json: bool) -> bool:
    """Print the frame's alerts; True when one is critical."""
    from asimov_cli.model.active_alerts import active_alerts, any_critical
    from asimov_cli.model.alerts import describe_error_flags

    message = frame.message
    active = active_alerts(message)
    faults = describe_error_flags(message.error_flags)
    critical = any_critical(active)
    if as_json:
        from asimov_cli.wire.jsonify import dumps_line

        write_line(
            dumps_line(
                {
                    "protocol": str(frame.protocol),
                    "received_us": frame.received_us,
                    "sequence": message.sequence,
                    "fw_timestamp_us": message.fw_timestamp_us,
                    "fw_mode": _mode_name(frame),
                    "critical": critical,
                    "alerts": [alert.to_dict() for alert in active],
                    "error_flags": _faults_dict(faults),
                }
            )
        )
    else:
        from asimov_cli.commands.alerts_view import snapshot

        console = stdout_console()
        with user_errors():
            console.print(snapshot(frame, active, faults))
    return critical


def _mode_name(frame: TelemetryFrame) -> str | int:
    """The mode by its wire name: FirmwareMode's, or for an SDK robot ControlMode's."""
    from asimov_cli.wire import edge_cloud_pb2 as pb
    from asimov_cli.wire import robot_io_pb2 as io

    if frame.state is not None:
        return _enum_name(io.ControlMode, frame.state.current_mode)
    return _enum_name(pb.FirmwareMode, frame.message.fw_mode)


def _faults_dict(faults: FaultSummary) -> dict[str, object]:
    return {
        "value": faults.value,
        "damp_latched": faults.damp_latched,
        "faults": list(faults.faults),
    }


def _enum_name(enum: object, value: int) -> str | int:
    try:
        return str(enum.Name(value))  # type: ignore[attr-defined]
    except ValueError:
        return value


# ------------------------------------------------------------------ watch


class _Enough(Exception):
    """--count changes were printed."""


async def _watch(
    options: ConnectionOptions,
    as_json: bool,
    count: int | None,
    timeout: float,
    gap_timeout: float,
) -> bool:
    """Print changes until Ctrl-C, a lost link or `count`; True if a critical alert is active."""
    import contextlib

    from asimov_cli.commands.connection import open_session
    from asimov_cli.commands.follow import Gaps, Undecodable, follow
    from asimov_cli.model.active_alerts import AlertTracker

    tracker = AlertTracker()
    emit = _change_emitter(as_json)
    shown = 0

    def on_frame(frame: TelemetryFrame) -> None:
        nonlocal shown
        for change in tracker.update(frame.message):
            emit(change, frame)
            shown += 1
            if count is not None and shown >= count:
                raise _Enough

    async with open_session(options) as session:
        gaps = Gaps(session.lost_after, gap_timeout)
        notice = Undecodable(session.telemetry_stats, "telemetry")
        ended = lambda: session.source_ended  # noqa: E731
        with contextlib.suppress(_Enough):
            stream = session.telemetry()
            await follow(stream, on_frame, None, timeout, gaps, "telemetry", notice, ended=ended)
    return tracker.critical


def _change_emitter(as_json: bool) -> Callable[[AlertChange, TelemetryFrame], None]:
    if as_json:
        from asimov_cli.wire.jsonify import dumps_line

        def write(change: AlertChange, frame: TelemetryFrame) -> None:
            faults = change.faults
            write_line(
                dumps_line(
                    {
                        "change": change.kind,
                        "protocol": str(frame.protocol),
                        "received_us": frame.received_us,
                        "sequence": frame.sequence,
                        "fw_timestamp_us": frame.message.fw_timestamp_us,
                        "alert": change.alert.to_dict() if change.alert is not None else None,
                        "error_flags": _faults_dict(faults) if faults is not None else None,
                    }
                )
            )

        return write
    from asimov_cli.commands.alerts_view import change_line

    console = stdout_console()

    def show(change: AlertChange, frame: TelemetryFrame) -> None:
        console.print(change_line(change, frame))
        console.file.flush()

    return show
