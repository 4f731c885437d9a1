"""`asimov setup` and the credential prompt of `robots add`: on a real pty, and with fed answers.

The pty children run tests/cli/with_check.py, so the live check either
answers or is the module's own (which fails today). What the user saw is the
terminal's output; what was saved is the store file.
"""

from __future__ import annotations

import fcntl
import os
import pty
import signal
import subprocess
import sys
import termios
import time
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from cli_helpers import Run
from pty_output import PtyOutput

from asimov_cli.access.store import RobotStore, SavedRobot
from asimov_cli.commands.setup import ask_robot

WITH_CHECK = Path(__file__).with_name("with_check.py")
BOUND_S = 30.0  # a bound for steps that take well under a second, never a claim
SECRET = "never-echoed-credential"


def _take_the_terminal() -> None:
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class Child:
    """`asimov ARGS` on a pty of its own (its controlling terminal), in MENLO_HOME `home`."""

    def __init__(self, home: Path, check: str, *args: str) -> None:
        master, slave = pty.openpty()
        env = {**os.environ, "MENLO_HOME": str(home), "NO_COLOR": "1", "TERM": "dumb"}
        self.process = subprocess.Popen(
            [sys.executable, str(WITH_CHECK), check, *args],
            stdin=slave,
            stdout=slave,
            stderr=slave,
            env=env,
            start_new_session=True,
            preexec_fn=_take_the_terminal,
        )
        os.close(slave)
        self.master = master
        self.screen = PtyOutput(master)

    def answer(self, prompt: str, text: str) -> None:
        """Wait for `prompt` on the terminal, then type `text` and Enter."""
        deadline = time.monotonic() + BOUND_S
        while prompt.encode() not in self.screen.output:
            if time.monotonic() > deadline or self.process.poll() is not None:
                raise AssertionError(f"no {prompt!r}; the screen: {self.text()!r}")
            time.sleep(0.02)
        os.write(self.master, (text + "\r").encode())

    def text(self) -> str:
        return self.screen.output.decode(errors="replace")

    def wait(self) -> int:
        code = self.process.wait(timeout=BOUND_S)
        self.screen.join(timeout=5)
        return code

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        os.close(self.master)


@pytest.fixture
def home(tmp_path: Path) -> Path:
    menlo = tmp_path / "menlo"
    menlo.mkdir(mode=0o700, exist_ok=True)
    return menlo


@pytest.fixture
def spawn(home: Path) -> Iterator[Callable[..., Child]]:
    children: list[Child] = []

    def start(check: str, *args: str) -> Child:
        child = Child(home, check, *args)
        children.append(child)
        return child

    yield start
    for child in children:
        child.close()


MODE = "Connection mode (udp, hybrid, livekit) [hybrid]: "


def test_a_full_setup_with_a_check_that_answers_saves_the_vendors_format(
    spawn: Callable[..., Child], home: Path
) -> None:
    child = spawn("answers", "setup")
    child.answer("Robot name [asimov]: ", "lab")
    child.answer(MODE, "")
    child.answer("Robot address (IP or hostname): ", "192.168.22.32")
    child.answer("Manager URL [http://192.168.22.32]: ", "")
    child.answer("SDK credential, from the manager's Developer page: ", SECRET)
    assert child.wait() == 0, child.text()
    screen = child.text()
    assert "reached lab through http://192.168.22.32" in screen
    assert f"saved lab (default) in {home / 'robots.toml'}" in screen
    assert SECRET not in screen  # not echoed
    body = [line for line in (home / "robots.toml").read_text().splitlines() if line[:1] != "#"]
    assert body == [
        "",
        'default = "lab"',
        "",
        "[robots.lab]",
        'mode = "hybrid"',
        'udp_host = "192.168.22.32"',
        'manager_url = "http://192.168.22.32"',
        f'credential = "{SECRET}"',
    ]


