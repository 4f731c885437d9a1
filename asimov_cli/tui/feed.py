"""The session side of the dashboard: read telemetry and events, hand them over as messages.

`SessionFeed` runs two readers on the app's event loop. Telemetry can come at
200 Hz while the screen repaints at 10 Hz, so frames are batched: the reader
appends to a bounded buffer and posts one `TelemetryReady` only when the app
has taken the previous one. However fast frames come, at most one message is
waiting and the buffer never holds more than MAX_BATCH frames (the oldest go:
the board folds what is left; the link statistics then show the loss).
Events are rare and go one message each. A link lost for good is one
`LinkEnded` message. The widgets see none of this: they read the Board.
"""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import Callable

from textual.message import Message

from asimov_cli.model.state import EventFrame, TelemetryFrame
from asimov_cli.session.session import RobotSession

MAX_BATCH = 512


class TelemetryReady(Message):
    """Frames are waiting in the feed: the handler takes them with `SessionFeed.take()`."""


class EventArrived(Message):
    """One system event from the robot."""

    def __init__(self, event: EventFrame) -> None:
        super().__init__()
        self.event = event


class LinkEnded(Message):
    """The link to the robot is gone for good (the session's error), or the session closed."""

    def __init__(self, error: BaseException | None) -> None:
        super().__init__()
        self.error = error


class SessionFeed:
    """Reads one RobotSession and posts its data to the app with `post`."""

    def __init__(self, session: RobotSession, post: Callable[[Message], object]) -> None:
        self.session = session
        self.post = post
        self._frames: deque[TelemetryFrame] = deque(maxlen=MAX_BATCH)
        self._posted = False
        self.batches = 0

    def take(self) -> list[TelemetryFrame]:
        """The frames buffered so far (the app calls this when it handles a TelemetryReady)."""
        frames = list(self._frames)
        self._frames.clear()
        self._posted = False
        return frames

    async def telemetry(self) -> None:
        """Read telemetry until the session ends."""
        try:
            async for frame in self.session.telemetry():
                self._frames.append(frame)
                if not self._posted:
                    self._posted = True
                    self.batches += 1
                    self.post(TelemetryReady())
        except asyncio.CancelledError:
            raise
        except Exception as error:  # the link's error: the app ends, naming it
            self.post(LinkEnded(error))
            return
        self.post(LinkEnded(None))

    async def events(self) -> None:
        """Read system events until the session ends (a lost link is reported by telemetry)."""
        try:
            async for event in self.session.events():
                self.post(EventArrived(event))
        except asyncio.CancelledError:
            raise
        except Exception:
            return
