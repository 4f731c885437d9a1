"""The joints panel: all 25 joints by limb, with a temperature sparkline each."""

from __future__ import annotations

from collections.abc import Hashable

from rich.text import Text
from textual.widget import Widget

from asimov_cli.model.joints import JOINT_COUNT, JOINT_NAMES, LIMBS
from asimov_cli.tui.board import Board
from asimov_cli.tui.thresholds import TempLevel
from asimov_cli.tui.widgets.panel import (
    INVALID_STYLE,
    LABEL_STYLE,
    MUTED_STYLE,
    BoardPanel,
    Lines,
    fit,
    invalid_text,
)
from asimov_cli.tui.widgets.sparkline import sparkline

TEMP_STYLE: dict[TempLevel, str] = {
    TempLevel.OK: "",
    TempLevel.WARM: "yellow",
    TempLevel.HOT: "bold dark_orange",
    TempLevel.TRIP: "bold white on red",
    TempLevel.INVALID: INVALID_STYLE,
}
"""How a temperature is drawn at each level: colour only from the warning level up."""

SPARK_STYLE: dict[TempLevel, str] = {
    TempLevel.OK: MUTED_STYLE,
    TempLevel.WARM: "yellow",
    TempLevel.HOT: "dark_orange",
    TempLevel.TRIP: "bold red",
    TempLevel.INVALID: "magenta",
}

SPARK_WIDTH = 12
SPARK_LOW_C = 20.0
"""The bottom of every sparkline (about room temperature); the top is the trip + 10 °C."""
NAME_WIDTH = max(len(name) for name in JOINT_NAMES)
MISSING = "—"
FULL_LINES = 1 + len(LIMBS) + JOINT_COUNT
"""Lines of the full layout: the column header, a heading per limb, a row per joint."""
LIMB_STYLE = "bold underline"
LIMB_END_STYLE = "underline"

# (array attribute, header, width, decimals)
_COLUMNS: tuple[tuple[str, str, int, int], ...] = (
    ("pos", "pos", 6, 3),
    ("vel", "vel", 6, 2),
    ("current", "amp", 5, 1),
)
_ARRAYS = ("joint_pos", "joint_vel", "joint_current", "joint_temp")


class JointsPanel(BoardPanel):
    """Position (rad), velocity (rad/s), current (A) and temperature (°C) of every joint."""

    PANEL_ID = "joints"
    TITLE = "Joints"
    REFRESH_S = 0.5  # a temperature crossing a threshold is urgent: not held back

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__(id=id, classes=classes)
        self._sparks_for = -1
        self._sparks: list[str] = [" " * SPARK_WIDTH] * JOINT_COUNT
        self._compact_now: bool | None = None

    def _urgent_key(self, board: Board, now_mono: float) -> Hashable:
        joints = board.joints
        levels = (
            None
            if joints.temp is None
            else tuple(board.thresholds.level(temp) for temp in joints.temp)
        )
        missing = (joints.pos is None, joints.vel is None, joints.current is None)
        return (board.latest is None, levels, missing, self._compact())

    def _view_key(self, board: Board, now_mono: float) -> Hashable:
        return (board.frames, board.temp_history.samples)

    def on_resize(self) -> None:
        self._compact_now = None  # the container may have changed too

    def _compact(self) -> bool:
        """True when the panel is too short for the limb heading rows (e.g. 30 rows)."""
        if self._compact_now is None:
            # The room the container gives, not the panel's own height: with
            # `height: auto` that would follow whichever layout was drawn last.
            parent = self.parent
            if not isinstance(parent, Widget):
                return False
            room = parent.content_size.height - self.styles.gutter.height
            self._compact_now = 0 < room < FULL_LINES
        return self._compact_now

    def _build(self, board: Board, now_mono: float) -> Text:
        return self._table(board).text()

    def _build_lines(self, board: Board, now_mono: float) -> tuple[Text, list[Text] | None]:
        table = self._table(board)  # its lines come from the builder: no Text.split
        return table.text(), table.lines()

    def _table(self, board: Board) -> Lines:
        sparks = self._sparklines(board)
        compact = self._compact()
        out = Lines(no_wrap=True, overflow="crop")
        header = f"{'joint':<{NAME_WIDTH}} {'pos':>6} {'vel':>6} {'amp':>5} {'°C':>5}  history"
        out.add(header, LABEL_STYLE)
        for limb, indices in LIMBS:
            if not compact:
                out.add("\n")
                out.add(limb, LIMB_STYLE)
            for index in indices:
                # Compact: the last joint of a limb is underlined instead of a heading row.
                out.add("\n")
                last = compact and index == indices[-1]
                out.add(f"{JOINT_NAMES[index]:<{NAME_WIDTH}}", LIMB_END_STYLE if last else "")
                self._row(board, index, sparks[index], out)
        self._note_bad_arrays(board, out)
        return out

    @staticmethod
    def _row(board: Board, index: int, spark: str, out: Lines) -> None:
        joints = board.joints
        for attribute, _header, width, decimals in _COLUMNS:
            values = getattr(joints, attribute)
            if values is None:
                out.add(" ")
                out.add(MISSING.rjust(width), MUTED_STYLE)
                continue
            shown = fit(values[index], width, decimals)
            if shown is None:
                out.add(" ")
                out.add_text(invalid_text(values[index], width))
            else:
                out.add(" " + shown)
        out.add(" ")
        level = TempLevel.OK
        if joints.temp is None:
            out.add(MISSING.rjust(5), MUTED_STYLE)
        else:
            temp = joints.temp[index]
            level = board.thresholds.level(temp)
            if level is TempLevel.INVALID:
                out.add_text(invalid_text(temp, 5))
            else:
                out.add(f"{temp:5.1f}", TEMP_STYLE[level])
        out.add("  ")
        out.add(spark, SPARK_STYLE[level])

    def _sparklines(self, board: Board) -> list[str]:
        history = board.temp_history
        if history.samples != self._sparks_for:
            self._sparks_for = history.samples
            high = board.thresholds.trip_c + 10.0
            self._sparks = [
                sparkline(ring, history.samples, history.capacity, SPARK_WIDTH, SPARK_LOW_C, high)
                for ring in history.rings
            ]
        return self._sparks

    @staticmethod
    def _note_bad_arrays(board: Board, out: Lines) -> None:
        if board.latest is None:
            out.add("\n")
            out.add("waiting for telemetry", MUTED_STYLE)
            return
        message = board.latest.message
        for field in _ARRAYS:
            got = len(getattr(message, field))
            if got != JOINT_COUNT:
                out.add("\n")
                out.add(f"{field}: {got} values, expected {JOINT_COUNT}: not shown", INVALID_STYLE)
