"""Robot-sent text cannot drive the operator's terminal: escaped for people, exact in JSON."""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator

import pytest
from cli_helpers import FAST, Run, ndjson

from asimov_cli.commands import connection
from asimov_cli.commands.output import QUIET_LIBRARIES, configure_logging, error_line, warn
from asimov_cli.commands.tail_view import event_line
from asimov_cli.model.state import EventFrame
from asimov_cli.sim import SimRobot
from asimov_cli.wire import edge_cloud_pb2 as pb

CLEAR = "\x1b[2J\x1b[H"  # clear the screen, cursor home
CLIPBOARD = "\x1b]52;c;cm0gLXJmIH4=\x07"  # OSC 52: write the clipboard
C1_CSI = "\u009b31m"  # the one-character CSI of C1
TITLE = "\x1b]0;owned\x1b\\"  # OSC 0: set the window title, ended by ST
CODE = f"CAM{CLEAR}ERA"
MESSAGE = f"busy{CLIPBOARD} {C1_CSI}red {TITLE}\nsecond line\u202e"


@pytest.fixture
def hostile_robot(sim_robots: list[SimRobot]) -> Iterator[list[SimRobot]]:
    """Every `--sim` robot reports one EdgeError carrying terminal escapes."""

    def inject(robot: SimRobot) -> None:
        robot.inject_error(pb.SUBSYSTEM_CAMERA, CODE, MESSAGE)

    connection.SIM_OBSERVERS.append(inject)
    yield sim_robots
    connection.SIM_OBSERVERS.remove(inject)


def assert_inert(text: str) -> None:
    for char in ("\x1b", "\x07", "\u009b", "\u202e", "\r"):
        assert char not in text


def test_tail_events_shows_escapes_not_their_effect(
    run: Run, hostile_robot: list[SimRobot]
) -> None:
    result = run(*FAST, "tail", "events", "--kind", "error", "--once", "--timeout", "5")
    assert result.exit_code == 0, result.stderr
    assert result.stdout == (
        "#1      error        CAMERA CAM\\x1b[2J\\x1b[HERA: busy\\x1b]52;c;cm0gLXJmIH4=\\x07 "
        "\\x9b31mred \\x1b]0;owned\\x1b\\\\x0asecond line\\u202e\n"
    )
    assert_inert(result.stdout)
    assert [robot.commands for robot in hostile_robot] == [[]]


def test_tail_events_json_keeps_the_exact_text(run: Run, hostile_robot: list[SimRobot]) -> None:
    result = run(*FAST, "tail", "events", "--kind", "error", "--once", "--json", "--timeout", "5")
    assert result.exit_code == 0, result.stderr
    (event,) = ndjson(result.stdout)
    assert event["error"] == {"subsystem": "SUBSYSTEM_CAMERA", "code": CODE, "message": MESSAGE}
    # JSON escapes, C1 and bidi characters included, so even the raw line is inert.
    assert_inert(result.stdout)
    assert "\\u009b31m" in result.stdout and "\\u001b]52;" in result.stdout


def test_tail_events_colour_does_not_let_escapes_through(
    run: Run, hostile_robot: list[SimRobot]
) -> None:
    result = run(
        *FAST, "tail", "events", "-k", "error", "--once", "--timeout", "5", env={"FORCE_COLOR": "1"}
    )
    assert result.exit_code == 0, result.stderr
    # Only Rich's own SGR colour codes remain; none of the robot's sequences.
    without_sgr = result.stdout.replace("\x1b[1;31m", "").replace("\x1b[0m", "")
    assert_inert(without_sgr)
    assert "\\x1b[2J" in result.stdout


def test_controller_and_diagnostics_strings_are_escaped() -> None:
    change = pb.EdgeEvent(
        sequence=1,
        controller=pb.ControllerEvent(previous="ble\x1b[2J", current=C1_CSI, reason=TITLE),
    )
    line = event_line(EventFrame(change, 0)).plain
    assert line == "#1      controller   ble\\x1b[2J -> \\x9b31m (\\x1b]0;owned\\x1b\\)"
    diagnostics = pb.EdgeEvent(sequence=2, diagnostics=pb.EdgeDiagnostics(controller=CLIPBOARD))
    assert (
        "controller \\x1b]52;c;cm0gLXJmIH4=\\x07  onnx"
        in event_line(EventFrame(diagnostics, 0)).plain
    )


def test_error_and_warning_lines_escape_what_they_quote(capsys: pytest.CaptureFixture[str]) -> None:
    error_line(f"robot {json.dumps('x')} said {CLEAR}\nnext")
    warn(f"participant {C1_CSI}")
    captured = capsys.readouterr()
    assert captured.err == (
        'asimov: error: robot "x" said \\x1b[2J\\x1b[H\\x0anext\n'
        "asimov: warning: participant \\x9b31m\n"
    )


def test_log_records_escape_robot_text_but_keep_their_lines(
    capsys: pytest.CaptureFixture[str],
) -> None:
    configure_logging(1)  # the conftest restores the logging configuration afterwards
    logging.getLogger("asimov_cli.test").info("participant %s joined\nsecond", f"r{CLEAR}")
    try:
        raise ValueError("bad\x1b]0;t\x07")
    except ValueError:
        logging.getLogger("asimov_cli.test").exception("failed")
    err = capsys.readouterr().err
    assert err.startswith(
        "asimov: INFO: asimov_cli.test: participant r\\x1b[2J\\x1b[H joined\\x0asecond\n"
        "asimov: ERROR: asimov_cli.test: failed\nTraceback (most recent call last):\n"
    )
    assert err.endswith("ValueError: bad\\x1b]0;t\\x07\n")


@pytest.mark.parametrize("library", QUIET_LIBRARIES)
def test_a_librarys_warning_with_a_traceback_shows_only_with_v(
    capsys: pytest.CaptureFixture[str], library: str
) -> None:
    # textual-image warns with a traceback when a terminal does not answer its size
    # query (the dashboard then draws anyway): no traceback on the user's screen.
    log = logging.getLogger(f"{library}.part")
    error = TimeoutError("no answer")
    configure_logging(0)
    log.warning("Failed to get cell size via escape sequence", exc_info=error)
    assert capsys.readouterr().err == ""
    configure_logging(1)
    log.warning("Failed to get cell size via escape sequence", exc_info=error)
    err = capsys.readouterr().err
    assert err.startswith(f"asimov: WARNING: {library}.part: Failed to get cell size")
    assert err.endswith("TimeoutError: no answer\n")
