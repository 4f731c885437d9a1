"""`asimov stats` against the simulator: its knobs read back, the views, the exit codes."""

from __future__ import annotations

import json
import os
import pty
import re
import select
import signal
import subprocess
import sys
import time

import pytest
from cli_helpers import FAST, Run, ndjson, spawn

from asimov_cli.sim import SimRobot

KEYS = {
    "source",
    "window_s",
    "frames",
    "span_s",
    "rate_hz",
    "loss",
    "interval_ms",
    "sequence",
    "bytes",
    "bytes_per_s",
    "fw_age_ms",
    "applied_cmd",
    "health",
    "health_dropped",
    "undecodable",
    "protocol",
}


def stats_json(run: Run, *args: str) -> dict[str, object]:
    result = run(*args, "--json")
    assert result.exit_code == 0, result.stderr
    (summary,) = ndjson(result.stdout)
    assert set(summary) == KEYS
    return summary


@pytest.mark.parametrize(("hz", "seconds"), [(10, "3"), (50, "2")])
def test_the_telemetry_rate_is_read_within_5_percent(
    run: Run, sim_robots: list[SimRobot], hz: int, seconds: str
) -> None:
    summary = stats_json(run, "--sim", "--sim-set", f"telemetry_hz={hz}", "stats", "-d", seconds)
    rate = summary["rate_hz"]
    assert isinstance(rate, float) and abs(rate - hz) <= 0.05 * hz
    interval = summary["interval_ms"]
    assert isinstance(interval, dict)
    assert abs(interval["mean"] - 1000 / hz) <= 0.05 * 1000 / hz
    assert interval["min"] <= interval["p50"] <= interval["p99"] <= interval["max"]
    assert interval["jitter"] >= 0
    assert summary["source"] == "live" and summary["loss"] == 0.0
    assert summary["window_s"] >= float(seconds)
    frames = summary["frames"]
    assert isinstance(frames, int)
    assert summary["bytes"] > 0 and summary["bytes_per_s"] > 0  # type: ignore[operator]
    assert set(summary["fw_age_ms"]) == {"p50", "p90", "p99", "max"}  # type: ignore[arg-type]
    assert summary["applied_cmd"] is None  # nothing was commanded
    assert summary["health"] == [] and summary["undecodable"] == 0
    assert [robot.commands for robot in sim_robots] == [[]]  # stats only listens


def test_the_drop_fraction_is_read_as_the_loss(run: Run) -> None:
    # 50 Hz for 6.5 s: over 300 frames expected, 20 % of them dropped by the seeded simulator.
    knobs = ("--sim-set", "drop_fraction=0.2", "--sim-set", "seed=7")
    summary = stats_json(run, *FAST, *knobs, "stats", "--duration", "6.5")
    sequence = summary["sequence"]
    assert isinstance(sequence, dict)
    assert sequence["expected"] >= 300
    assert sequence["lost"] + summary["frames"] == sequence["expected"]  # type: ignore[operator]
    assert sequence["reordered"] == sequence["duplicates"] == sequence["restarts"] == 0
    loss = summary["loss"]
    assert isinstance(loss, float) and abs(loss - 0.2) <= 0.08


def test_undecodable_frames_are_counted(run: Run) -> None:
    summary = stats_json(run, *FAST, "--sim-set", "corrupt_fraction=0.3", "stats", "-d", "1")
    undecodable = summary["undecodable"]
    assert isinstance(undecodable, int) and undecodable > 0
    # An undecodable frame still used its sequence number: the gap shows as lost.
    assert summary["sequence"]["lost"] > 0  # type: ignore[index]


def test_a_silent_robot_shows_stale_then_lost(run: Run) -> None:
    summary = stats_json(run, *FAST, "--sim-set", "stop_telemetry_after_s=0.5", "stats", "-d", "3")
    health = summary["health"]
    assert isinstance(health, list)
    assert [item["state"] for item in health] == ["stale", "lost"]
    stale, lost = (item["at_s"] for item in health)
    assert lost - stale == pytest.approx(1.5)


