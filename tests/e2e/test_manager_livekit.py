"""An owner's way in: `asimov sim --manager` as the robot's manager, over a real livekit-server.

The clients here have no LiveKit URL, key or room: only the manager's address
and a credential, as an Asimov owner does. The simulator's manager answers a
loopback SFU URL (`ws://localhost:7880`), as a real one does on the robot, so
every join below also proves the loopback rewrite (the SFU is reached at the
manager's host, 10.77.0.1). What the robot received is read from its
`--record` log; who was given a token, from its `manager:` lines.
"""

from __future__ import annotations

import contextlib
import json
import subprocess
import threading
import time
import warnings
from pathlib import Path
from typing import IO

import harness
import pytest
import test_cli_livekit
from test_cli_livekit import BOUND_S, Robot, asimov, robot, run

pytestmark = pytest.mark.livekit
env = test_cli_livekit.env  # the fixture: the sim's environment (it holds the server's key)

MANAGER_PORT = 7890
MANAGER = f"http://{harness.SERVER_IP}:{MANAGER_PORT}"
CONTROL = "ctl-credential-for-tests"
OBSERVE = "obs-credential-for-tests"


def owner_env(env: dict[str, str], tmp_path: Path) -> dict[str, str]:
    """What an owner's shell has: no LiveKit settings, and saved robots of its own."""
    home = tmp_path / "menlo"
    home.mkdir(mode=0o700, exist_ok=True)
    keep = {k: v for k, v in env.items() if not k.startswith(("LIVEKIT_", "ASIMOV_ROOM"))}
    return keep | {"MENLO_HOME": str(home)}


def managed_robot(
    env: dict[str, str], tmp_path: Path, *extra: str
) -> contextlib.AbstractContextManager[Robot]:
    record = tmp_path / "received.ndjson"
    return robot(
        env,
        "--manager",
        f"{harness.SERVER_IP}:{MANAGER_PORT}",
        "--control-credential",
        CONTROL,
        "--observe-credential",
        OBSERVE,
        "--record",
        str(record),
        *extra,
    )


def add_robot(
    owner: dict[str, str], name: str, *extra: str, credential: str = CONTROL
) -> subprocess.CompletedProcess[str]:
    """`asimov robots add NAME` through the simulated manager, in mode livekit."""
    return run(
        owner,
        "robots",
        "add",
        name,
        "--mode",
        "livekit",
        "--manager",
        MANAGER,
        "--credential",
        credential,
        *extra,
    )


def received(tmp_path: Path) -> list[dict[str, object]]:
    record = tmp_path / "received.ndjson"
    if not record.exists():
        return []
    return [json.loads(line) for line in record.read_text().splitlines()]


def mints(sim: Robot) -> list[str]:
    return [line for line in sim.stderr if line.startswith("manager: minted")]


