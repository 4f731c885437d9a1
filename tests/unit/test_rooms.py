"""The room a manager answers is saved as the robot's last, unless it belongs to another."""

from __future__ import annotations

from pathlib import Path

from asimov_cli.access.rooms import remember_room
from asimov_cli.access.store import RobotStore, SavedRobot, load_store, save_store

LAB = SavedRobot(
    name="lab",
    mode="livekit",
    manager_url="http://10.0.0.5",
    credential="c",
    room="robot-menlo-0001",
)
SHOP = SavedRobot(
    name="shop",
    mode="livekit",
    manager_url="http://10.0.0.6",
    credential="d",
    room="robot-menlo-0002",
)


def saved(tmp_path: Path) -> Path:
    home = tmp_path / "menlo"
    home.mkdir(mode=0o700)
    path = home / "robots.toml"
    save_store(RobotStore(default="lab", robots=(LAB, SHOP)), path)
    return path


def rooms(path: Path) -> dict[str, str | None]:
    return {robot.name: robot.room for robot in load_store(path).robots}


def test_a_new_answer_is_saved_and_the_same_one_writes_nothing(tmp_path: Path) -> None:
    path = saved(tmp_path)
    before = path.stat().st_mtime_ns
    assert (
        remember_room(
            path, "lab", named=False, manager_url=LAB.manager_url or "", room="robot-menlo-0001"
        )
        is None
    )
    assert path.stat().st_mtime_ns == before
    assert (
        remember_room(
            path, "lab", named=False, manager_url="http://10.0.0.5", room="robot-menlo-0009"
        )
        is None
    )
    assert rooms(path) == {"lab": "robot-menlo-0009", "shop": "robot-menlo-0002"}


def test_another_robots_room_is_not_taken_over_unless_the_user_named_it(tmp_path: Path) -> None:
    path = saved(tmp_path)
    warning = remember_room(
        path, "lab", named=False, manager_url="http://10.0.0.5", room="robot-menlo-0002"
    )
    assert warning is not None and "robot-menlo-0002" in warning and "shop" in warning
    assert rooms(path) == {"lab": "robot-menlo-0001", "shop": "robot-menlo-0002"}
    assert (
        remember_room(
            path, "lab", named=True, manager_url="http://10.0.0.5", room="robot-menlo-0002"
        )
        is None
    )
    assert rooms(path)["lab"] == "robot-menlo-0002"