def test_a_failed_check_asks_and_saves_nothing_by_default(
    spawn: Callable[..., Child], home: Path
) -> None:
    child = spawn("as-is", "setup")
    child.answer("Robot name [asimov]: ", "bench")
    child.answer(MODE, "udp")
    child.answer("Robot address (IP or hostname): ", "127.0.0.3")
    child.answer("Save anyway? [y/N] ", "")
    assert child.wait() == 4
    expected = "the check failed: cannot reach http://127.0.0.3:3000/api/version"
    assert expected in child.text()
    assert not (home / "robots.toml").exists()


def test_save_anyway_saves(spawn: Callable[..., Child], home: Path) -> None:
    child = spawn("as-is", "setup")
    child.answer("Robot name [asimov]: ", "bench")
    child.answer(MODE, "udp")
    child.answer("Robot address (IP or hostname): ", "127.0.0.3")
    child.answer("Save anyway? [y/N] ", "y")
    assert child.wait() == 0, child.text()
    assert tomllib.loads((home / "robots.toml").read_text()) == {
        "default": "bench",
        "robots": {"bench": {"mode": "udp", "udp_host": "127.0.0.3"}},
    }


def test_robots_add_asks_for_a_missing_credential_without_echo(
    spawn: Callable[..., Child], home: Path
) -> None:
    child = spawn("as-is", "robots", "add", "lab", "--mode", "hybrid", "--udp", "h", "--no-check")
    child.answer("SDK credential for lab (not shown): ", SECRET)
    assert child.wait() == 0, child.text()
    assert SECRET not in child.text()
    saved = tomllib.loads((home / "robots.toml").read_text())
    assert saved["robots"]["lab"]["credential"] == SECRET


def test_no_terminal_is_exit_2_and_one_line(
    run: Run, home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("MENLO_HOME", str(home))
    result = run("setup")
    assert result.exit_code == 2
    assert result.stderr == (
        "asimov: error: `asimov setup` asks questions and needs a terminal; in a script use "
        "`asimov robots add NAME --mode MODE ... --no-input`\n"
    )
    assert os.listdir(home) == []


# ---------------------------------------------------------------- the questions, fed
class Answers:
    """An Asker that answers from a list and records the questions."""

    def __init__(self, *answers: str) -> None:
        self.answers = list(answers)
        self.asked: list[str] = []

    def text(self, question: str) -> str:
        self.asked.append(question)
        return self.answers.pop(0)

    def secret(self, question: str) -> str:
        return self.text(question)


def test_a_bad_answer_is_said_and_asked_again(capsys: pytest.CaptureFixture[str]) -> None:
    ask = Answers("bad name", "lab", "wifi", "livekit", "ftp://m", "m.example", "", SECRET)
    robot = ask_robot(RobotStore(), ask)
    assert robot == SavedRobot(
        "lab", mode="livekit", manager_url="http://m.example", credential=SECRET
    )
    assert ask.answers == []
    errors = capsys.readouterr().err.splitlines()
    assert [line.split(":")[0] for line in errors] == [
        "  bad robot name 'bad name'",
        "  bad mode 'wifi'",
        "  the manager URL must be an http",
        "  the credential is empty",
    ]


def test_a_saved_robot_gives_the_defaults_and_enter_keeps_its_credential() -> None:
    known = SavedRobot("lab", "hybrid", "10.0.0.5", "http://10.0.0.5", "old", "robot-x",
                       extra={"colour": "blue"})  # fmt: skip
    ask = Answers("lab", "", "", "", "")
    robot = ask_robot(RobotStore("lab", (known,)), ask)
    assert robot == known
    assert ask.asked == [
        "Robot name: ",
        "Connection mode (udp, hybrid, livekit) [hybrid]: ",
        "Robot address (IP or hostname) [10.0.0.5]: ",
        "Manager URL [http://10.0.0.5]: ",
        "SDK credential, from the manager's Developer page (Enter keeps the saved one): ",
    ]


def test_a_new_manager_forgets_the_room_the_old_one_answered() -> None:
    known = SavedRobot("lab", "livekit", None, "http://10.0.0.5", "old", "robot-x")
    robot = ask_robot(RobotStore("lab", (known,)), Answers("lab", "", "http://10.0.0.6", ""))
    assert (robot.manager_url, robot.room, robot.credential) == ("http://10.0.0.6", None, "old")
