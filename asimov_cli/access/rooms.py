"""The rooms a robot's manager answers, and which saved robot may take one.

A manager says which room its robot is in; the saved robot keeps the last
answer (`room`), as the maker's CLI does. A manager answering a room saved
under another manager never takes that entry over unless the user named the
robot: a misconfigured or hostile manager could otherwise redirect a saved
robot's URL and credential.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

from asimov_cli.access.saved_robot import check_name, normalize_manager_url
from asimov_cli.access.store import RobotStore, SavedRobot, load_store, put_robot, save_store
from asimov_cli.session.errors import UsageError

_NOT_NAME = re.compile(r"[^A-Za-z0-9._-]+")


def entry_for_answer(store: RobotStore, asked: str | None, manager_url: str, room: str) -> str:
    """The name of the entry to save a manager's answer under (it may not exist yet).

    `asked` is the name the user gave, if any: their choice is final. Otherwise
    a manager answering a room saved under another manager never takes that entry
    over (a misconfigured or hostile manager could redirect the robot's saved
    URL and credential): that, or a name taken by another manager, is a
    UsageError asking for a name. Otherwise the entry with this room and manager,
    else the one entry with this manager, else a new name from the room.
    """
    if asked is not None:
        return check_name(asked)
    holders = [robot for robot in store.robots if robot.room == room]
    for robot in holders:
        if _same_manager(robot.manager_url, manager_url):
            return robot.name
    if holders:
        other = holders[0]
        raise UsageError(
            f"the manager at {manager_url} answered room {room!r}, which is saved as robot "
            f"{other.name!r} for {_manager_of(other)}; it was not changed: name the robot "
            "to update it, or give this one a new name"
        )
    same = [robot for robot in store.robots if _same_manager(robot.manager_url, manager_url)]
    if len(same) == 1:
        return same[0].name
    if same:
        names = ", ".join(robot.name for robot in same)
        raise UsageError(
            f"saved robots {names} all use the manager at {manager_url} and none has room "
            f"{room!r}: name the one to update"
        )
    name = name_from_room(room, manager_url)
    taken = store.get(name)
    if taken is not None:
        raise UsageError(
            f"a robot named {name!r} is already saved for {_manager_of(taken)}; it was not "
            f"changed: give the robot at {manager_url} a name of its own"
        )
    return name


def name_from_room(room: str, manager_url: str) -> str:
    """A robot name for a room nobody named: its serial (`robot-menlo-0001` -> `menlo-0001`),
    else the manager's host, cut to what a name may hold."""
    for source in (room.removeprefix("robot-"), _host(manager_url)):
        name = _NOT_NAME.sub("-", source).strip("-.")[:64]
        if name:
            return name
    return "robot"


def _same_manager(saved: str | None, answered: str) -> bool:
    if saved is None:
        return False
    try:
        return normalize_manager_url(saved).lower() == normalize_manager_url(answered).lower()
    except UsageError:
        return saved == answered


def _manager_of(robot: SavedRobot) -> str:
    return f"the manager at {robot.manager_url}" if robot.manager_url else "no manager"


def _host(url: str) -> str:
    rest = url.partition("://")[2] or url
    return rest.split("/", 1)[0].rpartition("@")[2].split(":", 1)[0]


def remember_room(path: Path, name: str, *, named: bool, manager_url: str, room: str) -> str | None:
    """Save `room` as what the manager answered last for the saved robot `name`.

    Nothing is written when the room is the one saved. `named` says the user
    named the robot (`--robot`, `MENLO_ROBOT`): then it is updated whatever
    the room. Returns a warning for stderr when the answer was not saved.
    """
    store = load_store(path)
    robot = store.get(name)
    if robot is None or robot.room == room:
        return None
    try:
        entry = entry_for_answer(store, name if named else None, manager_url, room)
    except UsageError as refused:
        return str(refused)
    if entry != name:
        return (
            f"the manager at {manager_url} answered room {room!r}, saved as robot {entry!r}: "
            f"{name}'s saved room was left as it is"
        )
    try:
        save_store(put_robot(store, replace(robot, room=room)), path)
    except (OSError, UsageError) as error:
        return f"could not save the room the manager answered: {error}"
    return None
