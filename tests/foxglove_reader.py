"""Foxglove's own MCAP reader (tests/foxglove/read_recording.mjs, run with node), for any test.

`foxglove_node()` finds `node` with the packages `npm ci --prefix tests/foxglove`
installs (scripts/test does); without them a test is skipped, except under
CI=true, where it fails. `read_with_foxglove(node, path)` is what the script
found in a recording: its exit status, its JSON and its stderr.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

FOXGLOVE_DIR = Path(__file__).resolve().parent / "foxglove"
SCRIPT = FOXGLOVE_DIR / "read_recording.mjs"
PACKAGES = ("@mcap/core", "@foxglove/wasm-zstd", "protobufjs")

Found = dict[str, Any]


def foxglove_node() -> str:
    """The `node` binary, with the packages installed; skip (fail under CI=true) without them."""
    path = shutil.which("node")
    missing = [
        name
        for name in PACKAGES
        if not (FOXGLOVE_DIR / "node_modules" / name / "package.json").exists()
    ]
    problem = None
    if path is None:
        problem = "`node` is not on PATH"
    elif missing:
        problem = f"{', '.join(missing)} missing: run `npm ci --prefix tests/foxglove`"
    if problem is None:
        assert path is not None
        return path
    if os.environ.get("CI") == "true":
        pytest.fail(
            f"the Foxglove reader check must run in CI: {problem} (scripts/test installs it)"
        )
    pytest.skip(f"Foxglove reader check: {problem}")


def read_with_foxglove(node: str, path: Path) -> tuple[int, Found, str]:
    """What read_recording.mjs found: exit status, its JSON, its stderr."""
    done = subprocess.run(
        [node, str(SCRIPT), str(path)], capture_output=True, text=True, timeout=60, check=False
    )
    assert done.stdout, (
        f"read_recording.mjs printed nothing (exit {done.returncode}): {done.stderr}"
    )
    return done.returncode, json.loads(done.stdout), done.stderr
