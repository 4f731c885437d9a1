"""The reading verbs on a robot sending 200 Hz state (the UDP lane's rate), and at 10 Hz.

The simulator is an SDK robot at telemetry_hz=200. Bounds are loose and
nothing is timed: line counts over a stretch of telemetry the simulator
stops by itself, sequence numbers as printed.
"""

from __future__ import annotations

import itertools
import re
import statistics

from cli_helpers import Run, ndjson

from asimov_cli.commands.tail_pace import THINNED_NOTE

SDK_200HZ = ("--sim", "--sim-set", "protocol=sdk", "--sim-set", "telemetry_hz=200")


def sequences(stdout: str) -> list[int]:
    """The `#N` each human line starts with."""
    found = [re.match(r"#(\d+) ", line) for line in stdout.splitlines()]
    assert all(found), stdout
    return [int(match.group(1)) for match in found if match]


def test_human_tail_prints_about_10_lines_a_second_and_says_so_once(run: Run) -> None:
    # 1.5 s of 200 Hz state (about 300 frames), then silence: the tail gives up.
    result = run(
        *SDK_200HZ, "--sim-set", "stop_telemetry_after_s=1.5",
        "tail", "telemetry", "--gap-timeout", "0.5",
    )  # fmt: skip
    assert result.exit_code == 1, result.stderr
    shown = sequences(result.stdout)
    assert 5 <= len(shown) <= 20, shown  # ~16 in 1.5 s at most, not 300
    assert shown == sorted(shown) and shown[0] == 1
    assert shown[-1] >= 250  # frames went on for all of it; the newest was printed each time
    assert result.stderr.count(THINNED_NOTE) == 1
    assert "dt 5ms" in result.stdout or "dt 4ms" in result.stdout  # the link's interval
    assert "lost" not in result.stdout  # frames left out are not frames lost


def test_every_n_prints_every_nth_frame(run: Run) -> None:
    result = run(*SDK_200HZ, "tail", "telemetry", "--every", "20", "--count", "8")
    assert result.exit_code == 0, result.stderr
    shown = sequences(result.stdout)
    assert len(shown) == 8  # --count counts printed lines
    steps = [b - a for a, b in itertools.pairwise(shown)]
    assert min(steps) >= 20 and statistics.median(steps) == 20, shown
    assert THINNED_NOTE not in result.stderr  # asked for: nothing to explain


def test_every_thins_json_too(run: Run) -> None:
    result = run(*SDK_200HZ, "tail", "telemetry", "--json", "--every", "50", "-n", "4")
    assert result.exit_code == 0, result.stderr
    shown = [frame["sequence"] for frame in ndjson(result.stdout)]
    assert (
        len(shown) == 4
        and statistics.median(
            [b - a for a, b in itertools.pairwise(shown)]  # type: ignore[operator]
        )
        == 50
    )
    assert result.stderr == ""


def test_json_prints_every_frame_at_200_hz(run: Run) -> None:
    result = run(*SDK_200HZ, "tail", "telemetry", "--json", "--count", "400")
    assert result.exit_code == 0, result.stderr
    shown = [frame["sequence"] for frame in ndjson(result.stdout)]
    assert shown == list(range(shown[0], shown[0] + 400))  # type: ignore[operator]
    assert result.stderr == ""


def test_at_10_hz_every_frame_is_a_line(run: Run) -> None:
    result = run("--sim", "--sim-set", "protocol=sdk", "tail", "telemetry", "--count", "6")
    assert result.exit_code == 0, result.stderr
    shown = sequences(result.stdout)
    assert shown == list(range(shown[0], shown[0] + 6))
    assert THINNED_NOTE not in result.stderr


def test_a_bad_every_is_one_line_and_exit_2(run: Run) -> None:
    result = run(*SDK_200HZ, "tail", "telemetry", "--every", "0")
    assert result.exit_code == 2 and result.stdout == ""
    (line,) = result.stderr.splitlines()
    assert line.startswith("asimov: error: Invalid value for '--every'")


def test_stats_measures_200_hz(run: Run) -> None:
    result = run(*SDK_200HZ, "stats", "--duration", "1.5", "--json")
    assert result.exit_code == 0, result.stderr
    (summary,) = ndjson(result.stdout)
    assert summary["protocol"] == "sdk"
    assert summary["rate_hz"] > 100  # type: ignore[operator]
    assert summary["frames"] > 150  # type: ignore[operator]
    assert summary["health"] == []  # 5 ms gaps are never stale
