"""The saved robots, `$MENLO_HOME/robots.toml` (else `~/.menlo/`), shared with `menlo`.

The robot maker's CLI writes this file (`menlo setup`, `menlo robots add`) and
asimov reads and writes the same one, so a robot saved by either works in both:

    default = "lab"

    [robots.lab]
    mode = "hybrid"                      # udp | hybrid | livekit
    udp_host = "192.168.22.32"           # udp and hybrid
    manager_url = "http://192.168.22.32" # hybrid and livekit
    credential = "..."                   # hybrid and livekit
    room = "robot-menlo-0001"            # what the manager answered last

    [robots.lab.limits]                  # optional soft velocity limits
    vx = 0.3
    vy = 0.3
    vyaw = 0.6

Reading accepts what the maker's reader accepts, and keeps what it does not
know: unknown top-level keys and unknown keys of an entry come back on writing,
whatever their TOML type (the maker's own writer drops them). Unknown keys under
`limits` are refused, as the maker refuses them. Writing rewrites the whole file
through a temporary file in the same directory (fsync, then rename), mode 0600,
in a directory made 0700. The file holds credentials: one that other users can
read or write is refused, as `profiles.toml` is (asimov_cli.profiles).

Only `load_store` and `save_store` touch the disk; the rest, the selection rule
(`select_robot`) and the one that guards entries from managers (`entry_for_answer`), are pure.
The types live in asimov_cli.access.saved_robot and are re-exported here.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

from asimov_cli.access import toml_text
from asimov_cli.access.saved_robot import (
    ENTRY_KEYS,
    LIMIT_KEYS,
    MODES,
    REQUIRED,
    Mode,
    RobotLimits,
    RobotStore,
    SavedRobot,
    check_limits,
    check_mode,
    check_name,
    check_text,
    normalize_manager_url,
    parse_limits,
)
from asimov_cli.motion.limits import SDK_CAP_VX, SDK_CAP_VY, SDK_CAP_VYAW
from asimov_cli.session.errors import AsimovError, UsageError

ENV_HOME = "MENLO_HOME"
STORE_FILE = "robots.toml"
_HEADER = "# Saved robots, shared by asimov and menlo. It holds credentials: keep it mode 0600."


class StoreWriteError(AsimovError):
    """The store could not be written (a read-only directory, a full disk); nothing changed."""


# ---------------------------------------------------------------- where, reading, writing
def store_path(env: Mapping[str, str]) -> Path:
    """`$MENLO_HOME/robots.toml`, else `~/.menlo/robots.toml`."""
    home = env.get(ENV_HOME, "").strip()
    return (Path(home).expanduser() if home else Path.home() / ".menlo") / STORE_FILE


def load_store(path: Path) -> RobotStore:
    """Read and check the store at `path`; a missing file is an empty store.

    UsageError: unreadable, not TOML (the message names the file and the line),
    a shape the maker's reader refuses, or credentials other users can read.
    """
    try:
        raw = path.read_bytes()
        mode = stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        return RobotStore()
    except OSError as error:
        raise UsageError(f"cannot read {path}: {error.strerror}") from None
    import tomllib  # only when there is a file to read

    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise UsageError(f"{path} is not valid TOML: it is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as error:
        raise UsageError(f"{path} is not valid TOML: {error}") from None
    store = parse_store(data, str(path))
    warning = check_store_permissions(path, mode, store)
    return replace(store, warnings=(*store.warnings, *([warning] if warning else [])))


def check_store_permissions(path: Path, mode: int, store: RobotStore) -> str | None:
    """As for profiles.toml: refuse credentials others can reach; a warning for a loose file."""
    if os.name == "nt" or not mode & 0o077:
        return None
    if any(robot.credential for robot in store.robots):
        raise UsageError(
            f"{path} holds credentials but other users can read or write it "
            f"(mode {mode:o}); run: chmod 600 {path}"
        )
    return f"{path} is open to other users (mode {mode:o}); consider chmod 600 {path}"


def save_store(store: RobotStore, path: Path) -> None:
    """Write the whole store to `path` atomically: a 0600 temporary file beside it, fsync, rename.

    The directory is made 0700 when it does not exist. On any failure the old file
    stays as it was and the temporary file is removed (StoreWriteError).
    """
    text = dump_store(store)  # a value TOML cannot hold fails before the disk is touched
    directory = path.parent
    try:
        directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        descriptor, temporary = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=".tmp", dir=directory
        )
    except OSError as error:
        raise StoreWriteError(f"cannot write {path}: {error.strerror}") from None
    try:
        with os.fdopen(descriptor, "w", encoding="utf-8", newline="\n") as out:
            out.write(text)
            out.flush()
            os.fsync(out.fileno())
        os.replace(temporary, path)
    except BaseException as error:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        if isinstance(error, OSError):
            raise StoreWriteError(f"cannot write {path}: {error.strerror}") from None
        raise
    with contextlib.suppress(OSError):  # the rename itself survives a crash once this is done
        dir_fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)


def dump_store(store: RobotStore) -> str:
    """The store as the file's text: `default` first, then each `[robots.NAME]`, then the rest."""
    document: dict[str, object] = {}
    if store.default is not None:
        document["default"] = store.default
    robots: dict[str, object] = {}
    for robot in store.robots:
        entry: dict[str, object] = {
            key: getattr(robot, key) for key in ENTRY_KEYS if getattr(robot, key) is not None
        }
        if robot.limits is not None:
            entry["limits"] = {key: float(getattr(robot.limits, key)) for key in LIMIT_KEYS}
        entry.update(robot.extra)
        robots[robot.name] = entry
    if robots:
        document["robots"] = robots
    document.update(store.extra)
    return _HEADER + "\n\n" + toml_text.dumps(document)


