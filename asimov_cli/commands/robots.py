"""`asimov robots`: the saved robots (shared with the maker's `menlo`), and a LiveKit project's.

The store is `$MENLO_HOME/robots.toml` (asimov_cli.access.store). `asimov
robots` lists it, `add` saves one (asimov_cli.commands.robots_add), `use` picks
the default, `remove` forgets one; `live` asks a LiveKit server which robots are
in its rooms (asimov_cli.commands.robots_live).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from asimov_cli.access.store import (
    RobotStore,
    load_store,
    remove_robot,
    save_store,
    set_default,
    store_path,
)
from asimov_cli.commands.output import user_errors, warn, write_line
from asimov_cli.commands.robots_add import add
from asimov_cli.commands.robots_live import live

Name = Annotated[str, typer.Argument(metavar="NAME", help="A saved robot's name.")]


def register(app: typer.Typer) -> None:
    """Add `robots` and its sub-commands to the root app."""
    robots_app = typer.Typer()
    robots_app.callback(invoke_without_command=True)(robots)
    robots_app.command("add")(add)
    robots_app.command("use")(use)
    robots_app.command("remove")(remove)
    robots_app.command("live")(live)
    app.add_typer(robots_app, name="robots")


def robots(
    ctx: typer.Context,
    as_json: Annotated[
        bool, typer.Option("--json", help="One JSON list of the saved robots, no credential.")
    ] = False,
) -> None:
    """List the saved robots (add, use, remove them); `robots live` lists a LiveKit project's.

    The saved robots are those of `$MENLO_HOME/robots.toml` (default
    ~/.menlo/robots.toml), shared with the maker's `menlo`; `*` marks the
    default. A credential is never shown.
    """
    if ctx.invoked_subcommand is not None:
        return
    from asimov_cli.commands.robots_saved_view import show_saved

    path, store = _open_store()
    show_saved(store, str(path), as_json=as_json)


def use(name: Name) -> None:
    """Make a saved robot the default."""
    path, store = _open_store()
    with user_errors():
        save_store(set_default(store, name), path)
    write_line(f"default robot: {name}")


def remove(name: Name) -> None:
    """Forget a saved robot (and the default, if it was the default)."""
    path, store = _open_store()
    with user_errors():
        save_store(remove_robot(store, name), path)
    note = "; there is no default robot now" if store.default == name else ""
    write_line(f"removed {name}{note}")


def _open_store() -> tuple[Path, RobotStore]:
    path = store_path(os.environ)
    with user_errors():
        store = load_store(path)
    for warning in store.warnings:
        warn(warning)
    return path, store
