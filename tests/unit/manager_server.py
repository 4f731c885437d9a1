"""A fake robot manager: a real HTTP server on 127.0.0.1 that records what it was sent.

Import as `import manager_server` from tests in this folder (pytest puts it on the path).

Each test sets `reply` to say what the server answers; `hang` makes it accept a request
and never answer (until the server stops).
"""

from __future__ import annotations

import base64
import json
import socket
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

CREDENTIAL = "cred-Zq7xK2pL9mW4vB8n"  # a test secret: checked for in every message and log


def b64url(data: dict[str, Any]) -> str:
    """`data` as JSON in unpadded base64url, a JWT part."""
    return base64.urlsafe_b64encode(json.dumps(data).encode()).rstrip(b"=").decode()


def jwt(video: dict[str, Any], identity: str = "sdk-c1-lab") -> str:
    """An unsigned JWT-shaped LiveKit token with these video grants."""
    return (
        f"{b64url({'alg': 'HS256', 'typ': 'JWT'})}.{b64url({'sub': identity, 'video': video})}.c2ln"
    )


CONTROL_TOKEN = jwt({"roomJoin": True, "room": "robot-menlo-0001", "canPublishData": True})
OBSERVE_TOKEN = jwt({"roomJoin": True, "room": "robot-menlo-0001", "canPublishData": False})


def grant_answer(**fields: Any) -> dict[str, Any]:
    """A manager's usual answer, with `fields` changed (a value of None drops the key)."""
    answer: dict[str, Any] = {
        "url": "ws://10.0.0.9:7880",
        "room": "robot-menlo-0001",
        "token": CONTROL_TOKEN,
        "identity": "sdk-c1-lab",
        "role": "control",
    }
    answer.update(fields)
    return {key: value for key, value in answer.items() if value is not None}


@dataclass(frozen=True)
class Recorded:
    """One request as the server saw it."""

    method: str
    path: str
    headers: dict[str, str]  # names lowercased
    body: bytes

    def json(self) -> Any:
        return json.loads(self.body)


@dataclass
class Answer:
    """What the server sends back."""

    status: int = 200
    body: bytes = b""
    headers: dict[str, str] = field(default_factory=lambda: {"Content-Type": "application/json"})
    hang: bool = False  # accept, read, never answer


def json_answer(data: Any, status: int = 200) -> Answer:
    return Answer(status=status, body=json.dumps(data).encode())


class FakeManager:
    """The server; `url` is its base URL, `requests` what it received, in order."""

    def __init__(self) -> None:
        self.requests: list[Recorded] = []
        self.reply: Callable[[Recorded], Answer] = lambda _: json_answer(grant_answer())
        self.released = threading.Event()
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), _handler_for(self))
        self._server.daemon_threads = True
        self._thread = threading.Thread(
            target=self._server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self._server.server_address[1]}"

    def answer(self, answer: Answer) -> None:
        """Answer every request with `answer`."""
        self.reply = lambda _: answer

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self.released.set()
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=10)


def _handler_for(fake: FakeManager) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        def _serve(self) -> None:
            length = int(self.headers.get("Content-Length") or 0)
            recorded = Recorded(
                method=self.command,
                path=self.path,
                headers={name.lower(): value for name, value in self.headers.items()},
                body=self.rfile.read(length),
            )
            fake.requests.append(recorded)
            answer = fake.reply(recorded)
            if answer.hang:
                fake.released.wait(timeout=30)
                self.close_connection = True
                return
            self.send_response(answer.status)
            for name, value in answer.headers.items():
                self.send_header(name, value)
            self.send_header("Content-Length", str(len(answer.body)))
            self.end_headers()
            self.wfile.write(answer.body)

        do_POST = do_GET = _serve

        def log_message(self, format: str, *args: Any) -> None:
            pass  # keep the test output clean

    return Handler


@contextmanager
def running_manager() -> Iterator[FakeManager]:
    fake = FakeManager()
    fake.start()
    try:
        yield fake
    finally:
        fake.stop()


def closed_port() -> int:
    """A port on 127.0.0.1 that nothing listens on (it was bound, then closed)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
    return port
