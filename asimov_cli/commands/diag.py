"""`asimov diag`: the edge's next diagnostics snapshot, and the link's health measured here.

The robot emits EdgeDiagnostics on the system channel about once a second.
Meanwhile the command measures the telemetry link for `--window` seconds
(asimov_cli.model.link_stats) and prints both once the window is over and a
snapshot has arrived.

`--json` prints one object: {received_us, sequence, timestamp_us,
diagnostics: {the EdgeDiagnostics fields, exactly}, link: {measured_s,
frames, span_s, rate_hz, interval_ms, fw_age_ms, sequence, applied_cmd}};
with `--watch`, one such object per line (NDJSON), each `link` covering the
time since the previous one; and `protocol: "cloud"`. Exit 3 when no
diagnostics arrive within `--timeout`; with `--watch`, a later silence that
long ends with exit 1. A robot on the SDK protocol has no system events: its
report comes from RobotState and the RPC edge.getSystemInfo (diag_sdk.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

from asimov_cli.commands.options import connection_options
from asimov_cli.commands.output import stdout_console, user_errors, write_line
from asimov_cli.commands.signals import run_motion
from asimov_cli.session.errors import UsageError

if TYPE_CHECKING:
    from collections.abc import AsyncIterator, Callable

    from asimov_cli.config import ConnectionOptions
    from asimov_cli.model.link_stats import LinkStats
    from asimov_cli.model.state import EventFrame
    from asimov_cli.session.session import RobotSession

    Report = Callable[[EventFrame, dict[str, object]], None]


def register(app: typer.Typer) -> None:
    """Add `diag` to the root app."""
    app.command("diag")(diag)


def diag(
    ctx: typer.Context,
    window: Annotated[
        float,
        typer.Option(
            "--window",
            min=0.1,
            max=3600.0,
            metavar="S",
            help="Seconds of telemetry to measure the link over.",
        ),
    ] = 3.0,
    timeout: Annotated[
        float,
        typer.Option(
            "--timeout",
            min=0.001,
            max=86_400.0,
            metavar="S",
            help="Seconds to wait for diagnostics (exit 3 when none arrive).",
        ),
    ] = 5.0,
    watch: Annotated[
        bool, typer.Option("--watch", "-w", help="Print again on each diagnostics event.")
    ] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="One JSON object; NDJSON with --watch.")
    ] = False,
    count: Annotated[
        int | None,
        typer.Option(
            "--count", "-n", min=1, metavar="N", help="With --watch: stop after N reports."
        ),
    ] = None,
) -> None:
    """Show the edge's next diagnostics snapshot and the link's health measured here.

    Diagnostics: controller, provisioned, cloud and BLE links, camera and mic,
    ONNX inference timing, and a row per CAN bus (frames sent and received,
    errors, bus-offs). Link, measured by this client over --window seconds:
    telemetry rate and arrival interval, fw_age_ms (p50/p95/max), sequence
    gaps (lost, reordered) and the robot's timing of the last command it
    applied (applied_cmd).

    With --watch, a report per diagnostics event (about 1/s) until Ctrl-C or
    --count; each covers the link since the previous one. Exit 3 when no diagnostics
    arrive within --timeout.
    """
    with user_errors():
        if count is not None and not watch:
            raise UsageError("--count needs --watch")
    options = connection_options(ctx)
    reports = count if watch else 1
    run_motion(_diag(options, window, timeout, reports, as_json))


async def _diag(
    options: ConnectionOptions, window: float, timeout: float, reports: int | None, as_json: bool
) -> None:
    """Print `reports` reports (None: until Ctrl-C), the first after `window` seconds."""
    import asyncio
    import contextlib

    from asimov_cli.commands.connection import open_session
    from asimov_cli.commands.follow import Undecodable
    from asimov_cli.model.link_stats import LinkStats
    from asimov_cli.session.errors import LinkError, NotReached

    async with open_session(options) as session:
        from asimov_cli.wire.protocols import WireProtocol

        if session.protocol is WireProtocol.SDK:
            from asimov_cli.commands.diag_sdk import run_sdk

            await run_sdk(session, window, timeout, reports, as_json, _measure, _link)
            return
        report = _reporter(as_json)
        loop = asyncio.get_running_loop()
        holder = [LinkStats()]
        measuring = asyncio.create_task(_measure(session, holder))
        telemetry_notice = Undecodable(session.telemetry_stats, "telemetry")
        event_notice = Undecodable(session.event_stats, "event")
        try:
            async with (
                telemetry_notice.watching(),
                event_notice.watching(),
                _Diagnostics(session) as events,
            ):
                started = since = loop.time()
                event: EventFrame | None = None
                shown = 0
                try:
                    event = await events.within(timeout)
                    if event is None:
                        raise NotReached(
                            f"no diagnostics within {timeout:g} s{event_notice.detail()}"
                        )
                    # Until the window is over, a newer snapshot replaces the first.
                    while (left := started + window - loop.time()) > 0:
                        event = await events.within(left) or event
                    report(event, _link(holder, loop.time() - started))
                    shown = 1
                    while reports is None or shown < reports:
                        since = loop.time()
                        event = await events.within(timeout)
                        if event is None:
                            raise LinkError(f"diagnostics stopped: nothing for {timeout:g} s")
                        report(event, _link(holder, loop.time() - since))
                        shown += 1
                except RecordingOver:
                    # A replay ended: report a window it cut short, if it held anything.
                    if event is None:
                        raise NotReached("the recording holds no diagnostics") from None
                    if shown == 0:
                        report(event, _link(holder, loop.time() - since))
        finally:
            measuring.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await measuring


async def _measure(session: RobotSession, holder: list[LinkStats]) -> None:
    """Count every telemetry frame into the current LinkStats until the stream ends."""
    from asimov_cli.session.errors import AsimovError

    try:
        async for frame in session.telemetry():
            holder[0].add(frame)
    except AsimovError:
        pass  # a lost link: the events stream reports it


def _link(holder: list[LinkStats], measured_s: float) -> dict[str, object]:
    """The current measurement as a dict, and start the next one."""
    from asimov_cli.model.link_stats import LinkStats

    stats, holder[0] = holder[0], LinkStats()
    return {"measured_s": round(measured_s, 3), **stats.summary()}


class _Diagnostics:
    """The session's diagnostics events, read with timeouts that do not end the stream."""

    def __init__(self, session: RobotSession) -> None:
        from asimov_cli.commands.follow import TimedReads

        self._session = session
        self._reads = TimedReads(_only_diagnostics(session.events()))

    async def __aenter__(self) -> _Diagnostics:
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        await self._reads.__aexit__(*exc_info)

    async def within(self, timeout: float) -> EventFrame | None:
        """The next diagnostics event, or None when none comes within `timeout` seconds.

        RecordingOver when a replayed recording ended, LinkError when the link closed.
        """
        from asimov_cli.session.errors import LinkError

        event = await self._reads.within(timeout)
        if event is None and self._reads.ended:
            if self._session.source_ended:
                raise RecordingOver
            raise LinkError("the link closed while waiting for diagnostics")
        return event


