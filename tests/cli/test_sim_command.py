"""`asimov sim`'s input checks: each bad option is one line, exit 2, before any connection."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_helpers import Run

URL = ("--url", "ws://127.0.0.1:9", "--token", "a.b.c")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((), "asimov: error: no robot to talk to"),
        ((*URL, "--start-mode", "bogus"), "asimov: error: --start-mode: unknown mode 'bogus'"),
        ((*URL, "--set", "drop_fraction=2"), "asimov: error: --sim-set: drop_fraction must be"),
        ((*URL, "--set", "nope=1"), "asimov: error: --sim-set wants KEY=VALUE"),
    ],
)
def test_bad_sim_options_are_one_line_and_exit_2(
    run: Run, args: tuple[str, ...], message: str
) -> None:
    result = run("sim", *args)
    assert result.exit_code == 2
    assert result.stderr.startswith(message), result.stderr
    assert len(result.stderr.splitlines()) == 1
    assert result.stdout == ""


@pytest.mark.parametrize(
    ("root", "message"),
    [
        (("--sim",), "`asimov sim` joins a LiveKit room"),
        (("--identity", "r1"), "--identity before `sim` names the robot to talk to"),
        (("--robot", "lab"), "--robot is for reaching a robot; `asimov sim` is one"),
        (("--manager", "http://127.0.0.1:1"), "--manager is for reaching a robot"),
        (("--sim-set", "seed=1"), "--sim-set is for --sim"),
        (
            ("--udp", "127.0.0.1"),
            "--udp is for reaching a robot; `asimov sim` is one (`asimov sim --udp` is an edge",
        ),
        (("--udp-state-port", "9851"), "--udp-state-port is for reaching a robot"),
        (("--allow-unsupported-robot",), "--allow-unsupported-robot is for reaching a robot"),
    ],
)
def test_root_options_that_do_not_apply_to_sim_are_refused(
    run: Run, root: tuple[str, ...], message: str
) -> None:
    result = run(*root, "sim", *URL)
    assert result.exit_code == 2
    assert message in result.stderr


def test_a_speaker_log_that_cannot_be_written_is_one_line_and_exit_2(
    run: Run, tmp_path: Path
) -> None:
    missing = tmp_path / "no-such-dir" / "heard.jsonl"
    result = run("sim", *URL, "--speaker-log", str(missing))
    assert result.exit_code == 2
    assert result.stderr.startswith(f"asimov: error: cannot write --speaker-log {missing}: ")
    assert len(result.stderr.splitlines()) == 1
    assert not missing.parent.exists()


def test_a_speaker_log_needs_the_room_the_speaker_is_in(run: Run, tmp_path: Path) -> None:
    log = tmp_path / "heard.jsonl"
    result = run("sim", "--udp", "--state-host", "127.0.0.1", "--speaker-log", str(log))
    assert result.exit_code == 2
    assert "--speaker-log hears audio tracks in the robot's LiveKit room" in result.stderr
    assert len(result.stderr.splitlines()) == 1
    assert not log.exists()
