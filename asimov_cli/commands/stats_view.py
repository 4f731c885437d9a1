"""The views of `asimov stats`: one JSON object, or a compact block for people.

The block is `ros2 topic hz`, `bw` and `delay` in one view: the rate and the
arrival interval, loss and reordering, bandwidth, fw_age_ms, the robot's
applied_cmd timing and the link's health transitions. On a terminal it is
redrawn during the window (Rich `Live`); otherwise it is printed once at the
end. Rich `Text` only (never markup), and the one string from outside (an
interruption's reason) goes through `escape_control`. `summary` is a
`LinkWindow.summary()` dict.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import TracebackType

from rich.console import Group
from rich.live import Live
from rich.text import Text

from asimov_cli.commands.output import stdout_console, write_line
from asimov_cli.model.text import escape_control

MAX_HEALTH_SHOWN = 6
"""Health transitions shown in the block (the latest; the JSON has them all)."""

_STATE_STYLE = {"stale": "yellow", "lost": "bold red", "interrupted": "bold red", "fresh": "green"}


class StatsView:
    """Where a summary goes: JSON on stdout, or the block (live on a terminal)."""

    def __init__(self, as_json: bool) -> None:
        self.as_json = as_json
        self._console = stdout_console()
        self.refreshes = not as_json and self._console.is_terminal
        if self.refreshes:
            self._console.soft_wrap = False  # Live crops long lines; let them wrap instead
        self._live: Live | None = None

    def __enter__(self) -> StatsView:
        if self.refreshes:
            self._live = Live(
                Text("stats: waiting for telemetry…"), console=self._console, auto_refresh=False
            )
            self._live.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._live is not None:
            self._live.stop()
            self._live = None

    def update(self, summary: Mapping[str, object]) -> None:
        """Redraw the block with the summary so far (terminals only)."""
        if self._live is not None:
            self._live.update(stats_block(summary), refresh=True)

    def final(self, summary: Mapping[str, object]) -> None:
        """Show the window's summary: the JSON line, or the block."""
        if self.as_json:
            from asimov_cli.wire.jsonify import dumps_line

            write_line(dumps_line(dict(summary)))
        elif self._live is not None:
            self._live.update(stats_block(summary), refresh=True)
        else:
            self._console.print(stats_block(summary))
            self._console.file.flush()


def stats_block(summary: Mapping[str, object]) -> Group:
    """The summary as aligned label/value lines under a title."""
    title = Text("Telemetry link", style="bold")
    protocol = f"{summary['protocol']} protocol, " if "protocol" in summary else ""
    title.append(
        f"  ({summary['source']}, {protocol}{_float(summary['window_s']):.1f} s window, "
        f"{summary['frames']} frames)"
    )
    rows: list[tuple[str, Text]] = [
        ("rate", _rate(summary.get("rate_hz"))),
        ("interval", _interval(summary.get("interval_ms"))),
        ("loss", _loss(summary)),
        ("bandwidth", _bandwidth(summary)),
        ("fw_age_ms", _fw_age(summary.get("fw_age_ms"))),
        ("applied_cmd", _applied(summary.get("applied_cmd"))),
        ("health", _health(summary.get("health"), summary.get("health_dropped"))),
        ("undecodable", _undecodable(summary.get("undecodable"))),
    ]
    width = max(len(label) for label, _ in rows)
    lines = [Text.assemble((f"{label:<{width}}", "bold"), "  ", value) for label, value in rows]
    return Group(title, *lines)


def _float(value: object) -> float:
    return float(value) if isinstance(value, int | float) else 0.0


def _mapping(value: object) -> Mapping[str, object] | None:
    return value if isinstance(value, Mapping) else None


def _rate(rate: object) -> Text:
    if not isinstance(rate, int | float):
        return Text("not measured (fewer than two frames)", style="yellow")
    return Text(f"{rate:.2f} Hz")


def _interval(interval: object) -> Text:
    found = _mapping(interval)
    if found is None:
        return Text("not measured")
    return Text(
        f"{_ms(found['mean'])} ms mean, {_ms(found['min'])}–{_ms(found['max'])} "
        f"(p50 {_ms(found['p50'])}, p99 {_ms(found['p99'])}), jitter {_ms(found['jitter'], 2)} ms"
    )


def _ms(value: object, digits: int = 1) -> str:
    return f"{_float(value):.{digits}f}"


def _loss(summary: Mapping[str, object]) -> Text:
    sequence = _mapping(summary.get("sequence")) or {}
    lost = sequence.get("lost", 0)
    text = Text(f"{_float(summary.get('loss')) * 100:.1f} %", style="yellow" if lost else "")
    text.append(
        f"  ({lost} lost of {sequence.get('expected', 0)} expected; "
        f"{sequence.get('reordered', 0)} reordered, {sequence.get('duplicates', 0)} duplicates"
    )
    restarts = sequence.get("restarts", 0)
    if restarts:
        text.append(f", {restarts} restart(s)", style="yellow")
    if sequence.get("first") is not None:
        text.append(f"; seq {sequence['first']}–{sequence['last']}")
    return text.append(")")


def _bandwidth(summary: Mapping[str, object]) -> Text:
    total = int(_float(summary.get("bytes")))
    frames = int(_float(summary.get("frames")))
    per_s = summary.get("bytes_per_s")
    text = Text(f"{_bytes(per_s)}/s" if isinstance(per_s, int | float) else "not measured")
    text.append(f"  ({_bytes(total)} in all")
    if frames:
        text.append(f", mean {total / frames:.0f} B/frame")
    return text.append(")")


def _bytes(count: float) -> str:
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= size:
            return f"{count / size:.1f} {unit}"
    return f"{count:.0f} B"


def _fw_age(ages: object) -> Text:
    found = _mapping(ages)
    if found is None:
        return Text("not measured")
    return Text(f"p50 {found['p50']}, p90 {found['p90']}, p99 {found['p99']}, max {found['max']}")


def _applied(applied: object) -> Text:
    found = _mapping(applied)
    if found is None:
        return Text("none (no frame reported an applied command)")
    text = Text(
        f"{found['commands']} command(s) in {found['frames']} frames, last seq {found['last_seq']}"
    )
    proc, age = _mapping(found.get("proc_us")), _mapping(found.get("age_us"))
    if proc is not None and age is not None:
        text.append(
            f"; processing p50 {proc['p50']} µs, max {proc['max']} µs; "
            f"age when first reported p50 {_float(age['p50']) / 1000:.1f} ms, "
            f"p99 {_float(age['p99']) / 1000:.1f} ms"
        )
    return text


def _health(health: object, dropped: object) -> Text:
    items = health if isinstance(health, list) else []
    transitions = [item for item in items if isinstance(item, Mapping)]
    if not transitions:
        return Text("fresh throughout", style="green")
    text = Text()
    earlier = len(transitions) - MAX_HEALTH_SHOWN + int(_float(dropped))
    if earlier > 0:
        text.append(f"({earlier} earlier) ")
    for index, item in enumerate(transitions[-MAX_HEALTH_SHOWN:]):
        if index:
            text.append(", ")
        state = str(item.get("state"))
        text.append(f"+{_float(item.get('at_s')):.2f} s ")
        text.append(state, style=_STATE_STYLE.get(state, ""))
        if item.get("gap_s") is not None:
            text.append(f" after {_float(item['gap_s']):.2f} s")
        reason = item.get("reason")
        if reason:
            text.append(f" ({escape_control(str(reason))})")
    return text


def _undecodable(count: object) -> Text:
    if not count:
        return Text("none")
    return Text(f"{count} payload(s) could not be decoded", style="yellow")
