"""The committed generated code is exactly what scripts/gen-proto makes from proto/."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GENERATED = (
    "asimov_cli/wire/edge_cloud_pb2.py",
    "asimov_cli/wire/edge_cloud_pb2.pyi",
    "asimov_cli/wire/robot_io_pb2.py",
    "asimov_cli/wire/robot_io_pb2.pyi",
)


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("gen-proto")
    result = subprocess.run(
        ["bash", str(ROOT / "scripts" / "gen-proto"), str(out)],
        env={**os.environ, "PYTHON": sys.executable},
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return out


@pytest.mark.parametrize("relative", GENERATED)
def test_committed_file_is_byte_identical_to_a_fresh_generation(
    regenerated: Path, relative: str
) -> None:
    fresh = (regenerated / relative).read_bytes()
    committed = (ROOT / relative).read_bytes()
    assert committed == fresh, f"{relative} is stale: run PYTHON={sys.executable} scripts/gen-proto"


def test_generation_writes_only_the_generated_files(regenerated: Path) -> None:
    made = sorted(str(p.relative_to(regenerated)) for p in regenerated.rglob("*") if p.is_file())
    assert made == sorted(GENERATED)
