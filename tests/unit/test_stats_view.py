"""The `asimov stats` block: what a person reads, and robot text kept inert."""

from __future__ import annotations

import io

from rich.console import Console

from asimov_cli.commands.stats_view import MAX_HEALTH_SHOWN, stats_block
from asimov_cli.model.state import TelemetryFrame
from asimov_cli.stats.link_window import LinkWindow
from asimov_cli.wire import edge_cloud_pb2 as pb

WALL_US = 1_700_000_000_000_000


def render(summary: dict[str, object]) -> list[str]:
    out = io.StringIO()
    Console(file=out, width=300, no_color=True, highlight=False).print(stats_block(summary))
    return out.getvalue().splitlines()


def frame(sequence: int, at_s: float, **fields: object) -> TelemetryFrame:
    message = pb.EdgeTelemetry(sequence=sequence, fw_age_ms=2, **fields)  # type: ignore[arg-type]
    return TelemetryFrame(message, WALL_US + round(at_s * 1e6), at_s, 500)


def test_an_empty_window_reads_as_not_measured() -> None:
    lines = render(LinkWindow().summary(WALL_US))
    assert lines == [
        "Telemetry link  (live, 0.0 s window, 0 frames)",
        "rate         not measured (fewer than two frames)",
        "interval     not measured",
        "loss         0.0 %  (0 lost of 0 expected; 0 reordered, 0 duplicates)",
        "bandwidth    not measured  (0 B in all)",
        "fw_age_ms    not measured",
        "applied_cmd  none (no frame reported an applied command)",
        "health       fresh throughout",
        "undecodable  none",
    ]


def test_a_measured_window() -> None:
    applied = pb.AppliedCommandTiming(seq=9, recv_us=1, proc_us=250, age_us=40_000)
    window = LinkWindow()
    for index, sequence in enumerate([1, 2, 4, 5]):
        window.add(frame(sequence, index * 0.1, applied_cmd=applied))
    window.add(frame(6, 1.0))  # after a 0.7 s gap
    lines = render(window.summary(source="recording", undecodable=2))
    assert lines == [
        "Telemetry link  (recording, 1.0 s window, 5 frames)",
        "rate         4.00 Hz",
        "interval     250.0 ms mean, 100.0–700.0 (p50 100.0, p99 700.0), jitter 259.81 ms",
        "loss         16.7 %  (1 lost of 6 expected; 0 reordered, 0 duplicates; seq 1–6)",
        "bandwidth    2.0 kB/s  (2.5 kB in all, mean 500 B/frame)",
        "fw_age_ms    p50 2, p90 2, p99 2, max 2",
        "applied_cmd  1 command(s) in 4 frames, last seq 9; processing p50 250 µs, max 250 µs; "
        "age when first reported p50 40.0 ms, p99 40.0 ms",
        "health       +0.80 s stale, +1.00 s fresh after 0.70 s",
        "undecodable  2 payload(s) could not be decoded",
    ]


def test_an_interruption_reason_is_escaped_and_only_the_latest_transitions_show() -> None:
    window = LinkWindow()
    window.add(frame(1, 0.0))
    for index in range(MAX_HEALTH_SHOWN):
        window.add(frame(index + 2, 1.0 + index))  # a 1 s gap each: stale, then fresh
    window.note_interruption("reconnecting\x1b]52;c;aGk=\x07\u009b", WALL_US + 6_500_000)
    (health,) = [line for line in render(window.summary()) if line.startswith("health")]
    earlier = 2 * MAX_HEALTH_SHOWN + 1 - MAX_HEALTH_SHOWN
    assert health.startswith(f"health       ({earlier} earlier) +")
    assert health.endswith(r"+6.50 s interrupted (reconnecting\x1b]52;c;aGk=\x07\x9b)")
    assert "\x1b" not in health and "\x07" not in health
