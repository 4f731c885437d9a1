"""`CommandsTrack`: the lossy `commands` data track a client publishes for streamed setpoints.

An SDK-protocol robot whose participant attribute `asimov.commands_track` is
"1" reads non-zero velocities and trajectory targets from such a track (the
vendor SDK's "streamed setpoints"); everything else goes reliably. The track
is published as the session opens, so the robot has subscribed by the first
setpoint (frames pushed before it has are lost), and again after the SDK
rebuilt the connection.
"""

from __future__ import annotations

import asyncio
import logging

from livekit import rtc
from livekit.rtc.participant import PublishDataTrackError

from asimov_cli.transports.livekit_connect import COMMANDS_TOPIC

log = logging.getLogger(__name__)


class CommandsTrack:
    """The track, published on demand; `push` says whether a frame went (or may be dropped)."""

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self._track: rtc.LocalDataTrack | None = None

    async def publish(self, room: rtc.Room) -> rtc.LocalDataTrack | None:
        """Publish the track; None (and a warning) when it cannot be."""
        if not room.isconnected():
            return None
        try:
            async with asyncio.timeout(self.timeout_s):
                track = await room.local_participant.publish_data_track(name=COMMANDS_TOPIC)
        except (TimeoutError, PublishDataTrackError) as exc:
            log.warning("cannot publish the lossy commands track: %s", exc)
            return None
        self._track = track
        return track

    async def push(self, room: rtc.Room, payload: bytes) -> bool:
        """One frame on the track; False to send it reliably instead.

        A frame pushed too fast is dropped, as a lossy track may drop it (True:
        it counts as sent); a track that cannot be published, or is no longer,
        falls back to the reliable path (and is published again next time).
        """
        track = self._track
        if track is None or not track.is_published():
            track = await self.publish(room)
            if track is None:
                return False
        try:
            track.try_push(rtc.DataTrackFrame(payload=bytes(payload)))
        except rtc.PushFrameError as exc:
            if track.is_published():
                return True  # pushed too fast: dropped, as a lossy track may drop it
            log.warning("lossy commands track push failed: %s", exc)
            return False
        return True
