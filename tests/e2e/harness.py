"""A real livekit-server in a private network namespace, for the e2e tests and the benchmarks.

libwebrtc ignores loopback interfaces, and no test may send traffic to the
machine's own external address, so the server and every client live in a
namespace of their own: a veth pair (10.77.0.1 <-> 10.77.0.2), no default
route, nothing leaves it. Usage:

    with harness.livekit_server() as server:    # root, `ip`, and scripts/livekit-server
        server.enter()                           # this process's main thread joins the netns
        token = mint_token(server.api_key, server.api_secret, "room", "me")
        ... connect to server.url ...

`enter()` must run before the LiveKit SDK starts its native threads (they
inherit the namespace of the thread that creates them); it refuses otherwise.
Subprocesses started after `enter()` inherit the namespace too; without it use
`server.netns.command([...])`. Everything is torn down on exit, on error, and
at interpreter exit; namespaces left by a killed run are removed on the next.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SERVER_SCRIPT = REPO / "scripts" / "livekit-server"
SERVER_IP = "10.77.0.1"
CLIENT_IP = "10.77.0.2"
PORT = 7880
API_KEY = "devkey"  # the keys `livekit-server --dev` accepts
API_SECRET = "secret"
NETNS_PREFIX = "asimov-e2e-"
CLONE_NEWNET = 0x40000000
HOW_TO_ENABLE = (
    "run as root on Linux with iproute2 (`ip netns`) and either Go on PATH "
    "(scripts/livekit-server builds livekit-server v1.13.5 once) or ASIMOV_LIVEKIT_SERVER "
    "pointing at a livekit-server binary"
)


class HarnessUnavailable(RuntimeError):
    """No server can be had on this machine; the message says why and how to enable it."""


def _run(argv: list[str], timeout: float = 20.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout, check=False)


def check_prerequisites() -> None:
    """Raise HarnessUnavailable unless namespaces can be made here."""
    if not sys.platform.startswith("linux"):
        raise HarnessUnavailable(f"network namespaces need Linux; {HOW_TO_ENABLE}")
    if os.geteuid() != 0:
        raise HarnessUnavailable(f"making a network namespace needs root; {HOW_TO_ENABLE}")
    if shutil.which("ip") is None:
        raise HarnessUnavailable(f"`ip` (iproute2) is not on PATH; {HOW_TO_ENABLE}")


def server_binary(timeout: float = 900.0) -> str:
    """The livekit-server binary path from scripts/livekit-server (which may build it)."""
    try:
        done = _run([str(SERVER_SCRIPT)], timeout=timeout)
    except subprocess.TimeoutExpired:
        raise HarnessUnavailable(f"{SERVER_SCRIPT} took over {timeout:g} s") from None
    path = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""
    if done.returncode != 0 or not path:
        raise HarnessUnavailable(f"{done.stderr.strip()} ({HOW_TO_ENABLE})")
    return path


# ------------------------------------------------------------------ namespace
@dataclass
class NetNamespace:
    """A private network namespace with a veth pair and no route out."""

    name: str
    created: bool = False

    @classmethod
    def fresh(cls) -> NetNamespace:
        """A namespace named after this process, so leftovers can be traced and swept."""
        return cls(f"{NETNS_PREFIX}{os.getpid()}-{time.monotonic_ns() % 1_000_000}")

    @property
    def path(self) -> str:
        """Where `ip netns` mounts it."""
        return f"/run/netns/{self.name}"

    def command(self, argv: list[str]) -> list[str]:
        """`argv` prefixed to run inside this namespace."""
        return ["ip", "netns", "exec", self.name, *argv]

    def create(self) -> None:
        """Make the namespace: lo up, v0=10.77.0.1/24 and v1=10.77.0.2/24 up."""
        steps = [
            ["ip", "netns", "add", self.name],
            self.command(["ip", "link", "add", "v0", "type", "veth", "peer", "name", "v1"]),
            self.command(["ip", "addr", "add", f"{SERVER_IP}/24", "dev", "v0"]),
            self.command(["ip", "addr", "add", f"{CLIENT_IP}/24", "dev", "v1"]),
            self.command(["ip", "link", "set", "lo", "up"]),
            self.command(["ip", "link", "set", "v0", "up"]),
            self.command(["ip", "link", "set", "v1", "up"]),
        ]
        for argv in steps:
            done = _run(argv)
            if done.returncode != 0:
                self.delete()
                raise HarnessUnavailable(
                    f"`{' '.join(argv)}` failed: {done.stderr.strip()} ({HOW_TO_ENABLE})"
                )
            self.created = True

    def delete(self) -> None:
        """Kill whatever still runs inside, then remove the namespace."""
        if not os.path.exists(self.path):
            return
        _kill_pids_in(self.name)
        _run(["ip", "netns", "del", self.name])


def _kill_pids_in(name: str) -> None:
    done = _run(["ip", "netns", "pids", name])
    for pid in done.stdout.split():
        if int(pid) != os.getpid():
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pid), signal.SIGKILL)


def sweep_stale_namespaces() -> None:
    """Remove namespaces of earlier runs whose process is gone (a killed pytest)."""
    done = _run(["ip", "netns", "list"])
    for line in done.stdout.splitlines():
        match = re.match(rf"({re.escape(NETNS_PREFIX)}(\d+)-\d+)", line)
        if match is None or _alive(int(match.group(2))):
            continue
        NetNamespace(match.group(1)).delete()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _setns(path: str) -> None:
    libc = ctypes.CDLL(None, use_errno=True)
    fd = os.open(path, os.O_RDONLY)
    try:
        if libc.setns(fd, CLONE_NEWNET) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"setns({path}): {os.strerror(err)}")
    finally:
        os.close(fd)


def _http_ok_inside(netns: NetNamespace, host: str, port: int) -> bool:
    """GET http://host:port/ from a short-lived thread that joins the namespace alone."""
    result: list[bool] = []

    def probe() -> None:
        try:
            _setns(netns.path)
            with socket.create_connection((host, port), timeout=1.0) as conn:
                conn.sendall(f"GET / HTTP/1.0\r\nHost: {host}\r\n\r\n".encode())
                result.append(conn.recv(64).startswith(b"HTTP/1."))
        except OSError:
            result.append(False)

    thread = threading.Thread(target=probe, name="netns-probe", daemon=True)
    thread.start()
    thread.join(5.0)
    return bool(result and result[0])


