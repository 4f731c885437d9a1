"""The camera side of the dashboard: a subscription to the robot's camera, into a CameraState.

`CameraFeed.run()` is its own worker on the app's loop, apart from the
telemetry feed and teleop: nothing they do waits for it. It subscribes with
`MediaLink.watch_camera`; each frame's handler only stores the frame in the
state (newest wins, no decoding, no drawing: the panel draws the newest one
when the screen repaints). When the link has no camera within the wait, or
none by the name asked for, the state says so and the feed tries again every
RETRY_S seconds, quietly: a robot whose camera starts late shows up by itself.
Cancelling the worker (the panel closed, the app leaving) closes the
subscription, so no frame is received for nothing.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable

from asimov_cli.media.frames import VideoFrame
from asimov_cli.model.text import escape_control
from asimov_cli.session.media import MediaLink, MediaSubscription
from asimov_cli.tui.camera_state import CameraState
from asimov_cli.wire.codec import now_us

RETRY_S = 3.0
"""Between a refusal (no camera within the wait) and the next try."""
WATCH_TIMEOUT_S = 5.0
"""How long one try waits for the robot's video track (the links' default)."""


class CameraFeed:
    """Watches one camera of `media` (None: the robot's first) into `state`."""

    def __init__(
        self,
        media: MediaLink,
        state: CameraState,
        *,
        camera: str | None = None,
        clock: Callable[[], float] = time.monotonic,
        retry_s: float = RETRY_S,
        timeout: float = WATCH_TIMEOUT_S,
    ) -> None:
        self.media = media
        self.state = state
        self.camera = camera
        self.clock = clock
        self.retry_s = retry_s
        self.timeout = timeout
        self.subscription: MediaSubscription | None = None
        self.tries = 0
        self._task: asyncio.Task[None] | None = None

    @property
    def running(self) -> bool:
        """True from `start()` until `stop()`."""
        return self._task is not None

    def start(self) -> None:
        """Run the feed in a task of its own (on the running loop), unless it runs."""
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self.run(), name="camera")

    def stop(self) -> None:
        """Cancel the feed without waiting: its task closes the subscription as it ends.

        Returns at once, so a key handler that closes the panel never waits on the link.
        """
        task, self._task = self._task, None
        if task is not None:
            task.cancel()
        self.state.clear()

    async def aclose(self) -> None:
        """Stop, and wait until the subscription is closed (the app leaving)."""
        task = self._task
        self.stop()
        if task is not None:
            with contextlib.suppress(asyncio.CancelledError):
                await task

    def on_frame(self, frame: VideoFrame) -> None:
        """A frame from the link (on the loop thread): keep it, and when it really arrived."""
        # The link stamped its arrival; the handler may run a little later (newest-wins
        # delivery): the age counts from the stamp, on the app's clock.
        if self._task is None:
            return  # stopped: its subscription closes on the task's way out, nothing is kept
        lag_s = max(0.0, (now_us() - frame.received_us) / 1e6)
        self.state.offer(frame, self.clock() - lag_s)

    async def run(self) -> None:
        """Subscribe (again after each refusal) and hold the subscription until cancelled."""
        try:
            while True:
                self.tries += 1
                try:
                    self.subscription = await self.media.watch_camera(
                        self.on_frame, camera=self.camera, timeout=self.timeout
                    )
                except asyncio.CancelledError:
                    raise
                except Exception as error:  # NoCamera, an unknown name, a link error: shown
                    self.state.refused(escape_control(str(error)) or type(error).__name__)
                    await asyncio.sleep(self.retry_s)
                    continue
                await asyncio.Event().wait()  # frames come to on_frame until cancelled
        finally:
            await self.close()

    async def close(self) -> None:
        """Close the subscription, if there is one (safe to call twice)."""
        subscription, self.subscription = self.subscription, None
        if subscription is not None:
            await subscription.close()
