"""The diagnostics panel: ONNX timing, the CAN bus table, connection flags, the last EdgeError."""

from __future__ import annotations

from collections.abc import Hashable, Sequence

from rich.text import Text

from asimov_cli.tui.board import Board
from asimov_cli.tui.readings import DiagnosticsNote, ErrorNote
from asimov_cli.tui.widgets.panel import (
    LABEL_STYLE,
    MUTED_STYLE,
    BoardPanel,
    age,
    count,
    number,
    safe,
)
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import robot_io
from asimov_cli.wire import robot_io_pb2 as io

MAX_BUSES_SHOWN = 8
"""CAN buses listed at most; a robot reporting more gets a `… n more` line."""
_LABEL_WIDTH = 6
_BUS_HEADER = f"{'can':<{_LABEL_WIDTH}}{'bus':>3} {'sent':>7} {'recv':>7} {'err':>6} {'off':>6}"


def _ago(seconds: float) -> str:
    return age(seconds, tenths=False)


def _label(out: Text, name: str) -> None:
    out.append(f"\n{name:<{_LABEL_WIDTH}}", style=LABEL_STYLE)


def _buses(buses: Sequence[pb.CanBusHealth | io.CanMetrics], out: Text) -> None:
    """The CAN table: one row per bus (the first MAX_BUSES_SHOWN)."""
    if not buses:
        _label(out, "can")
        out.append("no buses reported", style="yellow")
        return
    out.append("\n" + _BUS_HEADER, style=LABEL_STYLE)
    for index, bus in enumerate(buses[:MAX_BUSES_SHOWN]):
        out.append(f"\n{'':<{_LABEL_WIDTH}}{index:>3} ")
        out.append(f"{count(bus.frames_sent):>7} {count(bus.frames_received):>7} ")
        out.append(f"{count(bus.errors):>6}", style="yellow" if bus.errors else "")
        out.append(" ")
        out.append(f"{count(bus.bus_offs):>6}", style="bold red" if bus.bus_offs else "")
    if len(buses) > MAX_BUSES_SHOWN:
        out.append(f"\n{'':<{_LABEL_WIDTH}}… {len(buses) - MAX_BUSES_SHOWN} more buses")


def _buses_state(buses: Sequence[pb.CanBusHealth | io.CanMetrics]) -> Hashable:
    """Which buses show errors or bus-offs (drawn in colour), not how many."""
    return tuple((bus.errors > 0, bus.bus_offs > 0) for bus in buses[:MAX_BUSES_SHOWN]), len(buses)


def _diagnostics_state(diag: pb.EdgeDiagnostics) -> Hashable:
    flags = (diag.provisioned, diag.cloud_connected, diag.ble_connected)
    return (
        *flags,
        diag.camera_active,
        diag.mic_active,
        diag.controller,
        _buses_state(diag.can_health),
    )


def _sdk_state(state: io.RobotState) -> Hashable:
    battery = robot_io.battery_of(state)
    protection = None if battery is None else battery.protection_flags
    return (state.protocol_version, protection, _buses_state(state.can_health))


