"""docs/reference/: the committed pages are what scripts/gen-docs makes, and say what --help says.

The pages are generated from the real app (asimov_cli.commands.docs_export), so a
changed option or help text shows up as a stale page here, as a stale completion
tree shows up in test_completions.py.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path
from typing import Annotated

import typer
from typer.testing import CliRunner

from asimov_cli.commands import docs_export
from asimov_cli.commands.app import app

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "docs" / "reference"


def test_committed_reference_matches_the_generator(tmp_path: Path) -> None:
    # A narrow terminal and another string hashing: neither may change a page.
    env = {**os.environ, "PYTHON": sys.executable, "COLUMNS": "37", "PYTHONHASHSEED": "7"}
    subprocess.run(
        [str(ROOT / "scripts" / "gen-docs"), str(tmp_path)], env=env, check=True, timeout=120
    )
    generated = {path.name: path.read_text() for path in sorted(tmp_path.glob("*.md"))}
    committed = {path.name: path.read_text() for path in sorted(REFERENCE.glob("*.md"))}
    assert sorted(committed) == sorted(generated), (
        "docs/reference/ has other pages than the commands: run scripts/gen-docs"
    )
    for name, text in generated.items():
        assert version("typer") not in text and version("rich") not in text, name
        assert committed[name] == text, (
            f"docs/reference/{name} is stale (a command, an option or a help text changed): "
            "run scripts/gen-docs"
        )


def _help_rows(words: list[str]) -> dict[str, list[str]]:
    """The first column of each row of `asimov WORDS --help`, by panel title."""
    shown = CliRunner().invoke(app, [*words, "--help"], env={"COLUMNS": "300"}).stdout
    panels: dict[str, list[str]] = {}
    title = ""
    for line in shown.splitlines():
        if line.startswith("╭─"):
            title = line.strip("╭─╮ ")
            panels[title] = []
        elif line.startswith("│") and title:
            cells = re.split(r"\s{2,}", line.strip("│ *"))
            panels[title].append(cells[0])
            if len(cells) > 1 and re.fullmatch(r"-\w", cells[1]):
                panels[title].append(cells[1])  # the short name's column
    return panels


def test_every_command_and_option_of_help_is_in_its_page() -> None:
    """What `asimov ... --help` lists is in its page: no command, argument or option left out."""
    pages = docs_export.render_pages(docs_export.describe(app))
    commands = _help_rows([])["Commands"]
    assert sorted(f"{name}.md" for name in commands) == sorted(set(pages) - {"README.md"})
    words_of_each = [[], *([name] for name in commands), ["tail", "telemetry"], ["tail", "events"]]
    for words in words_of_each:
        page = pages[f"{words[0]}.md" if words else "README.md"]
        assert f"# `{' '.join(['asimov', *words])}`" in page
        for title, names in _help_rows(words).items():
            assert f"# {title}\n" in page, f"panel {title} of asimov {' '.join(words)}"
            for name in names:
                shown = f"[`{name}`]" if title == "Commands" else f"`{name}`"
                assert shown in page, f"{name} of asimov {' '.join(words)}"


def test_walk_page_shows_values_defaults_and_panels() -> None:
    page = docs_export.render_pages(docs_export.describe(app))["walk.md"]
    assert "```text\nasimov walk [OPTIONS]\n```" in page
    assert "| `--vx` | `M/S` | Forward (+) / back (-). Default: `0.0`. |" in page
    assert "| `--hold` |  | Walk until Ctrl-C (or a stop), not for a duration. |" in page
    assert "## Soft limits" in page
    assert "Soft limit for \\|vx\\|" in page


def _toy() -> typer.Typer:
    toy = typer.Typer(name="toy", rich_markup_mode="rich")

    @toy.callback()
    def root(
        verbose: Annotated[int, typer.Option("--verbose", "-v", count=True, help="More.")] = 0,
    ) -> None:
        """Toy [bold]tool[/bold] for robot-<serial>, ~2 s.

        Second paragraph, split
        over two lines with a_b, _x_ and `a|b`.
        """

    @toy.command()
    def go(
        target: Annotated[str, typer.Argument(metavar="TARGET", help="Where.")],
        fast: Annotated[bool, typer.Option("--fast", help="Hurry.")] = False,
        level: Annotated[
            int,
            typer.Option("--level", envvar="TOY_LEVEL", show_envvar=True, min=1, help="How."),
        ] = 3,
        secret: Annotated[str, typer.Option("--secret", hidden=True)] = "",
        mode: Annotated[str, typer.Option("--mode", metavar="A|B", rich_help_panel="Modes")] = "A",
    ) -> None:
        """Go to TARGET."""

    @toy.command(hidden=True)
    def ghost() -> None:
        """Never shown."""

    return toy


def test_markdown_renders_what_the_terminal_shows() -> None:
    pages = docs_export.render_pages(docs_export.describe(_toy()))
    assert sorted(pages) == ["README.md", "go.md"]  # the hidden command has no page
    index = pages["README.md"]
    assert "Toy tool for robot-\\<serial\\>, \\~2 s." in index  # markup gone, HTML escaped
    assert "Second paragraph, split over two lines with a_b, \\_x\\_ and `a|b`." in index
    assert "| `--verbose`, `-v` | `count: -v, -vv` | More. Default: `0`. |" in index
    assert "| [`go`](go.md) | Go to TARGET. |" in index
    go = pages["go.md"]
    assert "# `asimov go`" in go
    assert "```text\nasimov go [OPTIONS] {TARGET}\n```" in go
    assert "| `TARGET` | `<str>` | Where. Required. |" in go
    assert "| `--fast` |  | Hurry. |" in go
    assert (
        "| `--level` | `<int range> [x>=1]` | How. Environment: `TOY_LEVEL`. Default: `3`. |" in go
    )
    assert "--secret" not in go
    assert (
        "## Modes\n\n| option | value | description |\n|---|---|---|\n| `--mode` | `A\\|B` |" in go
    )


def test_write_reference_removes_the_pages_of_commands_that_are_gone(tmp_path: Path) -> None:
    target = tmp_path / "reference"
    target.mkdir()
    (target / "gone.md").write_text("an old command\n")
    (target / "notes.txt").write_text("not a page\n")
    docs_export.write_reference(target, {"README.md": "# x\n"})
    assert sorted(p.name for p in target.iterdir()) == ["README.md", "notes.txt"]
    assert (target / "README.md").read_text() == "# x\n"


def test_slug_is_githubs_anchor() -> None:
    assert docs_export.slug("`asimov tail telemetry`") == "asimov-tail-telemetry"
    assert docs_export.slug("Recording and replay: `record`, `--record`") == (
        "recording-and-replay-record---record"
    )
