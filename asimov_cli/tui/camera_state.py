"""What the dashboard's camera panel shows: the newest frame, its age, and why there is none.

`CameraState` is plain Python over the media model (no Textual, no session):
the camera feed (`tui/camera_feed.py`) puts each frame in, replacing the one
before (newest wins: a frame is only drawn when the panel repaints, at most
REPAINT_HZ times a second, and the ones in between are never looked at), and
the panel (`tui/widgets/camera.py`) reads it from the Board.
"""

from __future__ import annotations

import enum
from typing import Literal

from asimov_cli.media.frames import VideoFrame

CAMERA_STALE_AFTER_S = 1.0
"""No frame for this long and the picture is STALE: ten frames at the simulator's 10 fps,
a good many more at a real camera's rate, so a hiccup of the link does not flicker it."""

CameraGraphics = Literal["halfblock", "kitty", "sixel"]
"""How the picture is drawn: half-block characters, or a terminal graphics protocol."""
GRAPHICS_CHOICES: tuple[CameraGraphics, ...] = ("halfblock", "kitty", "sixel")


class CameraStatus(enum.Enum):
    """What the panel says instead of (or above) the picture."""

    NO_MEDIA = "no camera on this link"
    WAITING = "waiting for the camera…"
    NO_CAMERA = "no camera"  # the link's own words are in `CameraState.problem`
    LIVE = "live"
    STALE = "stale"


class CameraState:
    """The camera panel's state: the newest frame, when it arrived, and the link's answer.

    `has_media`: False for a link that carries no media (the UDP lane alone);
    `frame`: the newest frame (None before the first one, and after the panel
    is closed: nothing is kept for a later opening); `received_mono`: when it
    arrived, on the app's monotonic clock; `frames`: how many were offered,
    drawn or not; `problem`: the link's last refusal (no camera within the
    wait, an unknown track name), shown until a frame comes.
    """

    def __init__(self, *, has_media: bool = True, stale_after: float = CAMERA_STALE_AFTER_S):
        self.has_media = has_media
        self.stale_after = stale_after
        self.frame: VideoFrame | None = None
        self.received_mono: float | None = None
        self.frames = 0
        self.problem: str | None = None

    def offer(self, frame: VideoFrame, at_mono: float) -> None:
        """A new frame arrived at `at_mono`: it replaces the one before, drawn or not."""
        self.frame, self.received_mono = frame, at_mono
        self.frames += 1
        self.problem = None

    def refused(self, problem: str) -> None:
        """The link found no camera (or none by the name asked for): say so until one comes."""
        self.problem = problem

    def clear(self) -> None:
        """Forget the frame and the problem (the panel was closed)."""
        self.frame = self.received_mono = self.problem = None

    def age_s(self, now_mono: float) -> float | None:
        """Seconds since the newest frame arrived; None before one."""
        if self.received_mono is None:
            return None
        return max(0.0, now_mono - self.received_mono)

    def status(self, now_mono: float) -> CameraStatus:
        """LIVE or STALE with a frame; else why there is none."""
        age = self.age_s(now_mono)
        if age is not None:
            return CameraStatus.STALE if age > self.stale_after else CameraStatus.LIVE
        if not self.has_media:
            return CameraStatus.NO_MEDIA
        if self.problem is not None:
            return CameraStatus.NO_CAMERA
        return CameraStatus.WAITING
