"""`MotionGuard`: the one list of reasons a running motion must end, checked before every send.

A motion (walk, a trajectory, the dashboard's teleop) takes a guard when it
starts. Before each command it calls `check()`, which raises when:

- another client sent `asimov stop` since the guard was taken (StoppedByPeer, exit 4);
  or `asimov damp`, which sends the same stop marked DAMP: then `damped_by` names
  it, and the motion's last word must not undo the DAMP (no STAND);
- the link was interrupted (the SDK reconnecting) since then: motion never
  resumes across a reconnect, even once telemetry is fresh again (LinkInterrupted);
- telemetry is not fresh: nothing for more than the session's `stale_after`
  (0.5 s, the vendor SDK's threshold; LinkInterrupted);
- the robot went limp: telemetry reports DAMP after it reported STAND or MOVE
  during this motion (a fall, a motor over temperature, a session timeout, or
  someone's `asimov damp`; RobotWentLimp). Sending on would be wrong: the
  firmware accepts a trajectory in DAMP and engages PD on the limp robot;
- the link is lost for good (the link's own error);
- a tap failed: the recording this motion was writing cannot be written
  (`session.fault`, RecordingFailed);
- the robot's firmware restarted (SDK protocol: a new `firmware_epoch_id`,
  a state sequence or firmware clock that fell back; RobotRestarted, exit 1):
  held motion is released, as the vendor SDK does.

Between sends, `pause()` sleeps but wakes at once on a stop, interruption or loss.
"""

from __future__ import annotations

from asimov_cli.model.modes import RobotMode
from asimov_cli.model.state import LinkHealth
from asimov_cli.session.errors import LinkInterrupted, RobotWentLimp, StoppedByPeer
from asimov_cli.session.sdk import RobotRestarted
from asimov_cli.session.session import RobotSession


class MotionGuard:
    """Snapshot of the session's stop and interruption counters when a motion starts."""

    def __init__(self, session: RobotSession) -> None:
        self.session = session
        self._stops = session.stop_count
        self._interruptions = session.interruption_count
        self._restarts = session.state_watch.restarts
        self._was_active = False  # seen in STAND or MOVE since the motion started
        self.went_limp = False
        self.damped_by: str | None = None  # "stopped by bob, who sent DAMP"
        self.check_mode()

    def check_mode(self) -> None:
        """Update `went_limp` from the latest frame, without raising."""
        latest = self.session.latest
        if latest is None:
            return
        mode = latest.mode
        if mode in (RobotMode.STAND, RobotMode.MOVE):
            self._was_active = True
        elif mode.limp and self._was_active:
            self.went_limp = True

    def check(self) -> None:
        """Raise the reason this motion must end now, if there is one."""
        session = self.session
        session.raise_if_lost()
        if session.fault is not None:
            raise session.fault
        stop = session.last_stop
        if session.stop_count > self._stops and stop is not None:
            if stop.damp:
                self.damped_by = stop.by()
            raise StoppedByPeer(stop.by())
        if session.interruption_count > self._interruptions:
            raise LinkInterrupted(
                f"the link to the robot was interrupted ({session.last_interruption}); "
                "motion ended and is not resumed"
            )
        watch = session.state_watch
        if watch.restarts > self._restarts:
            raise RobotRestarted(f"robot restarted ({watch.last_restart}); motion released")
        self.check_mode()
        if self.went_limp:
            raise RobotWentLimp(
                "the robot went to DAMP during the motion (see `asimov alerts`); motion ended"
            )
        health = session.health
        if health is not LinkHealth.FRESH:
            age = session.age_s
            seen = f"no telemetry for {age:.1f} s" if age is not None else "no telemetry yet"
            raise LinkInterrupted(
                f"telemetry went {health} ({seen}; stale after {session.stale_after:g} s); "
                "motion ended"
            )

    async def pause(self, seconds: float) -> None:
        """Sleep `seconds`, waking early on a stop, an interruption or a lost link."""
        await self.session.wait_for_alarm(seconds)