def test_an_owner_signs_in_through_the_manager(
    env: dict[str, str], room_name: str, tmp_path: Path
) -> None:
    owner = owner_env(env, tmp_path)
    with managed_robot(env, tmp_path) as sim:
        # By flags, at the most verbose: neither the credential nor a token is printed.
        by_flags = run(
            owner,
            "-vv",
            "--manager",
            MANAGER,
            "--credential",
            CONTROL,
            "tail",
            "telemetry",
            "--once",
            "--json",
        )
        assert by_flags.returncode == 0, by_flags.stderr
        assert json.loads(by_flags.stdout)["sequence"] > 0
        assert CONTROL not in by_flags.stderr and "eyJ" not in by_flags.stderr

        # By the environment.
        menlo_env = owner | {"MENLO_MANAGER_URL": MANAGER, "MENLO_CREDENTIAL": CONTROL}
        by_env = run(menlo_env, "tail", "telemetry", "--once", "--json")
        assert by_env.returncode == 0, by_env.stderr
        half = run(owner | {"MENLO_MANAGER_URL": MANAGER}, "tail", "telemetry", "--once")
        assert half.returncode == 2 and "MENLO_CREDENTIAL" in half.stderr

        # A saved robot: saved once, then nothing typed again (it is the only one).
        added = add_robot(owner, "lab", "--no-check")
        assert added.returncode == 0, added.stderr
        store = Path(owner["MENLO_HOME"], "robots.toml")
        assert oct(store.stat().st_mode & 0o777) == "0o600"
        saved = run(owner, "stand")
        assert saved.returncode == 0, saved.stderr
        assert any(line["mode_after"] == "STAND" for line in received(tmp_path))
        named = run(owner, "--robot", "lab", "tail", "telemetry", "--once", "--json")
        assert named.returncode == 0, named.stderr
        listed = run(owner, "robots", "--json")  # the room the manager answered is kept
        assert json.loads(listed.stdout)[0]["room"] == room_name, listed.stdout

        # Saving checks the robot live: a token, the room, a first state.
        checked = add_robot(owner, "lab2")
        assert checked.returncode == 0 and "first state" in checked.stderr, checked.stderr
        failed = add_robot(owner, "lab3", credential="wrong-one")
        assert failed.returncode == 1 and "nothing was saved" in failed.stderr, failed.stderr
        assert "lab3" not in store.read_text() and "wrong-one" not in failed.stderr

        # A refused credential and a dead manager: one line each, naming the manager.
        refused = run(
            owner, "--manager", MANAGER, "--credential", "wrong-one", "tail", "telemetry", "--once"
        )
        assert refused.returncode == 1
        assert MANAGER in refused.stderr and "wrong-one" not in refused.stderr
        assert len(refused.stderr.strip().splitlines()) == 1, refused.stderr
        dead = f"http://{harness.SERVER_IP}:7998"  # nothing listens there
        unreachable = run(
            owner, "--manager", dead, "--credential", CONTROL, "tail", "telemetry", "--once"
        )
        assert unreachable.returncode == 1
        assert dead in unreachable.stderr and CONTROL not in unreachable.stderr

        # Observe: it watches; a command verb is refused with nothing sent.
        before = len(received(tmp_path))
        watch = run(
            owner,
            "--manager",
            MANAGER,
            "--credential",
            OBSERVE,
            "tail",
            "telemetry",
            "--once",
            "--json",
        )
        assert watch.returncode == 0, watch.stderr
        drive = run(
            owner,
            "--manager",
            MANAGER,
            "--credential",
            OBSERVE,
            "walk",
            "--vx",
            "0.1",
            "--duration",
            "1",
        )
        assert drive.returncode == 3
        assert "observe" in drive.stderr and len(drive.stderr.strip().splitlines()) == 1
        time.sleep(1.0)
        assert len(received(tmp_path)) == before, "an observe session sent something"
        assert any("observe token" in line for line in mints(sim))


