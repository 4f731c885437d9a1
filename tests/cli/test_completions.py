"""Shell completion: the committed scripts are current, and `asimov` answers them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FILES = ("asimov.bash", "_asimov", "asimov.fish")


def test_committed_completion_scripts_match_the_generator(tmp_path: Path) -> None:
    subprocess.run(
        [str(ROOT / "scripts" / "gen-completions"), str(tmp_path)],
        env={**os.environ, "PYTHON": sys.executable},
        check=True,
        timeout=120,
    )
    for name in FILES:
        generated = (tmp_path / name).read_text()
        assert "asimov" in generated and "_ASIMOV_COMPLETE" in generated
        assert (ROOT / "completions" / name).read_text() == generated, (
            f"completions/{name} is stale: run scripts/gen-completions"
        )


@pytest.mark.parametrize(
    ("words", "expected"),
    [
        ("asimov ta", ["tail"]),
        ("asimov tail ", ["telemetry", "events"]),
        ("asimov tail telemetry --field joint_t", ["joint_temp"]),
        ("asimov tail events --kind ", ["error", "diagnostics", "controller"]),
    ],
)
def test_bash_completion_answers(words: str, expected: list[str]) -> None:
    env = {
        **os.environ,
        "_ASIMOV_COMPLETE": "complete_bash",
        "COMP_WORDS": words,
        "COMP_CWORD": str(len(words.split(" ")) - 1),
    }
    done = subprocess.run(
        [sys.executable, "-m", "asimov_cli"], env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == expected