async def _only_diagnostics(events: AsyncIterator[EventFrame]) -> AsyncIterator[EventFrame]:
    import contextlib

    async with contextlib.aclosing(events) as items:  # type: ignore[type-var]
        async for event in items:
            if event.kind == "diagnostics":
                yield event


class RecordingOver(Exception):
    """The replayed recording ended: there are no more diagnostics to wait for."""


def _reporter(as_json: bool) -> Report:
    if as_json:
        from asimov_cli.wire.jsonify import dumps_line, message_dict

        def write(event: EventFrame, link: dict[str, object]) -> None:
            message = event.message
            data = {
                "protocol": "cloud",
                "received_us": event.received_us,
                "sequence": message.sequence,
                "timestamp_us": message.timestamp_us,
                "diagnostics": message_dict(message.diagnostics),
                "link": link,
            }
            write_line(dumps_line(data))

        return write
    from rich.text import Text

    from asimov_cli.commands.diag_view import diagnostics_tables, link_table

    console = stdout_console()
    first = True

    def show(event: EventFrame, link: dict[str, object]) -> None:
        nonlocal first
        with user_errors():
            if not first:
                console.print(Text(""))
            first = False
            console.print(diagnostics_tables(event))
            console.print(Text(""))
            console.print(link_table(link))
            console.file.flush()

    return show
