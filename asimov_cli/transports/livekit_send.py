"""Publishing to the room: a command to the robot alone, a notice to every client.

Both are bounded by a timeout, and the SDK's failures become LinkErrors that
name what was being sent.
"""

from __future__ import annotations

import asyncio

from livekit import rtc
from livekit.rtc.participant import PublishDataError

from asimov_cli.session.errors import LinkError
from asimov_cli.transports.livekit_connect import COMMANDS_TOPIC

NOTICE_ATTRIBUTE = "asimov.notice"
"""The text stream header's copy of a notice's payload (see publish_notice)."""


async def publish_command(room: rtc.Room, robot: str, payload: bytes, timeout_s: float) -> None:
    """One command, as a reliable data packet on `commands` addressed to `robot` alone."""
    try:
        # asyncio.timeout, not wait_for: no extra task, so no extra loop turn per command.
        async with asyncio.timeout(timeout_s):
            await room.local_participant.publish_data(
                bytes(payload),
                reliable=True,
                topic=COMMANDS_TOPIC,
                destination_identities=[robot],
            )
    except TimeoutError:
        raise LinkError(
            f"sending a command to robot {robot} timed out after {timeout_s:g} s"
        ) from None
    except PublishDataError as exc:
        raise LinkError(f"sending a command to robot {robot} failed: {exc.message}") from None


async def publish_notice(room: rtc.Room, topic: str, payload: bytes, timeout_s: float) -> None:
    """A notice to every client in the room, as a text stream on `topic`.

    A text stream, not a data packet: its receiver is told the sender's identity
    even when it has not yet heard that the sender joined (a data packet's sender
    is then unknown to the SDK, and `asimov stop` sends within a second of joining).
    The payload is the text and also the header's `NOTICE_ATTRIBUTE`, so a
    receiver that acts on the stream's opening has it (`asimov damp`'s mark).
    """
    try:
        text = payload.decode()
        async with asyncio.timeout(timeout_s):
            await room.local_participant.send_text(
                text, topic=topic, attributes={NOTICE_ATTRIBUTE: text}
            )
    except TimeoutError:
        raise LinkError(f"sending the {topic} notice timed out") from None
    except (rtc.StreamError, UnicodeDecodeError) as exc:
        raise LinkError(f"sending the {topic} notice failed: {exc}") from None
