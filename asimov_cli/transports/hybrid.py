"""The hybrid lane: driving over UDP, the robot's LiveKit room beside it for media and notices.

    transport = HybridTransport(UdpTransport("10.0.0.5"), LiveKitTransport(url, token))
    transport = HybridTransport(UdpTransport("10.0.0.5"), sign_in=through_the_manager)

Commands and state go over UDP (its version gate, its sockets, its first
state), which opens first; then the room (with `sign_in`, only then is it
asked for: a manager is not asked for a token before the robot's version
was read). A room that cannot be joined closes
UDP again and its error ends the command. Once both are open the lanes fail
apart: the room's state frames are not read (UDP's are; they are counted in
`room_telemetry_dropped`), and a room that is lost or drops out only logs a
warning, since driving goes on over UDP; lost UDP state stops a motion as it
always does (the session's stale and lost rules). Notices (`asimov stop`) go
to the room, the system-info RPC is the room's, falling back to the version
answer UDP's gate read.

The manager's role (control or observe) covers the room only: UDP is
unauthenticated, so a hybrid link is never watch-only; `room_watch_only`
tells what the room allows (the speaker needs control).
"""

from __future__ import annotations

import logging
from collections.abc import Awaitable, Callable

from asimov_cli.model.text import escape_control
from asimov_cli.session.errors import LinkError, ObserveOnly
from asimov_cli.session.media import (
    DEFAULT_MEDIA_TIMEOUT_S,
    AudioHandler,
    MediaLink,
    MediaSubscription,
    Speaker,
    VideoHandler,
)
from asimov_cli.session.transport import Transport, TransportSink
from asimov_cli.transports.udp import UdpTransport
from asimov_cli.wire.protocols import WireProtocol

log = logging.getLogger(__name__)


class HybridTransport(Transport):
    """UDP for commands and state, `room` (a LiveKit transport) for media, notices and RPC."""

    def __init__(
        self,
        udp: UdpTransport,
        room: Transport | None = None,
        *,
        sign_in: Callable[[], Awaitable[Transport]] | None = None,
    ) -> None:
        if (room is None) == (sign_in is None):
            raise ValueError("give the room, or how to sign in to it")
        self.udp = udp
        self._room = room
        self._sign_in = sign_in
        self.room_lost = False
        self.room_interruptions = 0
        self.room_telemetry_dropped = 0
        self._media: MediaLink | None = None

    async def open(self, sink: TransportSink) -> None:
        """Open UDP (gate, sockets, first state), then the room; a failed room closes UDP."""
        await self.udp.open(sink)
        try:
            if self._room is None:
                assert self._sign_in is not None
                self._room = await self._sign_in()
            await self._room.open(_RoomSink(self, sink))
            room_media = self._room.media
            self._media = _RoomMedia(room_media, self) if room_media is not None else None
        except BaseException:
            await self.udp.close()
            raise

    @property
    def room(self) -> Transport:
        """The room's transport (once signed in)."""
        if self._room is None:
            raise LinkError("the robot's room is not joined yet")
        return self._room

    async def close(self) -> None:
        """Close the room, then UDP; safe to call twice and after a failed open."""
        try:
            if self._room is not None:
                await self._room.close()
        finally:
            await self.udp.close()

    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        await self.udp.send_command(payload, lossy=lossy)

    async def send_notice(self, topic: str, payload: bytes) -> bool:
        """To the other clients in the room; once the room is lost, to this machine's (as UDP)."""
        if self.room_lost:
            return await self.udp.send_notice(topic, payload)
        return await self.room.send_notice(topic, payload)

    async def system_info(self) -> str | None:
        """The room's `edge.getSystemInfo`, else (no RPC, failed, lost) the /api/version answer."""
        if not self.room_lost:
            try:
                answer = await self.room.system_info()
            except LinkError as exc:
                log.info("edge.getSystemInfo over the room failed (%s): using /api/version", exc)
            else:
                if answer is not None:
                    return answer
        return await self.udp.system_info()

    def room_gone(self, why: str, *, lost: bool) -> None:
        """The room dropped out or is lost: say so once per event; driving goes on."""
        if lost:
            self.room_lost = True
        else:
            self.room_interruptions += 1
        state, until = ("was lost", "") if lost else ("dropped", " until it is back")
        log.warning(
            "the room %s %s (%s): driving goes on over UDP; camera, microphone and speaker "
            "are gone%s",
            escape_control(self.room.description),
            state,
            escape_control(why),
            until,
        )

    @property
    def description(self) -> str:
        room = self._room.description if self._room is not None else "its room"
        return f"robot at {self.udp.host} over UDP, with {room} for media"

    def metadata(self) -> dict[str, str]:
        """UDP's facts, and the room's under `room_` (its `source` as `room_source`)."""
        room = self._room.metadata() if self._room is not None else {}
        about = {f"room_{key}": value for key, value in room.items()}
        about.update(self.udp.metadata())
        about["source"] = "hybrid"
        return about

    @property
    def watch_only(self) -> bool:
        return False

    @property
    def room_watch_only(self) -> bool:
        """True when the room's credential may only watch (no speaker, no RPC, no notices)."""
        return self._room is not None and self._room.watch_only

    @property
    def media(self) -> MediaLink | None:
        """The room's camera, microphone and speaker; None until the room is open.

        Once the room is lost its readers see no more frames (UDP carries no media).
        """
        return self._media

    @property
    def protocol(self) -> WireProtocol:
        return self.udp.protocol

    @property
    def commands_track(self) -> bool:
        return False

    @property
    def receives_state(self) -> bool:
        return self.udp.receives_state


