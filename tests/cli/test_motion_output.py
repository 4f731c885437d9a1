"""What motion commands print: room-sourced text in a summary is escaped, JSON stays exact."""

from __future__ import annotations

import io
import json

import pytest

from asimov_cli.commands import motion_output
from asimov_cli.motion.ending import MotionResult


def test_a_hostile_identity_in_the_closing_line_is_escaped(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    result = MotionResult(commands=3, reason="stopped by evil\x1b]52;c;cGF5bG9hZA==\x07\u009b2J")
    with motion_output.MotionStatus(lambda sent: None) as status:  # type: ignore[arg-type,return-value]
        status.note(f"walk: {result.reason}")
    printed = err.getvalue()
    assert "\x1b" not in printed and "\x07" not in printed and "\u009b" not in printed
    assert "stopped by evil\\x1b]52;c;cGF5bG9hZA==\\x07\\x9b2J" in printed


def test_the_json_summary_keeps_the_reason_exact() -> None:
    result = MotionResult(commands=1, reason="stopped by evil\x1b[2J")
    line = json.dumps(motion_output.summary_record(result, 4))
    assert json.loads(line)["summary"]["reason"] == "stopped by evil\x1b[2J"
