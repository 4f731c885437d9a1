"""What TAB would answer differently between two completion trees, in words.

The committed tree (asimov_cli/completion/tree.py) is data: commands, options,
values and help text. Two trees that hold the same data answer every TAB the
same, whichever Typer wrote them, so the drift test compares the data and, when
it differs, names each difference as `asimov walk --vx: fish_help 'a' -> 'b'`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any


def load_tree(source: str) -> Mapping[str, Any]:
    """The `ROOT` of a tree module's source, without importing it as a module."""
    namespace: dict[str, Any] = {}
    exec(compile(source, "completion_tree.py", "exec"), namespace)
    root: Mapping[str, Any] = namespace["ROOT"]
    return root


def tree_changes(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """Every difference from `old` to `new`, one line each; empty when they answer alike."""
    return list(_node_changes(old, new, old["name"]))


def _node_changes(old: Mapping[str, Any], new: Mapping[str, Any], path: str) -> Iterator[str]:
    for key in sorted((set(old) | set(new)) - {"params", "commands"}):
        if old.get(key) != new.get(key):
            yield f"{path}: {key} {old.get(key)!r} -> {new.get(key)!r}"
    yield from _list_changes(old["params"], new["params"], path, _param_key, _param_changes)
    yield from _list_changes(
        old["commands"], new["commands"], path, lambda node: node["name"], _child_changes
    )


def _child_changes(old: Mapping[str, Any], new: Mapping[str, Any], path: str) -> Iterator[str]:
    yield from _node_changes(old, new, f"{path} {new['name']}")


def _param_key(param: Mapping[str, Any]) -> str:
    return "/".join(param["opts"]) if param["opts"] else param["name"]


def _param_changes(old: Mapping[str, Any], new: Mapping[str, Any], path: str) -> Iterator[str]:
    where = f"{path} {_param_key(new)}"
    for key in sorted(set(old) | set(new)):
        if old.get(key) != new.get(key):
            yield f"{where}: {key} {old.get(key)!r} -> {new.get(key)!r}"


def _list_changes(
    old: list[Mapping[str, Any]],
    new: list[Mapping[str, Any]],
    path: str,
    key: Any,
    changes: Any,
) -> Iterator[str]:
    old_by = {key(item): item for item in old}
    new_by = {key(item): item for item in new}
    for name in sorted(old_by.keys() - new_by.keys()):
        yield f"{path}: {name} removed"
    for name in sorted(new_by.keys() - old_by.keys()):
        yield f"{path}: {name} added"
    common_old = [key(item) for item in old if key(item) in new_by]
    common_new = [key(item) for item in new if key(item) in old_by]
    if common_old != common_new:
        yield f"{path}: order {common_old} -> {common_new}"
    for name in common_new:
        yield from changes(old_by[name], new_by[name], path)