def test_the_human_view_is_one_block(run: Run) -> None:
    result = run(*FAST, "stats", "-d", "1")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert re.fullmatch(
        r"Telemetry link  \(live, cloud protocol, 1\.\d s window, \d+ frames\)", lines[0]
    )
    labels = [line.split("  ")[0].strip() for line in lines[1:]]
    assert labels == [
        "rate",
        "interval",
        "loss",
        "bandwidth",
        "fw_age_ms",
        "applied_cmd",
        "health",
        "undecodable",
    ]
    assert re.fullmatch(r"rate {9}\d+\.\d\d Hz", lines[1])
    rate = float(lines[1].split()[1])
    assert abs(rate - 50) <= 2.5
    assert re.fullmatch(
        r"interval {5}\d+\.\d ms mean, \d+\.\d–\d+\.\d \(p50 \d+\.\d, p99 \d+\.\d\), "
        r"jitter \d+\.\d\d ms",
        lines[2],
    )
    assert re.fullmatch(
        r"loss {9}0\.0 %  \(0 lost of \d+ expected; 0 reordered, 0 duplicates; seq 1–\d+\)",
        lines[3],
    )
    assert re.fullmatch(
        r"bandwidth {4}\d+\.\d kB/s  \(\d+\.\d kB in all, mean \d+ B/frame\)", lines[4]
    )
    assert lines[7] == "health       fresh throughout"
    assert result.stderr == ""


@pytest.mark.parametrize("bad", ["0", "0.01", "-1", "nan", "abc"])
def test_a_bad_duration_is_exit_2_on_one_line(run: Run, bad: str) -> None:
    result = run("--sim", "stats", "--duration", bad)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert result.stderr.startswith("asimov: error: Invalid value for '--duration'")
    assert result.stderr.count("\n") == 1


def test_no_telemetry_is_exit_3(run: Run) -> None:
    result = run("--sim", "--sim-set", "stop_telemetry_after_s=0", "stats", "--timeout", "0.3")
    assert result.exit_code == 3
    assert result.stdout == ""
    assert result.stderr == "asimov: error: no telemetry within 0.3 s\n"


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_prints_the_summary_so_far(signum: signal.Signals, code: int) -> None:
    with spawn(["--sim", "stats", "--duration", "60", "--json"]) as child:
        try:
            time.sleep(3.0)  # the child starts and measures a little
            child.send_signal(signum)
            out, err = child.communicate(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
    assert child.returncode == code, err
    (summary,) = ndjson(out.decode())
    assert set(summary) == KEYS and summary["source"] == "live"
    assert summary["window_s"] < 60  # type: ignore[operator]


def test_on_a_terminal_the_block_is_redrawn_during_the_window() -> None:
    primary, secondary = pty.openpty()
    env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "FORCE_COLOR")}
    child = subprocess.Popen(
        [sys.executable, "-m", "asimov_cli", "--sim", "stats", "--duration", "2.5"],
        stdin=subprocess.DEVNULL,
        stdout=secondary,
        stderr=subprocess.DEVNULL,
        env={**env, "COLUMNS": "120", "LINES": "40", "TERM": "xterm"},
    )
    os.close(secondary)
    shown = b""
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            ready, _, _ = select.select([primary], [], [], 0.5)
            if ready:
                try:
                    chunk = os.read(primary, 65536)
                except OSError:  # the child closed the terminal
                    break
                if not chunk:
                    break
                shown += chunk
            elif child.poll() is not None:
                break
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
        os.close(primary)
    assert child.returncode == 0
    text = shown.decode(errors="replace")
    # Drawn at least at 1 s and 2 s and at the end, each redraw moving the cursor back up.
    assert text.count("Telemetry link") >= 3
    assert "\x1b[1A" in text
    last = text[text.rindex("Telemetry link") :]
    assert re.search(r"\(live, cloud protocol, 2\.\d s window, \d+ frames\)", last)
    assert json.dumps(last)  # printable
