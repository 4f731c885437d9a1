"""Room-wide notices between asimov clients: today, the stop request of `asimov stop`.

A zero velocity alone cannot stop a `walk` running in another terminal: it
would re-send its velocity 100 ms later. So `asimov stop` also sends a notice
on the reliable topic `asimov.stop` to everyone in the room (over LiveKit, a
text stream: its receivers learn the sender's identity even before they have
heard that the sender joined). The robot ignores the topic; every asimov motion
(walk, play-trajectory, the dashboard) obeys it at once. Who sent it is the
sender's participant identity as the LiveKit link reports it, never a name
inside the payload. Anything on the topic is a stop: a stop request that cannot
be read still stops.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

STOP_TOPIC = "asimov.stop"
NOTICE_VERSION = 1
MAX_NOTICE_BYTES = 1024


@dataclass(frozen=True)
class StopRequest:
    """A stop notice as received: who sent it (room identity) and when (monotonic seconds)."""

    sender: str
    received_mono: float
    sequence: int | None = None


def stop_notice(sequence: int, sent_us: int) -> bytes:
    """The payload `asimov stop` publishes: small JSON naming its zero command's sequence."""
    body = {"asimov": "stop", "v": NOTICE_VERSION, "sequence": sequence, "sent_us": sent_us}
    return json.dumps(body, separators=(",", ":")).encode()


def read_stop_notice(payload: bytes, sender: str, received_mono: float) -> StopRequest:
    """The StopRequest for a payload on STOP_TOPIC (whatever it holds, it is a stop)."""
    sequence = None
    if len(payload) <= MAX_NOTICE_BYTES:
        try:
            body = json.loads(payload)
        except (ValueError, UnicodeDecodeError):
            body = None
        if isinstance(body, dict):
            value = body.get("sequence")
            if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 2**32:
                sequence = value
    return StopRequest(sender, received_mono, sequence)
