"""`LiveKitRobotEndpoint`: the robot's side of the link, as a participant in a LiveKit room.

It speaks the real robot's wire: it publishes the data track `telemetry`,
sends system events as reliable packets with topic `system`, and hands every
packet with topic `commands` to the robot. The simulator uses it to stand in
for a robot on a real server.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging

from livekit import rtc
from livekit.rtc.participant import PublishDataError, PublishDataTrackError

from asimov_cli.session.errors import LinkError
from asimov_cli.session.transport import CommandHandler, RobotEndpoint
from asimov_cli.transports.livekit_connect import (
    COMMANDS_TOPIC,
    SYSTEM_TOPIC,
    TELEMETRY_TRACK,
    connect_room,
    disconnect_reason,
    leave_room,
)
from asimov_cli.transports.livekit_token import check_token
from asimov_cli.wire.codec import MAX_COMMAND_BYTES, now_us

log = logging.getLogger(__name__)


class LiveKitRobotEndpoint(RobotEndpoint):
    """Joins the room named in `token` at `url` as the robot."""

    def __init__(self, url: str, token: str, *, connect_timeout: float = 10.0) -> None:
        self.url = url
        self.connect_timeout = connect_timeout
        self._token = token
        self.room_name = "?"
        self._room: rtc.Room | None = None
        self._track: rtc.LocalDataTrack | None = None
        self._republish: asyncio.Task[None] | None = None
        self._on_command: CommandHandler | None = None
        self.pushed = 0
        self.dropped = 0
        self.last_push_error = ""
        self.lost = asyncio.Event()
        self.lost_reason = ""
        self._closing = False

    @property
    def identity(self) -> str:
        """This robot's identity in the room (empty before open)."""
        return self._room.local_participant.identity if self._room is not None else ""

    async def open(self, on_command: CommandHandler) -> None:
        self.room_name = check_token(self._token, needs_subscribe=False).room
        self._on_command = on_command
        room = rtc.Room()
        self._room = room
        room.on("data_received", self._on_data_received)
        room.on("disconnected", self._on_disconnected)
        try:
            await connect_room(room, self.url, self._token, self.connect_timeout)
            await self._publish_track()
        except BaseException:
            await self.close()
            raise

    async def _publish_track(self) -> None:
        room = self._room
        if room is None:
            return
        try:
            self._track = await asyncio.wait_for(
                room.local_participant.publish_data_track(name=TELEMETRY_TRACK),
                self.connect_timeout,
            )
        except TimeoutError:
            raise LinkError(
                f"publishing the {TELEMETRY_TRACK!r} data track in room {self.room_name} "
                f"timed out after {self.connect_timeout:g} s"
            ) from None
        except PublishDataTrackError as exc:
            raise LinkError(
                f"cannot publish the {TELEMETRY_TRACK!r} data track in room {self.room_name}: "
                f"{exc.message}"
            ) from None

    def push_telemetry(self, payload: bytes) -> bool:
        track = self._track
        if track is None:
            self.dropped += 1
            return False
        try:
            track.try_push(rtc.DataTrackFrame(payload=bytes(payload)))
        except rtc.PushFrameError as exc:
            # "queue full" is the lossy track doing its job; an unpublished
            # track (after the SDK rebuilt the connection) is published again.
            self.dropped += 1
            self.last_push_error = exc.message
            self._republish_if_needed(track)
            return False
        self.pushed += 1
        return True

    def _republish_if_needed(self, track: rtc.LocalDataTrack) -> None:
        room = self._room
        if room is None or not room.isconnected() or track.is_published():
            return
        if self._republish is not None and not self._republish.done():
            return
        log.info("telemetry track was unpublished; publishing it again")
        self._track = None
        self._republish = asyncio.get_running_loop().create_task(self._try_republish())

    async def _try_republish(self) -> None:
        try:
            await self._publish_track()
        except LinkError as exc:
            log.warning("%s", exc)

    async def send_event(self, payload: bytes) -> None:
        if len(payload) > MAX_COMMAND_BYTES:
            raise LinkError(
                f"event is {len(payload)} bytes, over the {MAX_COMMAND_BYTES}-byte packet limit"
            )
        room = self._room
        if room is None or not room.isconnected():
            raise LinkError(f"the robot is not connected to room {self.room_name}")
        try:
            async with asyncio.timeout(self.connect_timeout):
                await room.local_participant.publish_data(
                    bytes(payload), reliable=True, topic=SYSTEM_TOPIC
                )
        except TimeoutError:
            raise LinkError(
                f"sending an event timed out after {self.connect_timeout:g} s"
            ) from None
        except PublishDataError as exc:
            raise LinkError(f"sending an event failed: {exc.message}") from None

    def _on_data_received(self, packet: rtc.DataPacket) -> None:
        if packet.topic == COMMANDS_TOPIC and self._on_command is not None:
            self._on_command(packet.data, now_us())

    def _on_disconnected(self, reason: int) -> None:
        # The SDK gave up on the room (or the server removed us, e.g. another
        # robot joined with the same identity): whoever runs the robot must know.
        if self._closing:
            return
        self.lost_reason = disconnect_reason(reason)
        self.lost.set()

    async def close(self) -> None:
        self._closing = True
        self._on_command = None
        self._track = None
        task, self._republish = self._republish, None
        if task is not None:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await asyncio.wait_for(task, 2.0)
        room, self._room = self._room, None
        if room is not None:
            await leave_room(room)
