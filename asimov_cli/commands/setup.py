"""`asimov setup`: save a robot by answering a few questions on the terminal, then check it.

It asks for a name, the connection mode (default hybrid, as `menlo setup`),
the robot's address, its manager's URL (default `http://ADDRESS`) and the SDK
credential (never echoed), as the mode needs them. A saved robot of that name
gives the defaults, and Enter keeps its credential. Then the robot is reached
(asimov_cli.commands.robot_check); if that fails it asks whether to save
anyway, default no. A bad answer is said and asked again; Ctrl-D saves nothing.
Scripts use `asimov robots add NAME ... --no-input` instead: with no terminal
this is exit 2.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import replace
from typing import Annotated, Protocol, TypeVar

import typer

from asimov_cli.access.store import (
    MODES,
    RobotStore,
    SavedRobot,
    check_mode,
    check_name,
    check_text,
    load_store,
    normalize_manager_url,
    put_robot,
    save_store,
    store_path,
)
from asimov_cli.commands.output import error_line, user_errors, warn, write_line
from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import AsimovError, Cancelled, UsageError

T = TypeVar("T")
EXIT_INTERRUPTED = 130


class Asker(Protocol):
    """Where the wizard's questions go: a terminal, or a test's list of answers."""

    def text(self, question: str) -> str:
        """Ask `question`; the line typed (EOFError when there is none)."""
        ...

    def secret(self, question: str) -> str:
        """Ask `question` without echoing the answer."""
        ...


class TerminalAsker:
    """Questions on stderr, answers from the terminal on stdin; secrets through getpass."""

    def text(self, question: str) -> str:
        """One line from stdin after the question (EOFError at the end of input)."""
        print(question, end="", file=sys.stderr, flush=True)
        line = sys.stdin.readline()
        if not line:
            raise EOFError
        return line.rstrip("\n")

    def secret(self, question: str) -> str:
        """A line typed with echo off."""
        import getpass

        return getpass.getpass(question)


def register(app: typer.Typer) -> None:
    """Add `setup` to the root app."""
    app.command("setup")(setup)


def setup(
    no_check: Annotated[
        bool, typer.Option("--no-check", help="Save without reaching the robot first.")
    ] = False,
) -> None:
    """Save a robot by answering questions on the terminal, then check that it answers.

    Asks for a name, the mode (default hybrid), the robot's address, its
    manager's URL and the SDK credential (not echoed). A failed check asks
    whether to save anyway (default no). Needs a terminal: scripts use
    `asimov robots add NAME ... --no-input`.
    """
    with user_errors():
        if not (sys.stdin.isatty() and sys.stderr.isatty()):
            raise UsageError(
                "`asimov setup` asks questions and needs a terminal; in a script use "
                "`asimov robots add NAME --mode MODE ... --no-input`"
            )
        path = store_path(os.environ)
        store = load_store(path)
        for warning in store.warnings:
            warn(warning)
        asker = TerminalAsker()
        try:
            robot = ask_robot(store, asker)
            if not no_check and not _checked(robot, asker):
                raise Cancelled("nothing was saved")
            default = None
            if store.default not in (None, robot.name):
                default = _yes(asker, f"Make {robot.name} the default robot? [Y/n] ", True)
        except EOFError:
            raise Cancelled("setup ended; nothing was saved") from None
        changed = put_robot(store, robot, default=default)
        save_store(changed, path)
    mark = " (default)" if changed.default == robot.name else ""
    write_line(f"saved {robot.name}{mark} in {path}")


def ask_robot(store: RobotStore, ask: Asker) -> SavedRobot:
    """The robot the answers describe, over what `store` has saved under that name."""
    suggested = "asimov" if not store.robots else None
    name = _until(ask, _question("Robot name", suggested), lambda text: check_name(text or ""))
    known = store.get(name) or SavedRobot(name)
    mode = _until(
        ask,
        _question(f"Connection mode ({', '.join(MODES)})", known.mode or "hybrid"),
        check_mode,
    )
    robot = replace(known, mode=mode)
    if mode in ("udp", "hybrid"):
        host = _until(
            ask,
            _question("Robot address (IP or hostname)", known.udp_host),
            lambda text: check_text(text, "the address"),
        )
        robot = replace(robot, udp_host=host)
    if mode in ("hybrid", "livekit"):
        suggested_url = known.manager_url or (
            f"http://{robot.udp_host}" if robot.udp_host else None
        )
        url = _until(
            ask, _question("Manager URL", suggested_url), lambda text: normalize_manager_url(text)
        )
        keep = " (Enter keeps the saved one)" if known.credential else ""
        question = f"SDK credential, from the manager's Developer page{keep}: "
        credential = _until_secret(ask, question, known.credential)
        if url != known.manager_url:
            robot = replace(robot, room=None)  # the room was another manager's answer
        robot = replace(robot, manager_url=url, credential=credential)
    return robot


def _question(text: str, default: str | None) -> tuple[str, str | None]:
    shown = f" [{escape_control(default)}]" if default else ""
    return f"{text}{shown}: ", default


def _until(ask: Asker, question: tuple[str, str | None], check: Callable[[str], T]) -> T:
    prompt, default = question
    while True:
        answer = ask.text(prompt).strip() or (default or "")
        try:
            return check(answer)
        except UsageError as error:
            print(f"  {escape_control(str(error))}", file=sys.stderr, flush=True)


def _until_secret(ask: Asker, question: str, saved: str | None) -> str:
    while True:
        answer = ask.secret(question)
        if not answer.strip() and saved:
            return saved
        try:
            return check_text(answer, "the credential")
        except UsageError as error:
            print(f"  {error}", file=sys.stderr, flush=True)


def _yes(ask: Asker, question: str, default: bool) -> bool:
    answer = ask.text(question).strip().lower()
    return default if not answer else answer in ("y", "yes")


def _checked(robot: SavedRobot, ask: Asker) -> bool:
    """Reach the robot: True when it answered, or when the user saves it anyway."""
    import asyncio

    from asimov_cli.commands import robot_check

    print(f"checking {robot.name}...", file=sys.stderr, flush=True)
    try:
        reached = asyncio.run(robot_check.check_saved_robot(robot))
    except AsimovError as error:
        error_line(f"the check failed: {error}")
        return _yes(ask, "Save anyway? [y/N] ", False)
    except KeyboardInterrupt:
        raise typer.Exit(EXIT_INTERRUPTED) from None
    print(f"reached {escape_control(reached)}", file=sys.stderr, flush=True)
    return True