# --------------------------------------------------------------------- server
def _livekit_ffi_started() -> bool:
    module = sys.modules.get("livekit.rtc._ffi_client")
    return module is not None and getattr(module.FfiClient, "_instance", None) is not None


def _thread_netns() -> dict[int, int]:
    """Every thread of this process and the inode of the network namespace it is in."""
    inodes: dict[int, int] = {}
    for tid in os.listdir("/proc/self/task"):
        with contextlib.suppress(FileNotFoundError):
            inodes[int(tid)] = os.stat(f"/proc/self/task/{tid}/ns/net").st_ino
    return inodes


@dataclass
class LiveKitServer:
    """A running `livekit-server --dev` inside `netns`, reachable at `url` from inside it."""

    binary: str
    netns: NetNamespace
    log_path: Path
    process: subprocess.Popen[bytes] | None = None
    api_key: str = API_KEY
    api_secret: str = API_SECRET
    url: str = f"ws://{SERVER_IP}:{PORT}"
    dead_url: str = f"ws://{SERVER_IP}:7999"  # inside the namespace, nothing listens there
    _home_netns: int | None = None
    _threads_before: set[int] = field(default_factory=set)

    def room_options(self, room: str) -> list[str]:
        """`asimov`'s options that join `room` on this server with its API key."""
        return ["--url", self.url, "--api-key", self.api_key, "--api-secret", self.api_secret,
                "--room", room]  # fmt: skip

    def start(self, ready_timeout: float = 30.0) -> None:
        """Start the server and wait until GET / answers from inside the namespace."""
        argv = self.netns.command(
            [self.binary, "--dev", "--bind", SERVER_IP, "--node-ip", SERVER_IP]
        )
        with open(self.log_path, "wb") as log:
            # Its own process group, so stop() reaches it and anything it forks.
            self.process = subprocess.Popen(
                argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
        deadline = time.monotonic() + ready_timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise HarnessUnavailable(f"livekit-server exited early:\n{self.log_tail()}")
            if _http_ok_inside(self.netns, SERVER_IP, PORT):
                return
            time.sleep(0.2)
        raise HarnessUnavailable(
            f"livekit-server did not answer within {ready_timeout:g} s:\n{self.log_tail()}"
        )

    def log_tail(self, lines: int = 20) -> str:
        """The last lines of the server's log, for failure messages."""
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return "(no log)"

    def stop(self) -> None:
        """Terminate the server's process group (then kill it if it lingers)."""
        process, self.process = self.process, None
        if process is None or process.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(5.0)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(5.0)

    # ----------------------------------------------------- in-process clients
    def enter(self) -> None:
        """Move this process's main thread into the namespace, before the SDK starts.

        Threads made afterwards (the SDK's native runtime among them) inherit
        it. If the SDK already runs, its threads are elsewhere: refuse, rather
        than let them send to 10.77.0.1 through the host's routes.
        """
        if threading.current_thread() is not threading.main_thread():
            raise HarnessUnavailable("enter() must be called on the main thread")
        target = os.stat(self.netns.path).st_ino
        if os.stat("/proc/thread-self/ns/net").st_ino == target:
            return
        if _livekit_ffi_started():
            raise HarnessUnavailable(
                "the LiveKit SDK was started before the e2e harness could move this process "
                "into its network namespace; run the livekit tests in a pytest process of "
                "their own (pytest tests/e2e -m livekit)"
            )
        self._home_netns = os.open("/proc/thread-self/ns/net", os.O_RDONLY)
        self._threads_before = set(_thread_netns())
        _setns(self.netns.path)

    def check_threads(self) -> None:
        """Raise if a thread made since enter() is outside the namespace."""
        target = os.stat(self.netns.path).st_ino
        outside = [
            tid
            for tid, inode in _thread_netns().items()
            if tid not in self._threads_before and inode != target
        ]
        if outside:
            raise AssertionError(f"threads {outside} are outside netns {self.netns.name}")

    def leave(self) -> None:
        """Return the main thread to the namespace it came from."""
        fd, self._home_netns = self._home_netns, None
        if fd is None:
            return
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.setns(fd, CLONE_NEWNET)
        finally:
            os.close(fd)


_live: list[tuple[LiveKitServer, NetNamespace]] = []


@atexit.register
def cleanup_at_exit() -> None:
    """Stop every server and delete every namespace this process still has."""
    while _live:
        server, netns = _live.pop()
        server.stop()
        netns.delete()


def cli_env() -> dict[str, str]:
    """This process's environment for an `asimov` child: no LiveKit or saved-robot settings.

    Nothing of the user's own (LIVEKIT_*, MENLO_*, saved robots) chooses the robot;
    output without colour.
    """
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LIVEKIT_", "MENLO_"))}
    return env | {"NO_COLOR": "1", "MENLO_HOME": "/nonexistent-menlo-home"}


@contextlib.contextmanager
def livekit_server(
    binary: str | None = None, ready_timeout: float = 30.0
) -> Iterator[LiveKitServer]:
    """A fresh namespace with a server in it; both are gone when the block ends."""
    check_prerequisites()
    binary = binary or server_binary()
    sweep_stale_namespaces()
    netns = NetNamespace.fresh()
    log_dir = Path(tempfile.mkdtemp(prefix="asimov-livekit-"))
    server = LiveKitServer(binary=binary, netns=netns, log_path=log_dir / "server.log")
    entry = (server, netns)
    _live.append(entry)
    try:
        netns.create()
        server.start(ready_timeout)
        yield server
    finally:
        server.leave()
        server.stop()
        netns.delete()
        if entry in _live:
            _live.remove(entry)
        shutil.rmtree(log_dir, ignore_errors=True)