class DiagnosticsPanel(BoardPanel):
    """ONNX avg/max/count, CAN sent/received/errors/bus-offs, edge flags, controller, last error."""

    PANEL_ID = "diagnostics"
    TITLE = "Diagnostics"
    TRACKS_LINK = False  # events come on their own channel
    REFRESH_S = 1.0

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        """A new error, a flag or controller that changed, a bus that went bad: at once."""
        note, error, latest = board.diagnostics, board.last_error, board.latest
        return (
            None if note is None else _diagnostics_state(note.diagnostics),
            None if error is None else (error.subsystem, error.code, error.message, error.at_mono),
            None if latest is None or latest.state is None else _sdk_state(latest.state),
        )

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        """The numbers of a new snapshot, and the ages: drawn once a REFRESH_S slot."""
        note, error = board.diagnostics, board.last_error
        latest = board.latest
        # The SDK protocol's diagnostics come in every RobotState: redrawn once a second.
        state = None if latest is None or latest.state is None else latest.state.sequence
        return (
            None if note is None else (note.sequence, _ago(now_mono - note.at_mono)),
            None if error is None else _ago(now_mono - error.at_mono),
            state,
        )

    def _build(self, board: Board, now_mono: float) -> Text:
        out = Text()
        note = board.diagnostics
        latest = board.latest
        if latest is not None and latest.state is not None:
            self._state(latest.state, out)
        elif note is None:
            out.append("waiting for diagnostics", style=MUTED_STYLE)
        else:
            self._diagnostics(note, now_mono, out)
        if board.last_error is not None:
            self._error(board.last_error, now_mono, out)
        return out

    @staticmethod
    def _diagnostics(note: DiagnosticsNote, now_mono: float, out: Text) -> None:
        diag = note.diagnostics
        out.append(f"{'onnx':<{_LABEL_WIDTH}}", style=LABEL_STYLE)
        out.append("avg ")
        out.append_text(number(diag.onnx_avg_ms, 8, 2, pad=False))
        out.append(" max ")
        out.append_text(number(diag.onnx_max_ms, 8, 2, pad=False))
        out.append(f" ms n {count(diag.onnx_count)}")
        out.append(f" {_ago(now_mono - note.at_mono)} ago", style=MUTED_STYLE)
        _buses(list(diag.can_health), out)
        _label(out, "flags")
        for index, (name, on, matters) in enumerate(
            (
                ("provisioned", diag.provisioned, True),
                ("cloud", diag.cloud_connected, True),
                ("BLE", diag.ble_connected, False),
                ("camera", diag.camera_active, False),
                ("mic", diag.mic_active, False),
            )
        ):
            if index:
                out.append(" ")
            if on:
                out.append(f"{name}✓", style="green")
            else:
                out.append(f"{name}✗", style="yellow" if matters else MUTED_STYLE)
        _label(out, "ctrl")
        if diag.controller:
            out.append_text(safe(diag.controller))
        else:
            out.append("none", style=MUTED_STYLE)

    @staticmethod
    def _state(state: io.RobotState, out: Text) -> None:
        """An SDK robot's diagnostics, from its latest RobotState (it sends no events)."""
        out.append(f"{'onnx':<{_LABEL_WIDTH}}", style=LABEL_STYLE)
        onnx = state.onnx_metrics
        out.append("avg ")
        out.append_text(number(onnx.avg_inference_ms, 8, 2, pad=False))
        out.append(" max ")
        out.append_text(number(onnx.max_inference_ms, 8, 2, pad=False))
        out.append(f" ms n {count(onnx.inference_count)}")
        timing = state.policy_timing
        _label(out, "loop")
        out.append(
            f"avg {count(timing.avg_cycle_us)} max {count(timing.max_cycle_us)} "
            f"jitter {timing.jitter_us} µs"
        )
        _buses(list(state.can_health), out)
        _label(out, "batt")
        battery = robot_io.battery_of(state)
        if battery is not None:
            out.append_text(number(battery.soc_percent, 5, 0, pad=False))
            out.append("% ")
            out.append_text(number(battery.voltage_v, 6, 1, pad=False))
            out.append(" V ")
            out.append_text(number(battery.current_a, 6, 1, pad=False))
            out.append(" A cell ")
            out.append_text(number(battery.max_cell_temp_c, 5, 0, pad=False))
            out.append(" °C")
            if battery.protection_flags:
                out.append(f" protect {battery.protection_flags:#x}", style="bold red")
        else:
            out.append("not reported", style=MUTED_STYLE)
        _label(out, "proto")
        style = "" if state.protocol_version == robot_io.PROTOCOL_VERSION else "bold red"
        out.append(f"sdk v{state.protocol_version}", style=style)
        out.append(f" epoch {state.firmware_epoch_id}", style=MUTED_STYLE)

    @staticmethod
    def _error(error: ErrorNote, now_mono: float, out: Text) -> None:
        _label(out, "error")
        out.append_text(safe(error.subsystem, "bold red"))
        out.append(" ")
        out.append_text(safe(error.code, "red"))
        if error.message:
            out.append(": ")
            out.append_text(safe(error.message))
        out.append(f"  {_ago(now_mono - error.at_mono)} ago", style=MUTED_STYLE)
