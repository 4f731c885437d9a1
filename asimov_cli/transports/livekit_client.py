"""`LiveKitTransport`: the client side of a link to a robot in a LiveKit room.

A robot speaks one of two protocols, and is recognised by its data track:
- `telemetry` (the seed's protocol): EdgeTelemetry frames on that track,
  system events as reliable data packets with topic `system`;
- `state` (the vendor SDK's): RobotState frames on that track, no events.
Commands of either leave as reliable data packets with topic `commands`,
addressed to the robot alone. An SDK robot whose participant attribute
`asimov.commands_track` is "1" also takes streamed setpoints on a lossy data
track `commands` that this client publishes (`send_command(..., lossy=True)`).
With `protocol` given, only a robot on that protocol is taken: one found on
the other (and not announcing the wanted track too within half a second) is
refused, so one protocol's bytes never reach the other's robot. Without it,
a robot that publishes the other protocol's track too, once found, ends the
link: this session's bytes may be the wrong ones.

The robot is the participant that publishes such a data track, or
the one named by `robot_identity`. When it leaves, the transport waits
`rejoin_timeout` seconds for it to come back (a restart, a network blip)
before it reports RobotLeft; telemetry resumes by itself when the track is
published again.

With a `token_source` (a robot's manager), a lost link is not the end: the
transport joins again with a fresh token (asimov_cli.transports.livekit_rejoin)
within `rejoin_timeout`, and the session sees an interruption, as for a robot
that left. `watch_only` (an observe credential) joins without the right to
publish: commands and notices are refused unsent, and the system-info RPC,
which that token cannot call, is skipped.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging

from livekit import rtc

from asimov_cli.model.waits import wait_for
from asimov_cli.session.errors import (
    AsimovError,
    AuthError,
    LinkError,
    ObserveOnly,
    RobotLeft,
    RobotNotFound,
    UsageError,
)
from asimov_cli.session.media import MediaLink
from asimov_cli.session.notices import MAX_NOTICE_BYTES, STOP_TOPIC
from asimov_cli.session.transport import Transport, TransportSink
from asimov_cli.transports.livekit_commands_track import CommandsTrack
from asimov_cli.transports.livekit_connect import (
    SYSTEM_TOPIC,
    connect_room,
    disconnect_reason,
    leave_room,
)
from asimov_cli.transports.livekit_media import LiveKitMedia
from asimov_cli.transports.livekit_rejoin import TokenSource, rejoin
from asimov_cli.transports.livekit_send import NOTICE_ATTRIBUTE, publish_command, publish_notice
from asimov_cli.transports.livekit_token import check_token, read_claims
from asimov_cli.transports.robot_tracks import OTHER_TRACK_GRACE_S, RobotTracks, Verdict
from asimov_cli.wire.codec import MAX_COMMAND_BYTES, now_us
from asimov_cli.wire.protocols import (
    COMMANDS_TRACK_ATTRIBUTE,
    SYSTEM_INFO_RPC,
    WireProtocol,
)

SYSTEM_INFO_TIMEOUT_S = 5.0

log = logging.getLogger(__name__)


class LiveKitTransport(Transport):
    """Joins the room named in `token` at `url` and talks to the robot found there."""

    def __init__(
        self,
        url: str,
        token: str,
        *,
        robot_identity: str | None = None,
        connect_timeout: float = 10.0,
        discovery_timeout: float = 10.0,
        rejoin_timeout: float = 10.0,
        protocol: WireProtocol | None = None,
        token_source: TokenSource | None = None,
        watch_only: bool = False,
    ) -> None:
        self.url = url
        self.token_source = token_source
        self._watch_only = watch_only
        self._rejoin_task: asyncio.Task[None] | None = None
        self.wanted_protocol = protocol  # None: whichever the robot's track says
        self.robot_identity = robot_identity
        self.connect_timeout = connect_timeout
        self.discovery_timeout = discovery_timeout
        self.rejoin_timeout = rejoin_timeout
        self._token = token
        self.room_name = _room_of(token)
        self._room: rtc.Room | None = None
        self._sink: TransportSink | None = None
        self._robot: str | None = robot_identity
        self._robot_present = False
        self._found = asyncio.Event()
        self._seen: list[str] = []
        self._reader: asyncio.Task[None] | None = None
        self._rejoin_timer: asyncio.TimerHandle | None = None
        self._lost: LinkError | None = None
        self._closing = False
        self._drains: set[asyncio.Task[None]] = set()
        self._tracks = RobotTracks(wanted=protocol, robot=robot_identity)
        self._refused: AsimovError | None = None  # a robot on the other protocol than --protocol
        self._refusal_timer: asyncio.TimerHandle | None = None
        self._commands_track = CommandsTrack(connect_timeout)
        self._media = LiveKitMedia(
            lambda: self._room,
            self._remote_robot,
            watch_only=watch_only,
            publish_timeout=connect_timeout,
        )

    @property
    def description(self) -> str:
        robot = f", robot {self._robot}" if self._robot else ""
        return f"room {self.room_name} at {self.url}{robot}"

    def metadata(self) -> dict[str, str]:
        """The server, room, robot and this client's identity (never the token)."""
        about = {"source": "livekit", "url": self.url, "room": self.room_name or ""}
        if self._robot:
            about["robot_identity"] = self._robot
        if self._room is not None:
            about["client_identity"] = self._room.local_participant.identity
        return about

    @property
    def watch_only(self) -> bool:
        return self._watch_only

    @property
    def media(self) -> MediaLink:
        """The robot's camera and microphone, and a speaker (transports/livekit_media.py)."""
        return self._media

    @property
    def protocol(self) -> WireProtocol:
        return self._tracks.protocol or self.wanted_protocol or WireProtocol.CLOUD

    @property
    def commands_track(self) -> bool:
        if self._tracks.protocol is not WireProtocol.SDK:
            return False
        robot = self._remote_robot()
        return robot is not None and robot.attributes.get(COMMANDS_TRACK_ATTRIBUTE) == "1"

    def _remote_robot(self) -> rtc.RemoteParticipant | None:
        room, robot = self._room, self._robot
        if room is None or robot is None:
            return None
        return room.remote_participants.get(robot)

    async def system_info(self) -> str | None:
        """Ask the robot's `edge.getSystemInfo` RPC (payload "{}"); LinkError if it fails.

        None with an observe token: it may not call RPCs.
        """
        if self._watch_only:
            return None
        room, robot = self._room, self._robot
        if room is None or robot is None or not room.isconnected():
            raise LinkError(f"not connected to {self.description}")
        try:
            return await room.local_participant.perform_rpc(
                destination_identity=robot,
                method=SYSTEM_INFO_RPC,
                payload="{}",
                response_timeout=SYSTEM_INFO_TIMEOUT_S,
            )
        except rtc.RpcError as exc:
            raise LinkError(f"{SYSTEM_INFO_RPC} failed: {exc.message}") from None

    @property
    def robot(self) -> str | None:
        """The robot's identity once it is known."""
        return self._robot

    # ------------------------------------------------------------ lifecycle
    def _new_room(self) -> rtc.Room:
        room = rtc.Room()
        # Handlers go on before connecting: tracks already published in the
        # room are announced by `data_track_published` right after the join.
        room.on("participant_connected", self._on_participant_connected)
        room.on("participant_disconnected", self._on_participant_disconnected)
        room.on("data_track_published", self._on_data_track_published)
        room.on("data_received", self._on_data_received)
        room.on("disconnected", self._on_disconnected)
        room.on("reconnecting", self._on_reconnecting)
        room.register_text_stream_handler(STOP_TOPIC, self._on_stop_stream)
        self._media.attach(room)  # after the handlers above: it reads the robot they found
        return room

    async def open(self, sink: TransportSink) -> None:
        check_token(self._token, needs_subscribe=True, needs_publish=not self._watch_only)
        self._sink = sink
        room = self._room = self._new_room()
        try:
            await connect_room(room, self.url, self._token, self.connect_timeout)
            if not self._watch_only and not room.local_participant.permissions.can_publish_data:
                raise AuthError(
                    f"the LiveKit server does not let {room.local_participant.identity} "
                    f"publish data in room {self.room_name}: commands cannot be sent"
                )
            for participant in room.remote_participants.values():
                self._on_participant_connected(participant)
            await self._discover()
            if self.commands_track:
                # Published now, not on the first setpoint: the robot needs a moment to
                # subscribe, and frames pushed before it has are lost.
                await self._commands_track.publish(room)
        except BaseException:
            await self.close()
            raise

    async def _discover(self) -> None:
        try:
            await wait_for(self._found.wait(), self.discovery_timeout)
        except TimeoutError:
            why = self._tracks.not_found(self.room_name, self._seen, self.discovery_timeout)
            raise RobotNotFound(why) from None
        if self._refused is not None:
            raise self._refused
        if self._lost is not None:  # the server dropped us while we looked
            raise self._lost

    async def close(self) -> None:
        self._closing = True
        self._cancel_rejoin_timer()
        rejoining, self._rejoin_task = self._rejoin_task, None
        if rejoining is not None:
            rejoining.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await rejoining
        if self._refusal_timer is not None:
            self._refusal_timer.cancel()
            self._refusal_timer = None
        for drain in list(self._drains):
            drain.cancel()
        reader, self._reader = self._reader, None
        if reader is not None:
            reader.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await wait_for(reader, 2.0)
        await self._media.close()
        room, self._room = self._room, None
        if room is not None:
            await leave_room(room)

    # -------------------------------------------------------------- commands
    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        if self._watch_only:
            raise ObserveOnly(f"{self.description}: an observe credential sends no commands")
        if self._lost is not None:
            raise self._lost
        room = self._room
        lossy = lossy and room is not None and self.commands_track
        if lossy and room is not None and await self._commands_track.push(room, payload):
            return
        if len(payload) > MAX_COMMAND_BYTES:
            raise UsageError(
                f"command is {len(payload)} bytes, over the {MAX_COMMAND_BYTES}-byte packet limit"
            )
        room = self._room
        if room is None or not room.isconnected():
            raise LinkError(f"not connected to {self.description}")
        robot = self._robot
        if robot is None or not self._robot_present:
            raise LinkError(f"robot {robot or '?'} is not in room {self.room_name} right now")
        await publish_command(room, robot, payload, self.connect_timeout)

    async def send_notice(self, topic: str, payload: bytes) -> bool:
        """Publish a reliable notice to everyone in the room (the robot ignores its topic)."""
        if self._watch_only:
            return False  # an observe token cannot publish
        if len(payload) > MAX_NOTICE_BYTES:
            raise UsageError(f"a notice is at most {MAX_NOTICE_BYTES} bytes, got {len(payload)}")
        room = self._room
        if room is None or not room.isconnected():
            raise LinkError(f"not connected to {self.description}")
        await publish_notice(room, topic, payload, self.connect_timeout)
        return True

    # ---------------------------------------------------------- room events
    def _saw(self, identity: str) -> None:
        if identity not in self._seen:
            self._seen.append(identity)

    def _on_participant_connected(self, participant: rtc.RemoteParticipant) -> None:
        self._saw(participant.identity)
        if participant.identity == self._robot:
            self._robot_present = True
            self._cancel_rejoin_timer()
            if self.robot_identity is not None:
                self._found.set()

    def _on_participant_disconnected(self, participant: rtc.RemoteParticipant) -> None:
        if participant.identity != self._robot or self._closing:
            return
        self._robot_present = False
        self._cancel_rejoin_timer()
        if self._sink is not None:
            self._sink.on_link_interrupted(f"robot {self._robot} left the room")
        loop = asyncio.get_running_loop()
        self._rejoin_timer = loop.call_later(self.rejoin_timeout, self._robot_gone)
        log.info("robot %s left room %s; waiting for it to return", self._robot, self.room_name)

    def _on_data_track_published(self, track: rtc.RemoteDataTrack) -> None:
        publisher = track.publisher_identity
        self._saw(publisher)
        judged = self._tracks.judge(track.info.name, publisher)
        if judged.verdict is Verdict.IGNORE:
            if judged.message:
                log.warning("ignoring %s from %s: %s", track.info.name, publisher, judged.message)
            return
        if judged.verdict is Verdict.REFUSE_SOON:
            if not self._found.is_set() and self._refusal_timer is None:
                refusal = UsageError(judged.message)
                loop = asyncio.get_running_loop()
                self._refusal_timer = loop.call_later(OTHER_TRACK_GRACE_S, self._refuse, refusal)
            return
        if judged.verdict is Verdict.CONFLICT:
            self._lost = LinkError(judged.message)
            self._found.set()
            if self._sink is not None:
                self._sink.on_link_lost(self._lost)
            return
        if self._refusal_timer is not None:
            self._refusal_timer.cancel()
            self._refusal_timer = None
        self._robot = publisher
        self._robot_present = True
        self._cancel_rejoin_timer()
        if self._reader is not None:
            self._reader.cancel()
        self._reader = asyncio.get_running_loop().create_task(self._read_telemetry(track))
        self._found.set()

    def _refuse(self, refusal: AsimovError) -> None:
        self._refusal_timer = None
        if not self._found.is_set():
            self._refused = refusal
            self._found.set()  # discovery raises it

    def _on_data_received(self, packet: rtc.DataPacket) -> None:
        if self._sink is None:
            return
        sender = packet.participant.identity if packet.participant is not None else None
        if packet.topic == STOP_TOPIC:
            # From any client: a stop from the server side (no participant) counts too.
            self._sink.on_notice(packet.topic, packet.data, sender or "")
            return
        if packet.topic != SYSTEM_TOPIC or sender is None or sender != self._robot:
            return
        self._sink.on_event(packet.data, now_us())

    def _on_stop_stream(self, reader: rtc.TextStreamReader, sender: str) -> None:
        # The stream's opening is the stop: act on it now, not once its text is read.
        # The header carries the payload (publish_notice); one without it still stops.
        if self._sink is not None and not self._closing:
            payload = (reader.info.attributes or {}).get(NOTICE_ATTRIBUTE, "")
            self._sink.on_notice(STOP_TOPIC, payload.encode()[: MAX_NOTICE_BYTES + 1], sender)
        drain = asyncio.get_running_loop().create_task(self._drain(reader))
        self._drains.add(drain)
        drain.add_done_callback(self._drains.discard)

    async def _drain(self, reader: rtc.TextStreamReader) -> None:
        with contextlib.suppress(Exception):
            async with asyncio.timeout(5.0):
                await reader.read_all()

    def _on_reconnecting(self) -> None:
        if not self._closing and self._sink is not None:
            self._sink.on_link_interrupted("reconnecting to the LiveKit server")

    def _on_disconnected(self, reason: int) -> None:
        if self._closing or self._sink is None or self._lost is not None:
            return
        why = f"disconnected from the LiveKit server at {self.url} ({disconnect_reason(reason)})"
        if self.token_source is not None and self._found.is_set() and self._rejoin_task is None:
            self._sink.on_link_interrupted(f"{why}; joining again with a fresh token")
            self._rejoin_task = asyncio.get_running_loop().create_task(self._join_again(why))
            return
        self._lose(LinkError(why))

    def _lose(self, error: LinkError) -> None:
        self._lost = error
        self._found.set()  # wakes a discovery still under way, which raises _lost
        if self._sink is not None:
            self._sink.on_link_lost(error)

    async def _join_again(self, why: str) -> None:
        """Join with a fresh token within rejoin_timeout; the link is lost if that fails."""
        assert self.token_source is not None
        old, self._room = self._room, None
        self._robot_present = False
        reader, self._reader = self._reader, None
        if reader is not None:
            reader.cancel()
        if old is not None:
            await leave_room(old, timeout=1.0)
        try:
            room, url = await rejoin(
                self._new_room,
                self.token_source,
                timeout_s=self.rejoin_timeout,
                connect_timeout_s=self.connect_timeout,
            )
        except LinkError as error:
            if not self._closing:
                self._lose(LinkError(f"{why}, and {error}"))
            return
        finally:
            self._rejoin_task = None
        if self._closing:
            await leave_room(room)
            return
        self._room, self.url = room, url
        log.info("joined room %s again as %s", self.room_name, room.local_participant.identity)
        for participant in room.remote_participants.values():
            self._on_participant_connected(participant)

    # ------------------------------------------------------------- internals
    async def _read_telemetry(self, track: rtc.RemoteDataTrack) -> None:
        stream = track.subscribe()
        try:
            async for frame in stream:
                if self._sink is not None:
                    self._sink.on_telemetry(frame.payload, now_us())
                # Let the readers it woke run before asking the SDK for the next
                # frame: that request is a synchronous native call (~0.1 ms).
                await asyncio.sleep(0)
        except rtc.SubscribeDataTrackError as exc:
            log.warning("telemetry subscription from %s ended: %s", track.publisher_identity, exc)
        finally:
            stream.close()

    def _robot_gone(self) -> None:
        self._rejoin_timer = None
        if self._robot_present or self._closing or self._sink is None:
            return
        self._lost = RobotLeft(
            f"robot {self._robot} left room {self.room_name} and did not return "
            f"within {self.rejoin_timeout:g} s"
        )
        self._sink.on_link_lost(self._lost)

    def _cancel_rejoin_timer(self) -> None:
        if self._rejoin_timer is not None:
            self._rejoin_timer.cancel()
            self._rejoin_timer = None


def _room_of(token: str) -> str:
    """The room a token names, for messages; "?" when it cannot be read (open() says why)."""
    try:
        return read_claims(token).room or "?"
    except AsimovError:
        return "?"
