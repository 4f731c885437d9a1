"""Benchmark: start-up wall time of `asimov`, against a bare `python -c "import typer"`.

Each case runs as a fresh process of the same interpreter (this one, normally the
venv's) and the venv's `asimov` console script, N times; the best (lowest) wall
time counts, as the least disturbed by the rest of the machine. Every case's
output is checked before it is timed. The cases:

    typer     python -c "import typer"            (the reference)
    version   asimov --version
    complete  one bash TAB completion of `asimov ta`, as completions/asimov.bash asks it
    help      asimov --help

The last line printed is

    version_ratio=<version/typer> complete_ratio=<complete/typer> help_ratio=<help/typer>

Targets (issue 6): version and complete within 1.5, help within 3.

Run: python bench/startup.py [--runs N] [--asimov PATH]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Case:
    """One command line to time, and what its stdout must start with."""

    name: str
    argv: Sequence[str]
    env: Mapping[str, str]
    expect: str


def cases(python: str, asimov: str) -> list[Case]:
    """The reference and the three `asimov` start-ups, in the order they are reported."""
    base = {**os.environ, "NO_COLOR": "1", "COLUMNS": "100"}
    complete = {
        **base,
        "_ASIMOV_COMPLETE": "complete_bash",
        "COMP_WORDS": "asimov ta",
        "COMP_CWORD": "1",
    }
    return [
        Case("typer", [python, "-c", "import typer"], base, ""),
        Case("version", [asimov, "--version"], base, "asimov "),
        Case("complete", [asimov], complete, "tail\n"),
        Case("help", [asimov, "--help"], base, ""),
    ]


def run_once(case: Case) -> float:
    """Wall time of one run in seconds; exits if the command fails or prints the wrong thing."""
    start = time.perf_counter()
    done = subprocess.run(case.argv, env=case.env, capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - start
    if done.returncode != 0 or not done.stdout.startswith(case.expect):
        sys.exit(
            f"{case.name}: exit {done.returncode}, stdout {done.stdout[:200]!r}, "
            f"stderr {done.stderr[-500:]!r}"
        )
    return elapsed


def best_of(case: Case, runs: int) -> float:
    """The lowest wall time of `runs` runs, after one unmeasured run that warms the caches."""
    run_once(case)
    return min(run_once(case) for _ in range(runs))


def main() -> None:
    """Time every case, print each with its ratio to the reference, then the summary line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="runs per case (best counts)")
    parser.add_argument(
        "--asimov",
        default=str(Path(sys.executable).with_name("asimov")),
        help="the console script (default: next to this interpreter)",
    )
    args = parser.parse_args()
    times: dict[str, float] = {}
    for case in cases(sys.executable, args.asimov):
        times[case.name] = best_of(case, args.runs)
    reference = times["typer"]
    print(f"python {sys.version.split()[0]}, best of {args.runs} runs")
    for name, seconds in times.items():
        print(f"{name:>9}: {seconds * 1000:7.1f} ms  {seconds / reference:5.2f}x")
    ratios = (f"{name}_ratio={times[name] / reference:.2f}" for name in times if name != "typer")
    print(" ".join(ratios))


if __name__ == "__main__":
    main()
