"""What `asimov robots` shows of the saved robots: a table, or one JSON list.

Every string here came from the store file, which another program (or a
manager's answer) wrote: the table shows it as Rich `Text` through
`escape_control`; the JSON carries it exactly. The credential is never shown,
only whether one is saved.
"""

from __future__ import annotations

import json

from rich.table import Table
from rich.text import Text

from asimov_cli.access.store import RobotStore, SavedRobot
from asimov_cli.commands.output import stdout_console, write_line
from asimov_cli.model.text import escape_control

DEFAULT_MARK = "*"


def robot_record(robot: SavedRobot, store: RobotStore) -> dict[str, object]:
    """One saved robot as `--json` prints it (no credential: `credential_saved` only)."""
    limits = robot.limits
    return {
        "name": robot.name,
        "default": robot.name == store.default,
        "mode": robot.effective_mode(),
        "udp_host": robot.udp_host,
        "manager_url": robot.manager_url,
        "room": robot.room,
        "credential_saved": bool(robot.credential),
        "limits": None
        if limits is None
        else {"vx": limits.vx, "vy": limits.vy, "vyaw": limits.vyaw},
    }


def show_saved(store: RobotStore, where: str, *, as_json: bool) -> None:
    """Print the store's robots in file order: one JSON list, or a table (or how to add one)."""
    if as_json:
        write_line(
            json.dumps([robot_record(r, store) for r in store.robots], separators=(",", ":"))
        )
        return
    if not store.robots:
        write_line(
            f"no saved robots in {escape_control(where)}: add one with `asimov setup` "
            "or `asimov robots add NAME`"
        )
        return
    console = stdout_console()
    table = saved_table(store)
    if not console.is_terminal:  # piped: nothing is cut
        unbounded = console.options.update(max_width=1_000_000)
        console.width = max(console.width, console.measure(table, options=unbounded).maximum)
    console.print(table)


def saved_table(store: RobotStore) -> Table:
    """NAME (with `*` on the default), MODE, ADDRESS, MANAGER, ROOM; `-` for what is not saved."""
    table = Table(box=None, pad_edge=False, header_style="bold")
    table.add_column("", no_wrap=True)
    for header in ("NAME", "MODE", "ADDRESS", "MANAGER", "ROOM"):
        table.add_column(header, overflow="fold")
    for robot in store.robots:
        cells = (robot.name, robot.effective_mode(), robot.udp_host, robot.manager_url, robot.room)
        table.add_row(
            DEFAULT_MARK if robot.name == store.default else "",
            *(Text(escape_control(cell) if cell else "-") for cell in cells),
        )
    return table
