"""`asimov robots add NAME`: save a robot (or change a saved one), checked live unless told not.

Flags not given keep what the store has for NAME, so `add lab --credential C`
replaces only the credential. What each mode needs: udp an address (`--udp`);
hybrid the address, the manager (default `http://ADDRESS`) and a credential;
livekit the manager and a credential. Without a mode it is udp for an address
alone, livekit for a manager alone, hybrid for both. On a terminal, and without
`--no-input`, a missing credential is asked for and not echoed. Bad input is exit
2 and nothing saved; so is a failed live check (its own exit code).
"""

from __future__ import annotations

import os
import sys
from dataclasses import replace
from enum import StrEnum
from typing import Annotated

import typer

from asimov_cli.access.saved_robot import SAVE_FLAGS
from asimov_cli.access.store import (
    SavedRobot,
    check_mode,
    check_name,
    check_text,
    load_store,
    normalize_manager_url,
    parse_limits,
    put_robot,
    save_store,
    store_path,
)
from asimov_cli.commands.output import error_line, user_errors, warn, write_line
from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import AsimovError, UsageError

FLAGS = SAVE_FLAGS
EXIT_INTERRUPTED = 130


class ConnectMode(StrEnum):
    """How asimov reaches the robot (the store's `mode`)."""

    udp = "udp"
    hybrid = "hybrid"
    livekit = "livekit"


def add(
    name: Annotated[
        str, typer.Argument(metavar="NAME", help="Its name here: 1-64 of A-Z a-z 0-9 . _ -")
    ],
    mode: Annotated[
        ConnectMode | None,
        typer.Option(
            "--mode",
            help="udp (LAN only), hybrid (UDP control, media over LiveKit) or livekit.",
        ),
    ] = None,
    udp: Annotated[
        str | None,
        typer.Option("--udp", metavar="HOST", help="The robot's address (udp and hybrid)."),
    ] = None,
    manager: Annotated[
        str | None,
        typer.Option(
            "--manager",
            metavar="URL",
            help="The robot's manager, http(s) (hybrid: default http://HOST).",
        ),
    ] = None,
    credential: Annotated[
        str | None,
        typer.Option(
            "--credential",
            metavar="C",
            help="The SDK credential from the manager's Developer page (asked for when "
            "missing on a terminal).",
        ),
    ] = None,
    limits: Annotated[
        str | None,
        typer.Option("--limits", metavar="VX,VY,VYAW", help="Soft velocity limits to save."),
    ] = None,
    make_default: Annotated[
        bool, typer.Option("--default", help="Make it the default robot.")
    ] = False,
    no_check: Annotated[
        bool, typer.Option("--no-check", help="Save without reaching the robot first.")
    ] = False,
    no_input: Annotated[
        bool, typer.Option("--no-input", help="Never ask: a missing value is exit 2.")
    ] = False,
) -> None:
    """Save a robot, or change a saved one: flags not given keep their saved values.

    It is reached first (--no-check skips that); a failed check saves nothing.
    """
    with user_errors():
        check_name(name)
        path = store_path(os.environ)
        store = load_store(path)
        for warning in store.warnings:
            warn(warning)
        robot = merged(
            store.get(name) or SavedRobot(name),
            mode=mode,
            udp=udp,
            manager=manager,
            credential=credential,
            limits=limits,
        )
        if "credential" in robot.missing() and not no_input and sys.stdin.isatty():
            robot = replace(robot, credential=ask_credential(name))
        require_complete(robot)
    if not no_check:
        run_check(robot)
    with user_errors():
        changed = put_robot(store, robot, default=True if make_default else None)
        save_store(changed, path)
    mark = " (default)" if changed.default == name else ""
    write_line(f"saved {name}{mark} in {path}")


def merged(
    previous: SavedRobot,
    *,
    mode: str | None,
    udp: str | None,
    manager: str | None,
    credential: str | None,
    limits: str | None,
) -> SavedRobot:
    """`previous` with the flags given, checked; the mode inferred when neither says it."""
    robot = replace(
        previous,
        udp_host=check_text(udp, "--udp") if udp is not None else previous.udp_host,
        manager_url=(
            normalize_manager_url(manager, "--manager")
            if manager is not None
            else previous.manager_url
        ),
        credential=(
            check_text(credential, "--credential")
            if credential is not None
            else previous.credential
        ),
        limits=parse_limits(limits) if limits is not None else previous.limits,
    )
    chosen = mode if mode is not None else previous.mode or infer_mode(robot)
    robot = replace(robot, mode=check_mode(str(chosen)))
    if robot.mode == "hybrid" and robot.manager_url is None and robot.udp_host is not None:
        robot = replace(robot, manager_url=normalize_manager_url(robot.udp_host, "--udp"))
    return robot


def infer_mode(robot: SavedRobot) -> ConnectMode:
    """udp for an address alone, livekit for a manager alone, hybrid for both."""
    if robot.udp_host and (robot.manager_url or robot.credential):
        return ConnectMode.hybrid
    if robot.udp_host:
        return ConnectMode.udp
    if robot.manager_url:
        return ConnectMode.livekit
    raise UsageError(
        f"{robot.name} needs {FLAGS['udp_host']} (udp, hybrid) or {FLAGS['manager_url']} "
        "with --credential (livekit)"
    )


def require_complete(robot: SavedRobot) -> None:
    """UsageError naming the flags its mode still needs."""
    missing = robot.missing()
    if missing:
        flags = ", ".join(FLAGS[key] for key in missing)
        raise UsageError(f"mode {robot.mode} needs {flags}; nothing was saved")


def ask_credential(name: str) -> str:
    """Ask on the terminal for the credential, without echo."""
    import getpass

    return check_text(getpass.getpass(f"SDK credential for {name} (not shown): "), "the credential")


def run_check(robot: SavedRobot) -> str:
    """The live check (asimov_cli.commands.robot_check); a failure ends the command unsaved."""
    import asyncio

    from asimov_cli.commands import robot_check

    try:
        reached = asyncio.run(robot_check.check_saved_robot(robot))
    except AsimovError as error:
        error_line(f"{error}; nothing was saved")
        raise typer.Exit(error.exit_code) from None
    except KeyboardInterrupt:
        raise typer.Exit(EXIT_INTERRUPTED) from None
    print(f"reached {escape_control(reached)}", file=sys.stderr, flush=True)
    return reached