class _RoomSink:
    """What the room delivers: notices and events pass, state and link loss stay in the lane."""

    def __init__(self, owner: HybridTransport, sink: TransportSink) -> None:
        self._owner = owner
        self._sink = sink

    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        self._owner.room_telemetry_dropped += 1  # state comes over UDP, at 200 Hz

    def on_event(self, payload: bytes, received_us: int) -> None:
        self._sink.on_event(payload, received_us)

    def on_link_lost(self, error: Exception) -> None:
        self._owner.room_gone(str(error), lost=True)

    def on_link_interrupted(self, reason: str) -> None:
        self._owner.room_gone(reason, lost=False)

    def on_notice(self, topic: str, payload: bytes, sender: str) -> None:
        self._sink.on_notice(topic, payload, sender)

    def on_source_ended(self) -> None:
        """A room never ends as a recording does: nothing to pass on."""

    def backlog(self) -> int:
        return self._sink.backlog()

    def readers(self) -> int:
        return self._sink.readers()


class _RoomMedia(MediaLink):
    """The room's media, with the speaker refused when the room's credential only watches."""

    def __init__(self, media: MediaLink, owner: HybridTransport) -> None:
        self._media = media
        self._owner = owner

    def cameras(self) -> list[str]:
        return self._media.cameras()

    async def watch_camera(
        self,
        on_frame: VideoHandler,
        *,
        camera: str | None = None,
        timeout: float = DEFAULT_MEDIA_TIMEOUT_S,
    ) -> MediaSubscription:
        return await self._media.watch_camera(on_frame, camera=camera, timeout=timeout)

    async def listen(
        self, on_chunk: AudioHandler, *, timeout: float = DEFAULT_MEDIA_TIMEOUT_S
    ) -> MediaSubscription:
        return await self._media.listen(on_chunk, timeout=timeout)

    async def open_speaker(self, sample_rate: int, channels: int) -> Speaker:
        if self._owner.room_watch_only:
            raise ObserveOnly(
                "the room's credential may only watch: the robot's speaker needs a control "
                "credential; nothing was published"
            )
        return await self._media.open_speaker(sample_rate, channels)
