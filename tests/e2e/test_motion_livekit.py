"""`walk`, `stop`, `stand` and `damp` against `asimov sim` over a real livekit-server.

Everything runs as a user runs it: the robot is an `asimov sim` process with a
`--record` of every command it decoded, and each verb is a process of its own.
What the robot received is read back from that record with the maker's classes
(`asimov_protocol`), not ours; what the user saw is the verb's stdout, stderr
and exit code. The safety paths are driven with real signals, a frozen robot
(SIGSTOP) and a real SDK reconnect (the walk's signalling socket destroyed
under it with `ss -K`). Timing bounds are generous: nothing here is a latency claim.
"""

from __future__ import annotations

import asyncio
import getpass
import itertools
import json
import re
import shutil
import signal
import socket
import subprocess
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import harness
import pytest
import test_cli_livekit
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from test_cli_livekit import BOUND_S, asimov, robot

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: a user's environment for this test's room

WALK = ("walk", "--vx", "0.2", "--hold", "--json")
SECOND_US = 1_000_000


# ----------------------------------------------------------------- processes
def run_cli(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    """`asimov ARGS` to the end, with no terminal on stdin (as in a script)."""
    return subprocess.run(
        asimov(*args),
        env=env,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=BOUND_S,
        check=False,
    )


class CliProcess:
    """`asimov ARGS` running in the background; its stdout and stderr lines are read as they come.

    Used as a context manager: whatever happens in the block, the process is
    gone at its end (killed if it still runs).
    """

    def __init__(self, env: dict[str, str], *args: str) -> None:
        self.args = args
        self.process = subprocess.Popen(
            asimov(*args),
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            # SIGINT is ignored in processes started from a non-interactive shell.
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        self.stdout: list[str] = []
        self.stderr: list[str] = []
        self._changed = threading.Condition()
        self._readers = [
            threading.Thread(target=self._read, args=(self.process.stdout, self.stdout)),
            threading.Thread(target=self._read, args=(self.process.stderr, self.stderr)),
        ]
        for reader in self._readers:
            reader.start()

    def _read(self, pipe: IO[str], lines: list[str]) -> None:
        for line in pipe:
            with self._changed:
                lines.append(line)
                self._changed.notify_all()
        with self._changed:
            self._changed.notify_all()

    def wait_for_stdout(self, count: int, timeout: float = BOUND_S) -> None:
        """Wait until `count` lines are on stdout; fail if the process ends first."""
        with self._changed:
            done = self._changed.wait_for(
                lambda: len(self.stdout) >= count or self.process.poll() is not None, timeout
            )
        if len(self.stdout) < count:
            pytest.fail(
                f"{self.args} wrote {len(self.stdout)} of {count} lines "
                f"({'exited ' + str(self.process.returncode) if done else 'timed out'}): "
                f"{''.join(self.stderr)}"
            )

    def finish(self, timeout: float = BOUND_S) -> int:
        """Wait for the exit (bounded) and for all its output; the exit code."""
        try:
            code = self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{self.args} still runs after {timeout:g} s")
        for reader in self._readers:
            reader.join(10)
        return code

    @property
    def records(self) -> list[dict[str, Any]]:
        """Its stdout, one JSON object per line."""
        return [json.loads(line) for line in self.stdout]

    def __enter__(self) -> CliProcess:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(10)
        for reader in self._readers:
            reader.join(10)
        for pipe in (self.process.stdout, self.process.stderr):
            if pipe is not None:
                pipe.close()


@dataclass(frozen=True)
class Received:
    """One command as the robot recorded it: when it arrived, and the maker's decode."""

    received_us: int
    command: maker.CloudCommand

    @property
    def sequence(self) -> int:
        return self.command.sequence

    @property
    def kind(self) -> str:
        return self.command.WhichOneof("command") or ""

    @property
    def is_zero(self) -> bool:
        velocity = self.command.velocity
        return self.kind == "velocity" and velocity.vx == velocity.vy == velocity.vyaw == 0.0

    @property
    def is_motion(self) -> bool:
        return self.kind == "velocity" and not self.is_zero


def received(record: Path) -> list[Received]:
    """Every command the robot decoded so far, in the order it got them."""
    if not record.exists():
        return []
    lines = [json.loads(line) for line in record.read_text().splitlines()]
    return [
        Received(
            line["received_us"], maker.CloudCommand.FromString(bytes.fromhex(line["payload_hex"]))
        )
        for line in lines
    ]


def received_when(
    record: Path, done: Callable[[list[Received]], bool], timeout: float = 10.0
) -> list[Received]:
    """The record once `done` holds for it (a CLI may exit before the robot wrote its last)."""
    deadline = time.monotonic() + timeout
    while True:
        commands = received(record)
        if done(commands) or time.monotonic() > deadline:
            return commands
        time.sleep(0.05)


def ends_with_sequence(sequence: object) -> Callable[[list[Received]], bool]:
    return lambda commands: bool(commands) and commands[-1].sequence == sequence


def summary_of(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The closing `{"summary": ...}` object of a motion's NDJSON."""
    assert "summary" in records[-1], records[-1]
    summary = records[-1]["summary"]
    assert isinstance(summary, dict)
    return summary


def no_traceback(stderr: str) -> None:
    assert "Traceback" not in stderr, stderr


def now_us() -> int:
    return time.time_ns() // 1000


def same_command(line: dict[str, Any], command: Received) -> bool:
    """True when the robot's `command` is the one this NDJSON line of a motion says it sent."""
    return (line["sequence"], line["timestamp_us"]) == (
        command.sequence,
        command.command.timestamp_us,
    )


# -------------------------------------------------------------- the walk
def test_walk_sends_its_velocity_then_a_zero_and_says_so(
    env: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):
        result = run_cli(env, "walk", "--vx", "0.3", "--duration", "1", "--json")
        assert result.returncode == 0, result.stderr
        lines = [json.loads(line) for line in result.stdout.splitlines()]
        summary = summary_of(lines)
        commands = received_when(record, ends_with_sequence(summary["final_sequence"]))
    *sent, _ = lines
    assert summary["exit_code"] == 0 and summary["reason"] == "done"

    *motion, last = commands
    assert 3 <= len(motion) <= 11, len(motion)  # 10 at 10 Hz for 1 s, give or take
    for command in motion:
        velocity = command.command.velocity
        assert command.kind == "velocity"
        assert velocity.vx == pytest.approx(0.3) and velocity.vy == velocity.vyaw == 0.0
    assert last.is_zero
    sequences = [command.sequence for command in commands]
    assert all(a < b for a, b in itertools.pairwise(sequences)), sequences

    # The NDJSON is what reached the robot, command by command.
    assert len(sent) == len(commands)
    for line, command in zip(sent, commands, strict=True):
        assert same_command(line, command), (line, command)
        velocity = command.command.velocity
        assert (line["vx"], line["vy"], line["vyaw"]) == pytest.approx(
            (velocity.vx, velocity.vy, velocity.vyaw)
        )
        assert line["final"] is (command is last)
    assert summary["commands"] == len(motion)
    assert summary["final_sequence"] == last.sequence

    assert result.stderr.splitlines()[-1].startswith("walk: done after ")
    assert f"zero velocity sent (seq {last.sequence}" in result.stderr
    no_traceback(result.stderr)


@pytest.mark.parametrize(
    ("signum", "code"),
    [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)],
    ids=["SIGINT", "SIGTERM", "SIGHUP"],
)
def test_a_signal_during_walk_ends_it_with_a_zero(
    env: dict[str, str], tmp_path: Path, signum: signal.Signals, code: int
) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):
        with CliProcess(env, *WALK) as walk:
            walk.wait_for_stdout(3)
            walk.process.send_signal(signum)
            exit_code = walk.finish()
        summary = summary_of(walk.records)
        commands = received_when(record, ends_with_sequence(summary["final_sequence"]))
    stderr = "".join(walk.stderr)
    assert exit_code == code, stderr
    assert summary["exit_code"] == code and summary["reason"] == "interrupted"
    *motion, last = commands
    assert motion and all(command.is_motion for command in motion)
    assert last.is_zero and last.sequence == summary["final_sequence"]
    assert stderr.splitlines()[-1].startswith("walk: interrupted after ")
    assert f"zero velocity sent (seq {last.sequence}" in stderr
    no_traceback(stderr)


def room_identities(livekit: harness.LiveKitServer, room: str) -> list[str]:
    """Who is in `room`, as the server's room service says."""
    from livekit import api

    async def listing() -> list[str]:
        service = api.LiveKitAPI(
            livekit.url.replace("ws://", "http://", 1),
            livekit.api_key,
            livekit.api_secret,
            failover=False,
        )
        try:
            with warnings.catch_warnings():
                # PyJWT on the dev server's 6-byte secret, as in livekit_token.mint_token.
                warnings.filterwarnings("ignore", message="The HMAC key is")
                request = api.ListParticipantsRequest(room=room)
                answer = await service.room.list_participants(request)
        finally:
            await service.aclose()
        return [participant.identity for participant in answer.participants]

    return asyncio.run(listing())


def minted_identity() -> re.Pattern[str]:
    """The shape of the identity `asimov` gives itself (livekit_token.default_identity)."""
    user = getpass.getuser()
    host = socket.gethostname().split(".")[0]
    return re.compile(rf"asimov-{re.escape(user)}@{re.escape(host)}-[0-9a-f]{{6}}")


def test_stop_from_a_second_process_ends_the_walk_and_names_itself(
    env: dict[str, str], tmp_path: Path, livekit: harness.LiveKitServer
) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):
        with CliProcess(env, *WALK) as walk:
            walk.wait_for_stdout(3)
            present = room_identities(livekit, env["ASIMOV_ROOM"])
            stop = run_cli(env, "stop", "--json")
            walk_code = walk.finish()
        assert stop.returncode == 0, stop.stderr
        stopped = json.loads(stop.stdout)
        first_zero, second_zero = stopped["sequences"]
        commands = received_when(
            record, lambda cs: sum(c.sequence == second_zero and c.is_zero for c in cs) == 1
        )
    stderr = "".join(walk.stderr)
    assert walk_code == 4, stderr
    assert stopped["notice_sent"] is True
    (walk_identity,) = [identity for identity in present if identity != "asimov-sim"]

    # Who sent what: the walk's commands are the ones in its NDJSON.
    *lines, _ = walk.records
    summary = summary_of(walk.records)
    assert summary["exit_code"] == 4
    by_walk = [any(same_command(line, command) for line in lines) for command in commands]
    assert sum(by_walk) == len(lines), "every command the walk printed reached the robot"
    from_stop = [command for command, walks in zip(commands, by_walk, strict=True) if not walks]
    assert [command.sequence for command in from_stop] == [first_zero, second_zero]
    assert all(command.is_zero for command in from_stop)

    # The stop's first zero is newer than everything the walk sent before it.
    # "Before" by send time: two senders' packets may reach the robot in either
    # order. Equal is possible within one 10 ms tick of the clock the
    # cross-process rule counts in (codec.CommandEncoder).
    stop_zero, stop_second = from_stop
    sent_at = stop_zero.command.timestamp_us
    earlier = [line for line in lines if line["timestamp_us"] < sent_at]
    assert earlier and all(line["sequence"] <= first_zero for line in earlier), earlier
    # The walk stopped: it ends with its own zero, and none of its motion was
    # stamped long after the stop's zero (one may cross the notice in flight).
    assert lines[-1]["final"] is True and lines[-1]["vx"] == 0.0
    late = [
        line for line in lines if line["vx"] != 0.0 and line["timestamp_us"] > sent_at + SECOND_US
    ]
    assert not late, late
    # The last word at the robot is the stop's second zero, newer than all the walk sent.
    assert commands[-1] == stop_second
    assert all(line["sequence"] < second_zero for line in lines)

    # The user sees who stopped the walk: the stop process, by its room identity.
    no_traceback(stderr)
    last_line = stderr.splitlines()[-1]
    prefix = "asimov: error: stopped by "
    assert last_line.startswith(prefix), last_line
    stopper = last_line.removeprefix(prefix)
    assert stopper != walk_identity and stopper != "asimov-sim"
    assert minted_identity().fullmatch(stopper), f"{stopper!r} is not the stop's room identity"


