"""Benchmark: what each part of `asimov --help` costs, and what each verb would add to it.

bench/startup.py times the whole start-up; this splits it. Every figure is the
best of N fresh interpreters (this one, normally the venv's), in milliseconds of
CPU time (`time.process_time()`, steadier than wall time on a shared machine),
with the wall time beside it.

Phases of `asimov --help`, in the order the process meets them:

    typer       import typer
    rich_utils  import typer.rich_utils (Typer's help renderer: rich.markdown, rich.traceback)
    app         import asimov_cli.commands.app (the root options, the verbs' table)
    build       typer.main.get_command(app): the root group (no verb is built)
    render      the help itself, and each of its panels

Then, for each verb of asimov_cli.commands.verbs: importing its module and
building its command (what the root help paid for it before verbs loaded
lazily, and what `asimov VERB ...` pays now), each in a fresh interpreter with
the app already imported, so helpers two verbs share count in both. `all`
builds every verb in one interpreter: what an eager root help would add.

Whether asimov_cli's bytecode is cached follows the environment: with
PYTHONDONTWRITEBYTECODE=1 (as the sandbox runs) and no __pycache__, every
asimov_cli module is compiled from source each run.

Run: python bench/help_cost.py [--runs N]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

Figures = dict[str, tuple[float, float]]  # name -> (cpu s, wall s)


@contextlib.contextmanager
def _timed(figures: Figures, name: str) -> Iterator[None]:
    cpu, wall = time.process_time(), time.perf_counter()
    yield
    figures[name] = (time.process_time() - cpu, time.perf_counter() - wall)


def probe_help() -> Figures:
    """One `asimov --help`, phase by phase and panel by panel (run in a fresh interpreter)."""
    figures: Figures = {}
    with _timed(figures, "typer"):
        import typer
    with _timed(figures, "rich_utils"):
        import typer.rich_utils as rich_utils
    with _timed(figures, "app"):
        from asimov_cli.commands.app import app
    with _timed(figures, "build"):
        command = typer.main.get_command(app)
    panel_count: dict[str, int] = {}

    def timed_panel(render: Callable[..., None]) -> Callable[..., None]:
        def wrapper(**kwargs: Any) -> None:
            name = str(kwargs["name"])
            panel_count[name] = panel_count.get(name, 0) + 1
            with _timed(figures, f"panel {name}" + ("" if panel_count[name] == 1 else " (2)")):
                render(**kwargs)

        return wrapper

    rich_utils._print_options_panel = timed_panel(rich_utils._print_options_panel)
    rich_utils._print_commands_panel = timed_panel(rich_utils._print_commands_panel)
    out = io.StringIO()
    with (
        _timed(figures, "render"),
        contextlib.redirect_stdout(out),
        contextlib.suppress(SystemExit),
    ):
        command.main(["--help"], prog_name="asimov", standalone_mode=True)
    if "Usage: asimov" not in out.getvalue():
        sys.exit(f"--help printed {out.getvalue()[:200]!r}")
    return {name: value for name, value in figures.items() if name in _SHOWN or "panel" in name}


_SHOWN = ("typer", "rich_utils", "app", "build", "render")


def probe_verbs(names: list[str]) -> Figures:
    """Building each verb named (after the app is imported), in this interpreter, in order."""
    from asimov_cli.commands.app import app  # noqa: F401  (the root's own imports are not counted)
    from asimov_cli.commands.lazy_verbs import build_verb
    from asimov_cli.commands.verbs import VERBS

    figures: Figures = {}
    verbs = {verb.name: verb for verb in VERBS}
    with _timed(figures, "all" if len(names) > 1 else names[0]):
        for name in names:
            build_verb(verbs[name], rich_markup_mode="rich", suggest_commands=True)
    return figures


def run_probe(args: list[str]) -> Figures:
    """The figures of one probe, run as a fresh interpreter."""
    done = subprocess.run(
        [sys.executable, __file__, "--probe", *args],
        env={**os.environ, "NO_COLOR": "1", "COLUMNS": "100"},
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        sys.exit(f"probe {args}: exit {done.returncode}: {done.stderr[-500:]}")
    raw: dict[str, list[float]] = json.loads(done.stdout.splitlines()[-1])
    return {name: (value[0], value[1]) for name, value in raw.items()}


def best(args: list[str], runs: int) -> Figures:
    """Each figure's lowest CPU time (with its run's wall time) over `runs` fresh probes."""
    result: Figures = {}
    for _ in range(runs):
        for name, value in run_probe(args).items():
            if name not in result or value[0] < result[name][0]:
                result[name] = value
    return result


def show(figures: Figures) -> None:
    for name, (cpu, wall) in figures.items():
        print(f"{name:>32}: cpu {cpu * 1000:6.1f} ms  wall {wall * 1000:6.1f} ms")


def main() -> None:
    """Print the help's phases and panels, then each verb's cost, then the summary line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="fresh interpreters per probe")
    parser.add_argument("--probe", nargs="*", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.probe is not None:
        figures = probe_verbs(args.probe) if args.probe else probe_help()
        print(json.dumps(figures))
        return
    from asimov_cli.commands.verbs import VERBS

    bytecode = "off" if sys.dont_write_bytecode else "on"
    print(f"python {sys.version.split()[0]}, best of {args.runs}, bytecode writing {bytecode}")
    print("asimov --help:")
    help_figures = best([], args.runs)
    show(help_figures)
    print("each verb, imported and built:")
    verb_figures: Figures = {}
    for verb in VERBS:
        verb_figures.update(best([verb.name], args.runs))
    verb_figures.update(best([verb.name for verb in VERBS], args.runs))
    show(verb_figures)
    each = [verb_figures[verb.name][0] for verb in VERBS]
    print(
        f"help_cpu_ms={sum(v[0] for k, v in help_figures.items() if k in _SHOWN) * 1000:.1f} "
        f"verb_cpu_ms_median={sorted(each)[len(each) // 2] * 1000:.1f} "
        f"all_verbs_cpu_ms={verb_figures['all'][0] * 1000:.1f}"
    )


if __name__ == "__main__":
    main()
