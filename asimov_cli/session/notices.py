"""Room-wide notices between asimov clients: today, the stop request of `asimov stop` and `damp`.

A zero velocity alone cannot stop a `walk` running in another terminal: it
would re-send its velocity 100 ms later. So `asimov stop` also sends a notice
on the reliable topic `asimov.stop` to everyone in the room (over LiveKit, a
text stream: its receivers learn the sender's identity even before they have
heard that the sender joined). The robot ignores the topic; every asimov motion
(walk, play-trajectory, the dashboard) obeys it at once. Who sent it is the
sender's participant identity as the LiveKit link reports it, never a name
inside the payload. Anything on the topic is a stop: a stop request that cannot
be read still stops.

`asimov damp` sends the same stop with `"damp": true`: its sender has just sent
DAMP. A motion told so stops without its usual last word (a trajectory's
STAND would lift the robot back up), and the damp follows with a second DAMP
(motion/damp.py).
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
    damp: bool = False
    """The sender sent DAMP: nothing may undo it (no STAND after a trajectory)."""

    def by(self) -> str:
        """Who stopped the motion, as the user reads it: "stopped by bob, who sent DAMP"."""
        who = f"stopped by {self.sender or 'an unnamed client'}"
        return f"{who}, who sent DAMP" if self.damp else who


def stop_notice(sequence: int, sent_us: int, *, damp: bool = False) -> bytes:
    """The payload `asimov stop` publishes: small JSON naming its zero command's sequence.

    `damp`: `asimov damp` publishes it, naming its DAMP command's sequence.
    """
    body: dict[str, object] = {
        "asimov": "stop",
        "v": NOTICE_VERSION,
        "sequence": sequence,
        "sent_us": sent_us,
    }
    if damp:
        body["damp"] = True
    return json.dumps(body, separators=(",", ":")).encode()


def read_stop_notice(payload: bytes, sender: str, received_mono: float) -> StopRequest:
    """The StopRequest for a payload on STOP_TOPIC (whatever it holds, it is a stop)."""
    sequence, damp = None, False
    if len(payload) <= MAX_NOTICE_BYTES:
        try:
            body = json.loads(payload)
        except (ValueError, UnicodeDecodeError):
            body = None
        if isinstance(body, dict):
            value = body.get("sequence")
            if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 2**32:
                sequence = value
            damp = body.get("damp") is True
    return StopRequest(sender, received_mono, sequence, damp)
