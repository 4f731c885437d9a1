"""The human view of `asimov diag`: Rich tables of the edge's diagnostics and the link.

Rich `Text` only (never markup strings); robot strings go through
`escape_control`. `link` is a `LinkStats.summary()` dict plus `measured_s`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from rich.console import Group
from rich.table import Table
from rich.text import Text

from asimov_cli.commands.alerts_view import clock, safe
from asimov_cli.model.state import EventFrame
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io_pb2 as io


class Pairs:
    """Label/value lines with the values aligned (a table without trailing padding)."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, Text]] = []

    def add_row(self, label: str, value: Text) -> None:
        self.rows.append((label, value))

    def lines(self) -> list[Text]:
        width = max(len(label) for label, _ in self.rows)
        return [
            Text(f"{label:<{width}}  ", style="bold").append_text(value)
            for label, value in self.rows
        ]


def _flag(on: bool, yes: str, no: str) -> Text:
    return Text(yes, style="green") if on else Text(no, style="yellow")


def diagnostics_tables(event: EventFrame) -> Group:
    """The EdgeDiagnostics of `event`: a table of its fields and one of its CAN buses."""
    diag = event.message.diagnostics
    title = Text("Edge diagnostics", style="bold")
    title.append(f"  (event #{event.message.sequence}, received {clock(event.received_us)})")
    fields = Pairs()
    fields.add_row("controller", safe(diag.controller) if diag.controller else Text("none"))
    fields.add_row("provisioned", _flag(diag.provisioned, "yes", "no"))
    fields.add_row("cloud", _flag(diag.cloud_connected, "connected", "not connected"))
    fields.add_row("BLE", _flag(diag.ble_connected, "connected", "not connected"))
    fields.add_row("camera", _flag(diag.camera_active, "active", "inactive"))
    fields.add_row("mic", _flag(diag.mic_active, "active", "inactive"))
    fields.add_row(
        "ONNX",
        Text(
            f"avg {diag.onnx_avg_ms:.2f} ms, max {diag.onnx_max_ms:.2f} ms, "
            f"{diag.onnx_count} inferences"
        ),
    )
    return Group(title, *fields.lines(), Text(""), can_table(list(diag.can_health)))


def can_table(buses: Sequence[pb.CanBusHealth | io.CanMetrics]) -> Table | Text:
    """One row per CAN bus: frames sent and received, errors, bus-offs."""
    if not buses:
        return Text("CAN: no buses reported", style="yellow")
    table = Table(box=None, pad_edge=False, header_style="bold")
    table.add_column("CAN BUS", no_wrap=True)
    for name in ("FRAMES SENT", "FRAMES RECEIVED", "ERRORS", "BUS-OFFS"):
        table.add_column(name, justify="right", no_wrap=True)
    for index, bus in enumerate(buses):
        errors = Text(str(bus.errors), style="yellow" if bus.errors else "")
        bus_offs = Text(str(bus.bus_offs), style="bold red" if bus.bus_offs else "")
        table.add_row(
            Text(str(index)),
            Text(str(bus.frames_sent)),
            Text(str(bus.frames_received)),
            errors,
            bus_offs,
        )
    return table


def link_table(link: Mapping[str, object]) -> Group:
    """Link health measured by this client: rate, fw_age_ms, sequence gaps, applied_cmd."""
    title = Text("Link", style="bold")
    title.append(f"  (measured here over {link['measured_s']:.1f} s)")
    rows = Pairs()
    frames = link["frames"]
    rate, interval = link["rate_hz"], link["interval_ms"]
    if not frames:
        rows.add_row("telemetry", Text("no frames received", style="bold red"))
    else:
        text = f"{frames} frames"
        if isinstance(rate, float):
            text = f"{rate:.1f} frames/s, {text}"
        if isinstance(interval, Mapping):
            text += (
                f", interval {interval['min']:.1f}–{interval['max']:.1f} ms"
                f" (p50 {interval['p50']:.1f})"
            )
        rows.add_row("telemetry", Text(text))
    ages = link["fw_age_ms"]
    if isinstance(ages, Mapping):
        rows.add_row("fw_age_ms", Text(f"p50 {ages['p50']}, p95 {ages['p95']}, max {ages['max']}"))
    sequence = link["sequence"]
    if isinstance(sequence, Mapping):
        lost = sequence["lost"]
        text_seq = Text(f"{lost} lost", style="yellow" if lost else "")
        text_seq.append(f", {sequence['reordered']} reordered, {sequence['duplicates']} duplicates")
        if sequence["restarts"]:
            text_seq.append(f", {sequence['restarts']} restart(s)", style="yellow")
        rows.add_row("sequence", text_seq)
    applied = link["applied_cmd"]
    if isinstance(applied, Mapping):
        rows.add_row(
            "applied_cmd",
            Text(
                f"seq {applied['seq']}, processing {applied['proc_us']} µs, "
                f"age {applied['age_us']} µs"
            ),
        )
    else:
        rows.add_row("applied_cmd", Text("none (no command applied yet)"))
    return Group(title, *rows.lines())
