"""Fixtures for tests against a real livekit-server (marker `livekit`).

One server per test session, in a private network namespace (see harness.py);
this pytest process joins the namespace before the LiveKit SDK starts, so the
tests talk to the server in-process. Each test gets a fresh room name.

When no server can be had the tests are skipped with the reason, except under
CI=true, where that is a failure: CI must run them.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator

import harness
import pytest

from asimov_cli.transports.process_exit import exit_process, native_runtime_started

_rooms = itertools.count(1)


def _unavailable(reason: str) -> None:
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"CI=true but no livekit-server can be started: {reason}", pytrace=False)
    pytest.skip(f"livekit tests skipped: {reason}")


_binary: dict[str, str | harness.HarnessUnavailable] = {}
_exit_status: list[int] = []


def pytest_collection_finish(session: pytest.Session) -> None:
    """Find (or build) the server binary once, outside any test's timeout.

    A cold build takes minutes; done in the fixture it would count against the
    first test's pytest-timeout.
    """
    if not any(item.get_closest_marker("livekit") for item in session.items):
        return
    try:
        harness.check_prerequisites()
        _binary["path"] = harness.server_binary()
    except harness.HarnessUnavailable as exc:
        _binary["error"] = exc


@pytest.fixture(scope="session")
def livekit_server() -> Iterator[harness.LiveKitServer]:
    """A running server in a namespace that this process has entered."""
    found = _binary.get("path") or _binary.get("error")
    try:
        if isinstance(found, harness.HarnessUnavailable):
            raise found
        with harness.livekit_server(binary=found) as server:
            server.enter()
            yield server
    except harness.HarnessUnavailable as exc:
        _unavailable(str(exc))


@pytest.fixture
def livekit(livekit_server: harness.LiveKitServer) -> Iterator[harness.LiveKitServer]:
    """The session's server, checked after each test: no SDK thread may have left the namespace."""
    yield livekit_server
    livekit_server.check_threads()


@pytest.fixture
def room_name(request: pytest.FixtureRequest) -> str:
    """A room of this test's own."""
    return f"{request.node.name[:40]}-{next(_rooms)}"


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    _exit_status.append(int(exitstatus))


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config: pytest.Config) -> None:
    """Leave with pytest's status before the interpreter's teardown, once the SDK has run here.

    The SDK's native threads can call back into a finalizing interpreter and
    abort the process (see asimov_cli/transports/process_exit.py); this
    process ran the SDK in-process, so it skips that teardown as the CLI does.
    """
    if native_runtime_started() and _exit_status:
        harness.cleanup_at_exit()
        exit_process(_exit_status[-1])
