"""TAB completion without Typer: a generated command tree and the rules Typer completes by.

`asimov_cli.entry` asks `engine.complete` first; it answers from `tree` (made by
scripts/gen-completions from the real Typer app) exactly as Typer would, or
raises `Unsupported`, and then Typer answers. Nothing here imports typer or click.
"""