def test_two_sessions_on_one_credential_do_not_evict_each_other(
    env: dict[str, str], tmp_path: Path
) -> None:
    owner = owner_env(env, tmp_path) | {"MENLO_MANAGER_URL": MANAGER, "MENLO_CREDENTIAL": CONTROL}
    with managed_robot(env, tmp_path):
        tail = subprocess.Popen(
            asimov("tail", "telemetry", "--json", "--field", "sequence"),
            env=owner,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            assert tail.stdout is not None
            json.loads(tail.stdout.readline())
            stop = run(owner, "stop")
            assert stop.returncode == 0, stop.stderr
            # Still in the room after the other session came and went: frames keep coming.
            later = [json.loads(tail.stdout.readline())["sequence"] for _ in range(15)]
            assert later == sorted(later)
            assert tail.poll() is None
        finally:
            tail.terminate()
            tail.communicate(timeout=BOUND_S)


def test_a_lost_link_joins_again_with_a_fresh_token(
    env: dict[str, str], livekit: harness.LiveKitServer, room_name: str, tmp_path: Path
) -> None:
    owner = owner_env(env, tmp_path)
    label = "rejoin-test"
    with managed_robot(env, tmp_path, "--token-ttl", "2") as sim:
        tail = subprocess.Popen(
            asimov(
                "-v",
                "--manager",
                MANAGER,
                "--credential",
                CONTROL,
                "--label",
                label,
                "--rejoin-timeout",
                "20",
                "tail",
                "telemetry",
                "--json",
                "--field",
                "sequence",
            ),
            env=owner,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        lines = Lines(tail)
        try:
            lines.wait_for(1)
            identity = _identity_of(sim, label)
            time.sleep(3.0)  # the first token has expired: only a fresh one can join
            before = lines.sequences()
            _remove_participant(livekit, room_name, identity)
            deadline = time.monotonic() + BOUND_S
            while len([m for m in mints(sim) if identity in m]) < 2:
                assert time.monotonic() < deadline, "".join(sim.stderr)
                assert tail.poll() is None
                time.sleep(0.1)
            # Frames the robot sent after the kick reach this session again.
            lines.wait_for(len(before) + 20)
            assert max(lines.sequences()) > max(before) + 20 and tail.poll() is None
        finally:
            tail.terminate()
            tail.wait(timeout=BOUND_S)
            lines.join()
        # Told once it is back: the same identity, so the same session in the room.
        assert f"joined room {room_name} again as {identity}" in lines.stderr(), lines.stderr()


class Lines:
    """A running command's stdout lines and stderr, read as they come (by threads)."""

    def __init__(self, process: subprocess.Popen[str]) -> None:
        self._process = process
        self._out: list[str] = []
        self._err: list[str] = []
        self._threads = [
            threading.Thread(target=self._read, args=(process.stdout, self._out), daemon=True),
            threading.Thread(target=self._read, args=(process.stderr, self._err), daemon=True),
        ]
        for thread in self._threads:
            thread.start()

    @staticmethod
    def _read(stream: IO[str] | None, into: list[str]) -> None:
        assert stream is not None
        for line in stream:
            into.append(line)

    def wait_for(self, count: int) -> None:
        deadline = time.monotonic() + BOUND_S
        while len(self._out) < count:
            assert time.monotonic() < deadline, self.stderr()
            time.sleep(0.05)

    def sequences(self) -> list[int]:
        return [int(json.loads(line)["sequence"]) for line in list(self._out)]

    def stderr(self) -> str:
        return "".join(self._err)

    def join(self) -> None:
        for thread in self._threads:
            thread.join(timeout=BOUND_S)
        for stream in (self._process.stdout, self._process.stderr):
            if stream is not None:
                stream.close()


def _identity_of(sim: Robot, label: str) -> str:
    deadline = time.monotonic() + BOUND_S
    while time.monotonic() < deadline:
        for line in mints(sim):
            if label in line:
                return line.rsplit(" ", 1)[-1].strip()
        time.sleep(0.05)
    raise AssertionError(f"no token minted for {label}: {''.join(sim.stderr)}")


def _remove_participant(livekit: harness.LiveKitServer, room: str, identity: str) -> None:
    """Kick `identity` out of `room` through the server API, as an admin would."""
    import asyncio

    from livekit import api

    async def kick() -> None:
        http_url = livekit.url.replace("ws://", "http://")
        async with api.LiveKitAPI(http_url, livekit.api_key, livekit.api_secret) as lk:
            await lk.room.remove_participant(
                api.RoomParticipantIdentity(room=room, identity=identity)
            )

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="The HMAC key is")  # --dev's 6-byte secret
        asyncio.run(kick())


def test_an_observe_credential_gets_a_view_only_dashboard(
    env: dict[str, str], tmp_path: Path
) -> None:
    from test_dashboard_livekit import Dashboard

    owner = owner_env(env, tmp_path)
    with (
        managed_robot(env, tmp_path),
        Dashboard(owner, "--manager", MANAGER, "--credential", OBSERVE) as dashboard,
    ):
        dashboard.wait_for(" VIEW ONLY ")
        dashboard.wait_for(" FRESH ")
        dashboard.hold(b"w", 0.8)
        dashboard.press(b" ")
        time.sleep(0.7)
        assert received(tmp_path) == [], dashboard.tail()
