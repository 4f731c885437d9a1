"""Joining a LiveKit room with a bounded wait, and turning the SDK's failures into clear errors."""

from __future__ import annotations

import contextlib
import logging
import re

from livekit import rtc

from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import AuthError, LinkError, ServerUnreachable

TELEMETRY_TRACK = "telemetry"
COMMANDS_TOPIC = "commands"
SYSTEM_TOPIC = "system"

# The SDK's connect error quotes the whole token; never repeat it to the user.
_JWT = re.compile(r"eyJ[\w-]*\.[\w-]+\.[\w-]+")
_AUTH_FAILURE = re.compile(r"\b40[13]\b|unauthori[sz]ed|forbidden|invalid token", re.IGNORECASE)


def scrub(text: str) -> str:
    """`text` with any JWT in it replaced by "<token>"."""
    return _JWT.sub("<token>", text)


class _ScrubTokens(logging.Filter):
    """Keeps tokens out of the SDK's log: its native side logs a refused token in full."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.args:
            record.msg = record.getMessage()
            record.args = None
        if isinstance(record.msg, str):
            record.msg = scrub(record.msg)
        return True


logging.getLogger("livekit").addFilter(_ScrubTokens())


def connect_error(url: str, timeout: float, detail: str) -> LinkError:
    """The error for a failed connect: AuthError when the server refused the token."""
    detail = scrub(detail)
    if _AUTH_FAILURE.search(detail):
        return AuthError(f"the LiveKit server at {url} rejected the token ({detail})")
    return ServerUnreachable(
        f"cannot reach LiveKit server at {url} within {timeout:g} s ({detail})"
    )


async def connect_room(room: rtc.Room, url: str, token: str, timeout: float) -> None:
    """Join `room`, raising ServerUnreachable or AuthError within `timeout` seconds.

    Tracks are not auto-subscribed: a robot publishes camera and microphone,
    which a teleop client has no use for; data tracks are subscribed by hand.
    """
    # The SDK retries a failed signal connection several times, each attempt
    # with its own timeout; the outer wait_for bounds the whole.
    options = rtc.RoomOptions(auto_subscribe=False, connect_timeout=max(1.0, timeout / 2))
    try:
        await wait_for(room.connect(url, token, options), timeout)
    except TimeoutError:
        raise ServerUnreachable(
            f"cannot reach LiveKit server at {url} within {timeout:g} s"
        ) from None
    except rtc.ConnectError as exc:
        raise connect_error(url, timeout, exc.message) from None


async def leave_room(room: rtc.Room, timeout: float = 5.0) -> None:
    """Disconnect, bounded; a server that is already gone is not an error here."""
    with contextlib.suppress(TimeoutError, RuntimeError, rtc.ConnectError):
        await wait_for(room.disconnect(), timeout)


def disconnect_reason(reason: int) -> str:
    """A readable name for the SDK's DisconnectReason value."""
    try:
        return rtc.DisconnectReason.Name(reason)  # type: ignore[arg-type]
    except (ValueError, TypeError):
        return f"reason {reason}"
