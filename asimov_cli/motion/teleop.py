"""Keyboard teleop: held keys become a velocity re-sent at 10 Hz, with every safety path of walk.

The dashboard feeds key presses (and real releases, where the terminal sends
them) to a `Teleop`; its `run()` task does the sending:

- while a drive key is held, its velocity goes out at TELEOP_RATE_HZ, and at
  once when the held keys change; the speed is a step of the soft limits (the
  walk command's, `SoftLimits`), changed with `faster()` / `slower()`;
- when the keys are let go (teleop_keys.HeldKeys decides when), one zero goes
  out, then nothing;
- `stop_now()` (space) drops every key and sends a zero on the next turn of
  the event loop, before the loop can send anything else;
- a motion takes a MotionGuard when it starts, so a stop from another client,
  a link interruption, stale telemetry or a robot gone limp ends it as it ends
  walk, with a zero; held keys are then latched and never resume by themselves;
- nothing moves a robot in DAMP, and nothing is sent while telemetry is not fresh;
- `close()` (leaving the dashboard) sends a zero if a velocity was held, and
  waits for any zero still being delivered (send_final's retries);
- `suspend()` (Ctrl-Z) does the same and latches every key, as a stop does:
  after `fg` nothing moves until a key is pressed anew.

What happened is kept in `status` (a TeleopStatus) for the dashboard to show.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable, Coroutine
from dataclasses import dataclass

from asimov_cli.model.state import LinkHealth
from asimov_cli.model.waits import wait_for
from asimov_cli.motion.damp import DampSent, hold_damp, send_damp
from asimov_cli.motion.ending import MotionResult, ZeroNotDelivered, send_final
from asimov_cli.motion.guard import MotionGuard
from asimov_cli.motion.limits import TELEOP_DEFAULT_STEP, TELEOP_RATE_HZ, TELEOP_SPEED_STEPS
from asimov_cli.motion.teleop_keys import VX, VY, VYAW, Drive, HeldKeys
from asimov_cli.motion.walk import SoftLimits
from asimov_cli.session.errors import AsimovError
from asimov_cli.session.sdk import VersionSkew
from asimov_cli.session.session import RobotSession
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

DRIVE_KEYS: dict[str, Drive] = {
    "w": Drive(VX, +1),
    "s": Drive(VX, -1),
    "a": Drive(VY, +1),
    "d": Drive(VY, -1),
    "q": Drive(VYAW, +1),
    "e": Drive(VYAW, -1),
    "up": Drive(VX, +1),
    "down": Drive(VX, -1),
    "left": Drive(VY, +1),
    "right": Drive(VY, -1),
}
"""Textual key names and what they drive: w/s forward/back, a/d left/right, q/e turn."""

IDLE_POLL_S = 0.1  # how often an idle loop looks for a stop notice to show


@dataclass
class TeleopStatus:
    """What teleop did last, for the dashboard: the velocity held, the last send, a banner."""

    held: tuple[float, float, float] | None = None
    last_sent: str = "nothing yet"
    banner: str | None = None
    banner_level: str = "info"  # info, warning or error

    def say(self, text: str, level: str = "info") -> None:
        """Show `text` in the banner."""
        self.banner, self.banner_level = text, level


class Teleop:
    """Turns teleop keys into velocity commands on `session`; see the module docstring."""

    def __init__(
        self,
        session: RobotSession,
        limits: SoftLimits | None = None,
        *,
        rate_hz: float = TELEOP_RATE_HZ,
        keys: HeldKeys | None = None,
        on_change: Callable[[], None] = lambda: None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.session = session
        self.limits = limits or SoftLimits()
        self.period = 1.0 / rate_hz
        self.keys = keys or HeldKeys()
        self.step = TELEOP_DEFAULT_STEP
        self.status = TeleopStatus()
        self.on_change = on_change
        self._clock = clock
        self._wake = asyncio.Event()
        self._guard: MotionGuard | None = None  # set while a velocity is held
        self._sent: tuple[float, float, float] | None = None  # the velocity last sent
        self._next_send = 0.0
        self._stops_seen = session.stop_count
        self._finals: set[asyncio.Task[None]] = set()

    # ---------------------------------------------------------------- keys
    @property
    def scale(self) -> float:
        """The speed scale: a fraction of the soft limits."""
        return TELEOP_SPEED_STEPS[self.step]

    @property
    def caps(self) -> tuple[float, float, float]:
        """The speed a held key drives each axis at now (vx, vy, vyaw)."""
        s = self.scale
        return (self.limits.vx * s, self.limits.vy * s, self.limits.vyaw * s)

    def press(self, key: str, at: float | None = None) -> bool:
        """A press or auto-repeat of a Textual key; False when it is not a drive key.

        `at` is when the key arrived (monotonic s), if known; never later than now.
        """
        drive = DRIVE_KEYS.get(key)
        if drive is None:
            return False
        now = self._clock()
        if self.keys.press(key, drive, now if at is None else min(at, now)):
            self._poke()
        return True

    def release(self, key: str) -> None:
        """A real key-up (where the terminal reports them)."""
        if key in DRIVE_KEYS:
            self.keys.release(key)
            self._changed()

    def release_all(self) -> None:
        """The terminal lost focus: no key-up will come, so every key counts as let go."""
        self.keys.release_all()
        self._poke()

    def faster(self) -> None:
        """One speed step up (at most the soft limits)."""
        self.step = min(self.step + 1, len(TELEOP_SPEED_STEPS) - 1)
        self._changed()

    def slower(self) -> None:
        """One speed step down."""
        self.step = max(self.step - 1, 0)
        self._changed()

    def stop_now(self) -> None:
        """Space: drop every key and send a zero now, ahead of anything the loop would send."""
        self.keys.latch_all(self._clock())
        self._end_motion("STOPPED (space)", "warning", always=True)

    async def halt(self) -> None:
        """Before a mode command: drop every key and, if a velocity is held, send its zero first.

        The zero is awaited, so it leaves before the mode command that follows
        (a zero sent after STAND would be a velocity to a standing robot).
        """
        self.keys.latch_all(self._clock())
        if self._sent is None:
            return
        self._sent = None
        self._guard = None
        self.status.held = None
        try:
            command = await self.session.send(codec.zero_velocity())
        except AsimovError as error:
            self.status.say(f"zero not sent: {error}", "error")
        else:
            self.status.last_sent = f"zero seq {command.sequence}"
        self.on_change()

    async def damp(self) -> pb.CloudCommand:
        """After `halt`: DAMP, the stop notice to the room, then a second DAMP (motion/damp.py).

        The second DAMP goes on a task like a final zero, so `settle` (before a
        STAND), `suspend` and `close` wait for it.
        """
        sent = await send_damp(self.session)
        if sent.told:
            self._start_final(self._hold_damp(sent))
        return sent.first

    async def _hold_damp(self, sent: DampSent) -> None:
        try:
            await hold_damp(self.session, sent)
        except AsimovError as error:
            self.status.say(f"second DAMP not sent: {error}", "error")
            self.on_change()

    async def settle(self) -> None:
        """Wait until every zero still being delivered (send_final's retries) is done."""
        while self._finals:
            await asyncio.gather(*self._finals, return_exceptions=True)

    # ---------------------------------------------------------------- loop
    async def run(self) -> None:
        """Send what the held keys ask for until cancelled."""
        while True:
            now = self._clock()
            velocity = self._due(now)
            if velocity is not None:
                await self._send_velocity(velocity, now)
                now = self._clock()
            wait = self._wait_s(now)
            self._wake.clear()
            with contextlib.suppress(TimeoutError):
                await wait_for(self._wake.wait(), max(0.0, wait))

    def _due(self, now: float) -> tuple[float, float, float] | None:
        """The velocity to send now, if one is due; ends the motion when it must end."""
        self._notice_stop()
        signs = self.keys.velocity_signs(now)
        if signs == (0, 0, 0):
            if self._sent is not None:
                self._end_motion(None, "info")
            return None
        refusal = self._refusal()
        if refusal is not None:
            self.keys.latch_all(now)
            self._end_motion(refusal, "warning")
            return None
        if self._guard is None:
            self._guard = MotionGuard(self.session)
        try:
            self._guard.check()
        except AsimovError as error:
            self.keys.latch_all(now)
            self._end_motion(str(error), "error")
            return None
        caps = self.caps
        velocity = (signs[0] * caps[0], signs[1] * caps[1], signs[2] * caps[2])
        if velocity != self._sent or now >= self._next_send:
            return velocity
        return None

    def _wait_s(self, now: float) -> float:
        """Seconds until the loop must look again: the next re-send or key time-out."""
        if self._sent is None:
            return IDLE_POLL_S
        wake_at = self._next_send
        change = self.keys.next_change(now)
        if change is not None:
            wake_at = min(wake_at, change)
        return min(IDLE_POLL_S, wake_at - now)

    def _refusal(self) -> str | None:
        """Why no velocity may be sent now (before a motion starts), or None."""
        session = self.session
        if session.is_lost:
            return "no motion: the link to the robot is lost"
        health = session.health
        if health is not LinkHealth.FRESH:
            label = "LINK LOST" if health is LinkHealth.LOST else str(health).upper()
            return f"no motion: link {label}"
        latest = session.latest
        if self._guard is None and latest is not None and latest.mode.limp:
            return f"no motion: the robot is in {latest.mode} (press t to stand)"
        if self._guard is None:
            try:
                session.check_commandable()
            except VersionSkew as skew:
                return f"no motion: the robot speaks protocol_version {skew.version}, not 1"
        return None

    async def _send_velocity(self, velocity: tuple[float, float, float], now: float) -> None:
        # Awaited, not spawned: at most one velocity is in flight, so a link that
        # blocks sends (the SDK resuming) cannot pile up velocities to send later.
        # session.send checks and encodes before its first await, so a stop_now()
        # that runs while this send waits always carries the newer sequence.
        self._sent = velocity
        self._next_send = now + self.period
        self.status.held = velocity
        try:
            command = await self.session.send(codec.velocity(*velocity))
        except AsimovError as error:
            self.keys.latch_all(self._clock())
            self._end_motion(f"velocity not sent: {error}", "error")
            return
        v = command.velocity
        self.status.last_sent = f"v {v.vx:+.2f} {v.vy:+.2f} {v.vyaw:+.2f} seq {command.sequence}"
        self.on_change()

    def _notice_stop(self) -> None:
        """A stop from another client: a motion ends here, with its zero; idle, it is shown.

        Handled here rather than left to the motion's guard: a stop that comes as
        the key is let go would otherwise end the motion without being named.
        """
        session = self.session
        if session.stop_count != self._stops_seen and session.last_stop is not None:
            self._stops_seen = session.stop_count
            self.keys.latch_all(self._clock())
            why = session.last_stop.by()
            if self._guard is not None:
                self._end_motion(why, "error")
            else:
                self.status.say(why)
                self.on_change()

    def _end_motion(self, why: str | None, level: str, always: bool = False) -> None:
        """A zero if a velocity was sent (or `always`), then idle, saying `why`."""
        if self._sent is not None or always:
            self._send_zero()
        self._sent = None
        self._guard = None
        self.status.held = None
        if why is not None:
            self.status.say(why, level)
        self._changed()

    def _send_zero(self) -> None:
        self._start_final(self._deliver_zero())

    def _start_final(self, delivery: Coroutine[None, None, None]) -> None:
        """Run a last command's delivery on a task of its own, one that `settle` waits for."""
        task = asyncio.ensure_future(delivery)
        self._finals.add(task)
        task.add_done_callback(self._finals.discard)

    async def _deliver_zero(self) -> None:
        result = MotionResult(reason="teleop")

        def sent(command: pb.CloudCommand, final: bool) -> None:
            self.status.last_sent = f"zero seq {command.sequence}"
            if self.status.banner is not None and self.status.banner.startswith("STOPPED"):
                self.status.say(f"STOPPED (space): zero sent, seq {command.sequence}", "warning")
            self.on_change()

        try:
            await send_final(self.session, codec.zero_velocity(), result, sent, cause=None)
        except ZeroNotDelivered as error:
            self.status.say(str(error), "error")
            self.on_change()

    def _poke(self) -> None:
        self._wake.set()

    def _changed(self) -> None:
        """What the dashboard shows changed, and the loop must look again."""
        self.on_change()
        self._poke()

    # --------------------------------------------------------------- close
    async def suspend(self) -> None:
        """Before the process stops (Ctrl-Z): keys latched; a zero if a velocity was held.

        Returns once every zero is delivered. No zero when nothing was held: a
        velocity, even a zero, makes a standing robot walk.
        """
        self.keys.latch_all(self._clock())
        if self._sent is not None:
            self._end_motion("SUSPENDED (ctrl+z): zero sent; press a key to move again", "warning")
        else:
            self.status.say("SUSPENDED (ctrl+z): nothing was moving", "warning")
            self._changed()
        await self.settle()

    async def close(self) -> None:
        """Leaving: a zero if a velocity was held, then wait for every zero to be delivered."""
        if self._sent is not None:
            self._end_motion("leaving", "info")
        await self.settle()

    @property
    def moving(self) -> bool:
        """True while a velocity is held (sent and not yet followed by a zero)."""
        return self._sent is not None