# ------------------------------------------------------------ a dead link
def test_a_frozen_robot_gets_no_motion_a_second_after_its_last_frame(
    env: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "commands.ndjson"
    with (
        robot(env, "--record", str(record)) as sim,
        CliProcess(env, "tail", "telemetry", "--json", "--field", "timestamp_us") as tail,
        CliProcess(env, *WALK) as walk,
    ):
        walk.wait_for_stdout(3)
        tail.wait_for_stdout(3)
        frozen_us, frozen_at = now_us(), time.monotonic()
        sim.process.send_signal(signal.SIGSTOP)
        try:
            walk_code = walk.finish()
            walk_took = time.monotonic() - frozen_at
        finally:
            sim.process.send_signal(signal.SIGCONT)
        summary = summary_of(walk.records)
        # After SIGCONT the robot takes what was queued for it while it was frozen.
        commands = received_when(record, ends_with_sequence(summary["final_sequence"]))
        tail.process.send_signal(signal.SIGINT)
        tail.finish()
    stderr = "".join(walk.stderr)
    assert walk_code == 1, stderr
    assert walk_took < 10.0, f"walk took {walk_took:.1f} s to give up on a frozen robot"
    assert "stale" in stderr.splitlines()[-1], stderr
    no_traceback(stderr)

    frames = [json.loads(line) for line in tail.stdout if line.startswith("{")]
    before = [int(f["timestamp_us"]) for f in frames if int(f["received_us"]) < frozen_us]
    assert before, "the tail saw no frame before the freeze"
    limit_us = max(before) + SECOND_US
    *lines, _ = walk.records
    late = [line for line in lines if line["vx"] != 0.0 and int(line["timestamp_us"]) > limit_us]
    assert not late, f"motion sent more than 1 s after the last frame ({max(before)}): {late}"
    at_robot = [c for c in commands if c.is_motion and c.command.timestamp_us > limit_us]
    assert not at_robot, at_robot
    assert commands[-1].is_zero and commands[-1].sequence == summary["final_sequence"]


def signalling_sockets(pid: int) -> list[str]:
    """Local `ip:port` of `pid`'s TCP connections to the LiveKit server's signalling port."""
    listing = subprocess.run(
        ["ss", "-Htnp", "state", "established", f"( dport = :{harness.PORT} )"],
        capture_output=True,
        text=True,
        check=True,
        timeout=10,
    )
    return [line.split()[2] for line in listing.stdout.splitlines() if f"pid={pid}," in line]


def cut_signalling(pid: int) -> None:
    """Destroy `pid`'s signalling connection (`ss -K`): the SDK reconnects, the media path stays.

    Skips the test where the kernel cannot destroy sockets.
    """
    sockets = signalling_sockets(pid)
    assert sockets, f"process {pid} has no connection to the server"
    for address in sockets:
        port = address.rsplit(":", 1)[1]
        subprocess.run(
            ["ss", "-K", "-tn", "state", "established", f"( sport = :{port} )"],
            capture_output=True,
            check=False,
            timeout=10,
        )
    if set(signalling_sockets(pid)) & set(sockets):
        pytest.skip("this kernel cannot destroy sockets (`ss -K` needs CONFIG_INET_DIAG_DESTROY)")


@pytest.mark.skipif(shutil.which("ss") is None, reason="needs `ss` (iproute2)")
def test_walk_does_not_resume_after_the_sdk_reconnects(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):
        with CliProcess(env, *WALK) as walk:
            walk.wait_for_stdout(3)
            cut_us = now_us()
            cut_signalling(walk.process.pid)
            walk_code = walk.finish()
        summary = summary_of(walk.records)
        final = summary["final_sequence"]
        # With no final zero sent, give a late packet a moment to show up before reading.
        commands = received_when(record, ends_with_sequence(final), 3.0 if final else 0.5)
    stderr = "".join(walk.stderr)
    assert walk_code == 1, stderr
    # It was a reconnect that ended the walk (the SDK's `reconnecting` event), not staleness.
    assert "reconnecting" in summary["reason"], summary
    no_traceback(stderr)

    # No motion after the link broke: one velocity may have gone out before the
    # walk heard of it, none later; and none the SDK held and delivered once back.
    *lines, _ = walk.records
    late = [
        line for line in lines if line["vx"] != 0.0 and line["timestamp_us"] > cut_us + SECOND_US
    ]
    assert not late, late
    for command in commands:
        if command.is_motion:
            assert command.command.timestamp_us < cut_us + SECOND_US, command
            assert command.received_us - command.command.timestamp_us < SECOND_US, command
    # The final zero reached the robot, or the user was told it did not: it could not be
    # sent, or it was sent but the robot (silent after a slow resume) never confirmed it.
    if not commands[-1].is_zero:
        if summary["final_error"] is not None:
            assert "zero velocity NOT delivered" in stderr, stderr
        else:
            assert summary["final_confirmed"] is False, summary
            assert "not confirmed by the robot" in stderr, stderr


# ------------------------------------------------------------------ modes
def test_stand_from_damp_sends_one_stand_and_waits_for_the_ramp(
    env: dict[str, str], tmp_path: Path
) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--start-mode", "DAMP", "--record", str(record)):
        result = run_cli(env, "stand", "--json")
        time.sleep(0.3)  # anything sent after the STAND would have arrived by now
    assert result.returncode == 0, result.stderr
    answer = json.loads(result.stdout)
    assert answer["sent"] == "MODE_STAND"
    assert answer["mode_before"] == "DAMP" and answer["mode"] == "STAND"
    settled = answer["settled_after_s"]
    assert isinstance(settled, int | float) and 0.0 <= settled <= 10.0, answer
    (command,) = received(record)
    assert command.kind == "mode" and command.command.mode.mode == maker.MODE_STAND
    assert command.sequence == answer["sequence"]
    no_traceback(result.stderr)


def test_damp_needs_confirmation_then_sends_damp_twice(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--record", str(record)):  # standing
        refused = run_cli(env, "damp")
        time.sleep(0.3)
        after_refusal = received(record)
        result = run_cli(env, "damp", "--yes", "--json")
        commands = received_when(record, lambda cs: len(cs) >= 2)
    assert refused.returncode == 2, refused.stderr
    assert refused.stdout == ""
    (line,) = refused.stderr.splitlines()
    assert line.startswith("asimov: error: ") and "--yes" in line, line
    assert after_refusal == []

    assert result.returncode == 0, result.stderr
    answer = json.loads(result.stdout)
    assert answer["sent"] == "MODE_DAMP" and answer["mode"] == "DAMP"
    assert answer["mode_before"] == "STAND"
    # The room may hold another asimov client: the stop notice, then a second DAMP
    # over any trajectory packet that was in flight (motion/damp.py).
    assert answer["notice_sent"] is True
    assert [(c.kind, c.command.mode.mode) for c in commands] == [("mode", maker.MODE_DAMP)] * 2
    assert [c.sequence for c in commands] == answer["sequences"]
    assert answer["sequence"] == answer["sequences"][0]


REFUSED_WALKS = [
    (("--vx", "0.9"), 2, "soft limit"),
    (("--vx", "nan"), 2, "finite"),
    (("--vyaw", "inf"), 2, "finite"),
    (("--vx", "0.5", "--max-vx", "2.5"), 2, "--max-vx"),
    (("--vx", "0.2", "--rate", "500"), 2, "--rate"),
    (("--vx", "0.2"), 3, "asimov stand"),  # the robot is in DAMP
]


def test_a_refused_walk_sends_nothing_at_all(env: dict[str, str], tmp_path: Path) -> None:
    record = tmp_path / "commands.ndjson"
    with robot(env, "--start-mode", "DAMP", "--record", str(record)):
        results = [run_cli(env, "walk", *args) for args, _, _ in REFUSED_WALKS]
        time.sleep(0.3)
        before = received(record)
        # The record does capture what is sent: one STAND, and nothing before it.
        stood = run_cli(env, "stand", "--no-wait")
        after = received_when(record, lambda cs: len(cs) >= 1)
    for (args, code, says), result in zip(REFUSED_WALKS, results, strict=True):
        assert result.returncode == code, (args, result.stderr)
        (line,) = result.stderr.splitlines()
        assert line.startswith("asimov: error: ") and says in line, (args, line)
        assert result.stdout == ""
    assert before == []
    assert stood.returncode == 0, stood.stderr
    assert [command.kind for command in after] == ["mode"]