# ---------------------------------------------------------------- the file's shape
def parse_store(data: Mapping[str, object], where: str) -> RobotStore:
    """A decoded store checked as the maker's reader checks it; `where` names it in errors."""
    default = data.get("default")
    if default is not None and not isinstance(default, str):
        raise UsageError(f"{where}: 'default' must be a robot's name (a string)")
    tables = data.get("robots", {})
    if not isinstance(tables, dict):
        raise UsageError(f"{where}: 'robots' must be a table of [robots.NAME] tables")
    robots = tuple(_parse_entry(where, str(name), table) for name, table in tables.items())
    warnings: tuple[str, ...] = ()
    if default is not None and default not in {robot.name for robot in robots}:
        # The maker's reader ignores such a default too; writing drops it.
        warnings = (f"{where}: default {default!r} names no saved robot; ignored",)
        default = None
    extra = {key: item for key, item in data.items() if key not in ("default", "robots")}
    return RobotStore(default=default, robots=robots, extra=extra, warnings=warnings)


def _parse_entry(where: str, name: str, table: object) -> SavedRobot:
    label = f"{where}: [robots.{toml_text.key(name)}]"
    if not isinstance(table, dict):
        raise UsageError(f"{label} must be a table")
    texts: dict[str, str | None] = {}
    for key in ENTRY_KEYS:
        item = table.get(key)
        if item is not None and not isinstance(item, str):
            raise UsageError(f"{label}: {key} must be a string")
        # As the maker reads them: an empty value is no value.
        texts[key] = (item if key == "credential" else item.strip()) if item else None
    if texts["credential"] is not None and not texts["credential"].strip():
        raise UsageError(f"{label}: the credential is empty")
    mode = texts.pop("mode")
    if mode is not None and mode not in MODES:
        raise UsageError(f"{label}: mode {mode!r} is not one of {', '.join(MODES)}")
    if not texts["udp_host"] and not texts["manager_url"]:
        raise UsageError(f"{label} has neither udp_host nor manager_url")
    limits = table.get("limits")
    return SavedRobot(
        name=name,
        mode=check_mode(mode) if mode is not None else None,
        udp_host=texts["udp_host"],
        manager_url=texts["manager_url"],
        credential=texts["credential"],
        room=texts["room"],
        limits=_parse_limits(f"{label}.limits", limits) if limits is not None else None,
        extra={key: item for key, item in table.items() if key not in (*ENTRY_KEYS, "limits")},
    )


