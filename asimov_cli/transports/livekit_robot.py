"""`LiveKitRobotEndpoint`: the robot's side of the link, as a participant in a LiveKit room.

It speaks the real robot's wire, in either protocol:

- cloud: it publishes the data track `telemetry`, sends system events as
  reliable packets with topic `system`, and hands every packet with topic
  `commands` to the robot;
- sdk: it publishes the data track `state`, sends no events, answers the RPC
  edge.getSystemInfo, and hands the robot every `commands` packet and, when it
  takes streamed setpoints (`commands_track`, announced by the attribute
  asimov.commands_track="1"), every frame of a data track named `commands`
  that another participant publishes, marked lossy.

The simulator uses it to stand in for a robot on a real server.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable

from livekit import rtc
from livekit.rtc.participant import PublishDataError, PublishDataTrackError

from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import LinkError
from asimov_cli.session.media import RobotMedia
from asimov_cli.session.transport import CommandHandler, RobotEndpoint
from asimov_cli.transports.livekit_connect import (
    COMMANDS_TOPIC,
    SYSTEM_TOPIC,
    connect_room,
    disconnect_reason,
    leave_room,
)
from asimov_cli.transports.livekit_robot_media import LiveKitRobotMedia
from asimov_cli.transports.livekit_token import check_token
from asimov_cli.wire.codec import MAX_COMMAND_BYTES, now_us
from asimov_cli.wire.protocols import (
    COMMANDS_TRACK_ATTRIBUTE,
    SYSTEM_INFO_RPC,
    TRACK_PROTOCOL,
    WireProtocol,
)

log = logging.getLogger(__name__)

TRACK_OF_PROTOCOL = {protocol: name for name, protocol in TRACK_PROTOCOL.items()}
"""The data track a robot publishes, by the protocol it speaks."""


class LiveKitRobotEndpoint(RobotEndpoint):
    """Joins the room named in `token` at `url` as the robot.

    `protocol` is the one the robot speaks; for the SDK protocol,
    `commands_track` says whether it reads the lossy `commands` track and
    `system_info` answers edge.getSystemInfo.
    """

    def __init__(
        self,
        url: str,
        token: str,
        *,
        connect_timeout: float = 10.0,
        protocol: WireProtocol = WireProtocol.CLOUD,
        commands_track: bool = False,
        system_info: Callable[[], str] | None = None,
    ) -> None:
        self.url = url
        self.connect_timeout = connect_timeout
        self.protocol = protocol
        self.commands_track = commands_track and protocol is WireProtocol.SDK
        self.track_name = TRACK_OF_PROTOCOL[protocol]
        self._system_info = system_info
        self._token = token
        self.room_name = "?"
        self._room: rtc.Room | None = None
        self._track: rtc.LocalDataTrack | None = None
        self._republish: asyncio.Task[None] | None = None
        self._on_command: CommandHandler | None = None
        self._command_readers: dict[str, asyncio.Task[None]] = {}
        self.pushed = 0
        self.dropped = 0
        self.lossy_commands = 0
        self.last_push_error = ""
        self.lost = asyncio.Event()
        self.lost_reason = ""
        self._closing = False
        self._media = LiveKitRobotMedia(connect_timeout)

    @property
    def media(self) -> RobotMedia:
        """Its camera, microphone and speaker (asimov_cli/transports/livekit_robot_media.py)."""
        return self._media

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
        if self.commands_track:
            # Before connecting: tracks published before the join are announced right after it.
            room.on("data_track_published", self._on_data_track_published)
        self._media.attach(room)
        try:
            await connect_room(room, self.url, self._token, self.connect_timeout)
            self._media.joined()
            # Attribute and RPC first: a client that finds the track finds them too.
            if self.commands_track:
                await self._announce_commands_track()
            if self.protocol is WireProtocol.SDK and self._system_info is not None:
                room.local_participant.register_rpc_method(SYSTEM_INFO_RPC, self._answer_info)
            await self._publish_track()
        except BaseException:
            await self.close()
            raise

    async def _announce_commands_track(self) -> None:
        room = self._room
        assert room is not None
        participant = room.local_participant
        if participant.attributes.get(COMMANDS_TRACK_ATTRIBUTE) == "1":
            return  # the token set it (mint_token(attributes=...)): there from the join on
        if not participant.permissions.can_update_metadata:
            log.warning(
                "the token neither sets the attribute %s nor lets %s set it: clients will "
                "send every command reliably",
                COMMANDS_TRACK_ATTRIBUTE,
                participant.identity,
            )
            return
        with contextlib.suppress(TimeoutError):
            await wait_for(
                participant.set_attributes({COMMANDS_TRACK_ATTRIBUTE: "1"}), self.connect_timeout
            )

    def _answer_info(self, data: rtc.RpcInvocationData) -> str:
        assert self._system_info is not None
        return self._system_info()

    async def _publish_track(self) -> None:
        room = self._room
        if room is None:
            return
        name = self.track_name
        try:
            self._track = await wait_for(
                room.local_participant.publish_data_track(name=name), self.connect_timeout
            )
        except TimeoutError:
            raise LinkError(
                f"publishing the {name!r} data track in room {self.room_name} "
                f"timed out after {self.connect_timeout:g} s"
            ) from None
        except PublishDataTrackError as exc:
            raise LinkError(
                f"cannot publish the {name!r} data track in room {self.room_name}: {exc.message}"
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
        log.info("%s track was unpublished; publishing it again", self.track_name)
        self._track = None
        self._republish = asyncio.get_running_loop().create_task(self._try_republish())

    async def _try_republish(self) -> None:
        try:
            await self._publish_track()
        except LinkError as exc:
            log.warning("%s", exc)

    async def send_event(self, payload: bytes) -> None:
        if self.protocol is not WireProtocol.CLOUD:
            raise LinkError(f"the {self.protocol} protocol has no system events")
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

    # ------------------------------------------------ the lossy commands track
    def _on_data_track_published(self, track: rtc.RemoteDataTrack) -> None:
        if track.info.name != COMMANDS_TOPIC or self._closing:
            return
        publisher = track.publisher_identity
        old = self._command_readers.pop(publisher, None)
        if old is not None:
            old.cancel()
        reader = asyncio.get_running_loop().create_task(self._read_commands(track))
        self._command_readers[publisher] = reader
        reader.add_done_callback(lambda done: self._reader_done(publisher, done))

    def _reader_done(self, publisher: str, reader: asyncio.Task[None]) -> None:
        if self._command_readers.get(publisher) is reader:
            del self._command_readers[publisher]

    async def _read_commands(self, track: rtc.RemoteDataTrack) -> None:
        stream = track.subscribe()
        try:
            async for frame in stream:
                if self._on_command is not None:
                    self.lossy_commands += 1
                    self._on_command(frame.payload, now_us(), lossy=True)
                # The next read is a synchronous native call: let the robot run first.
                await asyncio.sleep(0)
        except rtc.SubscribeDataTrackError as exc:
            log.warning("commands track of %s ended: %s", track.publisher_identity, exc)
        finally:
            stream.close()

    # -------------------------------------------------------------- lifecycle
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
        tasks = [*self._command_readers.values(), self._republish]
        self._command_readers, self._republish = {}, None
        for task in tasks:
            if task is not None:
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await wait_for(task, 2.0)
        await self._media.close()
        room, self._room = self._room, None
        if room is not None:
            await leave_room(room)
