"""`asimov diag` for a robot on the SDK protocol: diagnostics from RobotState, model from RPC.

This protocol has no system events. Its diagnostics (ONNX inference timing,
the policy loop's timing, CAN health, the battery) come in every RobotState,
and the robot's model and OS version from the RPC `edge.getSystemInfo`. So a
report is the latest state once `--window` seconds of the link were measured,
and with `--watch` one a second after that.

`--json`: {protocol: "sdk", received_us, sequence, timestamp_us, system_info:
{robot_model, robot_os_version, and any other key the robot gives, e.g. a
simulator's simulated: "true" and simulator: "asimov-cli <version>"; values as
text} or null, system_info_error, state:
{current_mode, protocol_version, firmware_epoch_id, error_flags, eol_mode,
battery, policy_timing, onnx_metrics, can_health}, link: {as for the cloud
protocol}}. The RobotState fields are as `jsonify.message_dict` writes them.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable, Coroutine
from typing import TYPE_CHECKING, Any

from rich.console import Group
from rich.text import Text

from asimov_cli.commands.alerts_view import clock, safe
from asimov_cli.commands.output import stdout_console, write_line
from asimov_cli.model.link_stats import LinkStats
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.session.errors import AsimovError, LinkError, NotReached
from asimov_cli.session.session import RobotSession
from asimov_cli.wire import robot_io
from asimov_cli.wire import robot_io_pb2 as io
from asimov_cli.wire.jsonify import dumps_line, message_dict

if TYPE_CHECKING:
    from rich.table import Table

WATCH_EVERY_S = 1.0
"""Seconds between `--watch` reports: the cloud protocol's diagnostics come about once a second."""

Measure = Callable[[RobotSession, list[LinkStats]], Coroutine[Any, Any, None]]
TakeLink = Callable[[list[LinkStats], float], dict[str, object]]


async def run_sdk(
    session: RobotSession,
    window: float,
    timeout: float,
    reports: int | None,
    as_json: bool,
    measure: Measure,
    take_link: TakeLink,
) -> None:
    """Print `reports` reports (None: until Ctrl-C), the first after `window` seconds."""
    loop = asyncio.get_running_loop()
    holder = [LinkStats()]
    measuring = asyncio.create_task(measure(session, holder))
    show = _json_report if as_json else _human_report()
    try:
        info, info_error = await _system_info(session)
        started = since = loop.time()
        frame = await _fresh_state(session, timeout, first=True)
        shown = 0
        while reports is None or shown < reports:
            wait = (
                started + window - loop.time()
                if shown == 0
                else since + WATCH_EVERY_S - loop.time()
            )
            if wait > 0:
                await asyncio.sleep(wait)
            frame = await _fresh_state(session, timeout, first=False)
            now = loop.time()
            show(frame, info, info_error, take_link(holder, now - since))
            since = now
            shown += 1
    finally:
        measuring.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await measuring


async def _system_info(session: RobotSession) -> tuple[dict[str, str] | None, str | None]:
    """The RPC's answer, or why there is none (the report goes on without it)."""
    try:
        return await session.system_info(), None
    except AsimovError as error:
        return None, str(error)


async def _fresh_state(session: RobotSession, timeout: float, *, first: bool) -> TelemetryFrame:
    try:
        frame = await session.wait_for_telemetry(timeout)
    except NotReached:
        if first:
            raise
        raise LinkError(f"RobotState stopped: nothing fresh for {timeout:g} s") from None
    assert frame.state is not None  # the session decoded it as a RobotState
    return frame


def state_diagnostics(state: io.RobotState) -> dict[str, object]:
    """What a RobotState says about the robot's health, by its field names."""
    data = message_dict(state)
    keys = (
        "current_mode", "protocol_version", "firmware_epoch_id", "error_flags", "eol_mode",
        "battery", "policy_timing", "onnx_metrics", "can_health",
    )  # fmt: skip
    return {key: data[key] for key in keys}


def _json_report(
    frame: TelemetryFrame, info: dict[str, str] | None, error: str | None, link: dict[str, object]
) -> None:
    state = frame.state
    assert state is not None
    data = {
        "protocol": "sdk",
        "received_us": frame.received_us,
        "sequence": state.sequence,
        "timestamp_us": state.timestamp_us,
        "system_info": info,
        "system_info_error": error,
        "state": state_diagnostics(state),
        "link": link,
    }
    write_line(dumps_line(data))


def _human_report() -> Callable[
    [TelemetryFrame, dict[str, str] | None, str | None, dict[str, object]], None
]:
    from asimov_cli.commands.diag_view import link_table

    console = stdout_console()
    first = True

    def show(
        frame: TelemetryFrame,
        info: dict[str, str] | None,
        error: str | None,
        link: dict[str, object],
    ) -> None:
        nonlocal first
        if not first:
            console.print(Text(""))
        first = False
        console.print(state_tables(frame, info, error))
        console.print(Text(""))
        console.print(link_table(link))
        console.file.flush()

    return show


def state_tables(frame: TelemetryFrame, info: dict[str, str] | None, error: str | None) -> Group:
    """The robot, its battery and its timing, from one RobotState and the RPC's answer."""
    from asimov_cli.commands.diag_view import Pairs, can_table

    state = frame.state
    assert state is not None
    title = Text("Robot diagnostics", style="bold")
    title.append(
        f"  (sdk protocol, RobotState #{state.sequence}, received {clock(frame.received_us)})"
    )
    rows = Pairs()
    if info is not None:
        rows.add_row("model", safe(info.get("robot_model", "?")))
        rows.add_row("OS version", safe(info.get("robot_os_version", "?")))
        if info.get("simulated") == "true":
            simulator = info.get("simulator")
            rows.add_row(
                "simulated",
                Text("yes", style="yellow") + (safe(f" ({simulator})") if simulator else Text("")),
            )
    else:
        unknown = f"unknown ({error or 'no edge.getSystemInfo'})"
        rows.add_row("model", Text(unknown, style="yellow"))
    skewed = state.protocol_version != robot_io.PROTOCOL_VERSION
    rows.add_row(
        "protocol_version", Text(str(state.protocol_version), style="bold red" if skewed else "")
    )
    rows.add_row("firmware epoch", Text(str(state.firmware_epoch_id)))
    rows.add_row("mode", Text(str(frame.mode)))
    if state.eol_mode:
        rows.add_row("EOL", Text("factory end-of-line test mode", style="bold red"))
    b = robot_io.battery_of(state)
    if b is not None:
        battery = Text(
            f"{b.soc_percent:.0f}%, {b.voltage_v:.2f} V, {b.current_a:.2f} A, "
            f"max cell {b.max_cell_temp_c:.1f} °C"
        )
        if b.protection_flags:
            battery.append(f", protection flags {b.protection_flags:#x}", style="bold red")
        rows.add_row("battery", battery)
    else:
        rows.add_row("battery", Text("not reported", style="yellow"))
    if state.HasField("policy_timing"):
        t = state.policy_timing
        rows.add_row(
            "policy loop",
            Text(f"avg {t.avg_cycle_us} µs, max {t.max_cycle_us} µs, jitter {t.jitter_us} µs"),
        )
    if state.HasField("onnx_metrics"):
        o = state.onnx_metrics
        rows.add_row(
            "ONNX",
            Text(
                f"avg {o.avg_inference_ms:.2f} ms, max {o.max_inference_ms:.2f} ms, "
                f"{o.inference_count} inferences"
            ),
        )
    can: Table | Text = can_table(list(state.can_health))
    return Group(title, *rows.lines(), Text(""), can)