def _parse_limits(label: str, table: object) -> RobotLimits:
    if not isinstance(table, dict):
        raise UsageError(f"{label} must be a table of vx, vy and vyaw")
    unknown = sorted(set(table) - set(LIMIT_KEYS))
    if unknown:
        raise UsageError(f"{label}: unknown key {unknown[0]!r} (known: {', '.join(LIMIT_KEYS)})")
    values: dict[str, float] = {}
    for key, default in zip(LIMIT_KEYS, (SDK_CAP_VX, SDK_CAP_VY, SDK_CAP_VYAW), strict=True):
        item = table.get(key, default)  # the maker's reader fills a missing one with its cap
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise UsageError(f"{label}: {key} must be a number")
        values[key] = float(item)
    return check_limits(RobotLimits(**values), label)


# ---------------------------------------------------------------- choosing and changing
def select_robot(store: RobotStore, name: str | None) -> SavedRobot:
    """The robot a command uses: `name`, else the store's default, else its only robot.

    UsageError, naming the saved robots: `name` is not saved, or there are
    several and no default, or there are none.
    """
    if name is not None:
        found = store.get(name)
        if found is None:
            raise UsageError(f"no saved robot named {name!r}; {_saved(store)}")
        return found
    if store.default is not None:
        found = store.get(store.default)
        if found is not None:
            return found
    if len(store.robots) == 1:
        return store.robots[0]
    if not store.robots:
        raise UsageError(f"no saved robots; {_saved(store)}")
    raise UsageError(
        f"{len(store.robots)} saved robots and no default: pick one with --robot NAME "
        f"or `asimov robots use NAME` (saved: {', '.join(store.names())})"
    )


def put_robot(store: RobotStore, robot: SavedRobot, *, default: bool | None = None) -> RobotStore:
    """`store` with `robot` added at the end, or replacing the entry of its name in place.

    `default=True` makes it the default, False never; None only when the store had
    no default (as the maker's CLI does).
    """
    if store.get(robot.name) is None:
        robots = (*store.robots, robot)
    else:
        robots = tuple(robot if saved.name == robot.name else saved for saved in store.robots)
    chosen = robot.name if default or (default is None and store.default is None) else None
    return replace(store, robots=robots, default=chosen or store.default)


def remove_robot(store: RobotStore, name: str) -> RobotStore:
    """`store` without the robot `name` (and no default if it was the default)."""
    _known(store, name)
    return replace(
        store,
        robots=tuple(robot for robot in store.robots if robot.name != name),
        default=None if store.default == name else store.default,
    )


def set_default(store: RobotStore, name: str) -> RobotStore:
    """`store` with `name` as its default."""
    _known(store, name)
    return replace(store, default=name)


def _known(store: RobotStore, name: str) -> None:
    if store.get(name) is None:
        raise UsageError(f"no saved robot named {name!r}; {_saved(store)}")


def _saved(store: RobotStore) -> str:
    if not store.robots:
        return "none are saved: add one with `asimov robots add NAME` or `asimov setup`"
    return "saved: " + ", ".join(store.names())


__all__ = [
    "ENTRY_KEYS",
    "ENV_HOME",
    "LIMIT_KEYS",
    "MODES",
    "REQUIRED",
    "STORE_FILE",
    "Mode",
    "RobotLimits",
    "RobotStore",
    "SavedRobot",
    "StoreWriteError",
    "check_limits",
    "check_mode",
    "check_name",
    "check_store_permissions",
    "check_text",
    "dump_store",
    "load_store",
    "normalize_manager_url",
    "parse_limits",
    "parse_store",
    "put_robot",
    "remove_robot",
    "save_store",
    "select_robot",
    "set_default",
    "store_path",
]
