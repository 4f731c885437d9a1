"""`BothLanes`: one simulated robot on its UDP lane and in its LiveKit room at once (hybrid).

A real edge is on both: commands may come from either lane, state goes out on
each at its own rate (200 Hz on UDP, 10 Hz on the room's `state` track). The
robot pushes every frame here; every frame goes to UDP and every `room_every`th
to the room, as is. So the room's frames are the robot's own, with its one
state sequence: a watcher of the room sees it step by `room_every` (the
simulator's choice; the edge does not publish how it numbers the room's
state). The SDK protocol has no system events: `send_event` goes nowhere.

It names no lane's library: the two endpoints are given, built by the caller.
"""

from __future__ import annotations

from asimov_cli.session.media import RobotMedia
from asimov_cli.session.transport import CommandHandler, RobotEndpoint


class BothLanes(RobotEndpoint):
    """`udp` and `room` as one robot endpoint; `room_every`: one frame in N goes to the room.

    `open` opens UDP first (a busy port fails before the robot joins the room)
    and closes it again if the room fails. `push_telemetry` is True when UDP
    took the frame. Counters: `room_pushed`, `room_refused`.
    """

    def __init__(self, udp: RobotEndpoint, room: RobotEndpoint, *, room_every: int) -> None:
        if room_every < 1:
            raise ValueError(f"room_every must be 1 or more, got {room_every}")
        self.udp = udp
        self.room = room
        self.room_every = room_every
        self.room_pushed = 0
        self.room_refused = 0
        self._frames = 0

    async def open(self, on_command: CommandHandler) -> None:
        await self.udp.open(on_command)
        try:
            await self.room.open(on_command)
        except BaseException:
            await self.udp.close()
            raise

    def push_telemetry(self, payload: bytes) -> bool:
        sent = self.udp.push_telemetry(payload)
        if self._frames % self.room_every == 0:
            if self.room.push_telemetry(payload):
                self.room_pushed += 1
            else:
                self.room_refused += 1
        self._frames += 1
        return sent

    async def send_event(self, payload: bytes) -> None:
        """The SDK protocol has no system events: nothing is sent."""

    @property
    def media(self) -> RobotMedia | None:
        """The room's: camera, microphone and speaker go over LiveKit, never UDP."""
        return self.room.media

    async def close(self) -> None:
        try:
            await self.room.close()
        finally:
            await self.udp.close()
