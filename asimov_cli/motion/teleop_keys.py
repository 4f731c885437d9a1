"""Which teleop keys are held: from key presses alone, or real releases where a terminal has them.

Terminals send no key-up. A key held down arrives as one press, then, after
the terminal's auto-repeat delay, as a stream of repeated presses. So:

- a first press moves for TELEOP_TAP_S (a tap), unless a repeat follows;
- a second press within TELEOP_FIRST_REPEAT_S of the first, or any press while
  the key is held, is a repeat: the key stays held until TELEOP_DEADMAN_S after
  its latest repeat (a deadman: a lost key-up stops the robot within 0.3 s);
- where the terminal reports real releases (the Kitty keyboard protocol), the
  first release seen switches to them: a key is held from press to release;
- `latch_all()` (space, a stop from another client, a link loss) drops every
  held key, and a key that was held stays ignored until it has been let go:
  a key held across a stop never resumes motion by itself (let go means no
  repeat for TELEOP_FIRST_REPEAT_S, or its release).

Standard library only, and no clock of its own: every call takes `now`
(monotonic seconds), so the rules are tested without sleeping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from asimov_cli.motion.limits import TELEOP_DEADMAN_S, TELEOP_FIRST_REPEAT_S, TELEOP_TAP_S

VX, VY, VYAW = 0, 1, 2


@dataclass(frozen=True)
class Drive:
    """What a teleop key does: push one velocity axis (VX, VY or VYAW) one way (+1 or -1)."""

    axis: int
    sign: int


@dataclass
class _Key:
    drive: Drive
    first: float
    last: float
    repeating: bool = False
    latched: bool = False  # stopped while held: ignored until let go


class HeldKeys:
    """The teleop keys held down now, inferred from presses; see the module docstring."""

    def __init__(
        self,
        *,
        tap_s: float = TELEOP_TAP_S,
        first_repeat_s: float = TELEOP_FIRST_REPEAT_S,
        deadman_s: float = TELEOP_DEADMAN_S,
    ) -> None:
        self.tap_s = tap_s
        self.first_repeat_s = first_repeat_s
        self.deadman_s = deadman_s
        self.real_releases = False
        self._keys: dict[str, _Key] = {}

    def press(self, key: str, drive: Drive, now: float) -> bool:
        """A press (or an auto-repeat) of `key`; True when it counts as held (not latched)."""
        known = self._keys.get(key)
        if known is not None and known.latched:
            if self._let_go(known, now):
                known = None  # it was let go since the stop: a new press
            else:
                known.last = now
                known.repeating = known.repeating or now - known.first <= self.first_repeat_s
                return False
        if known is not None and self._is_repeat(known, now):
            known.repeating = True
            known.last = now
            return True
        self._keys[key] = _Key(drive, now, now)
        return True

    def release(self, key: str) -> None:
        """A real key-up (Kitty protocol): from now on keys are held until released."""
        self.real_releases = True
        self._keys.pop(key, None)

    def release_all(self) -> None:
        """Forget every key (the terminal lost focus: no release will come)."""
        self._keys.clear()

    def latch_all(self, now: float) -> bool:
        """Drop every held key until it is let go; True when one was held."""
        held = False
        for known in self._keys.values():
            if not known.latched and self._held(known, now):
                held = True
            known.latched = True
        return held

    def velocity_signs(self, now: float) -> tuple[int, int, int]:
        """Per axis, +1, -1 or 0 from the keys held now (opposite keys cancel)."""
        signs = [0, 0, 0]
        for known in self._expire(now):
            signs[known.drive.axis] += known.drive.sign
        return (_clip(signs[VX]), _clip(signs[VY]), _clip(signs[VYAW]))

    def next_change(self, now: float) -> float | None:
        """When the next held key times out (monotonic s); None when none will by itself."""
        ends = [self._ends(known) for known in self._expire(now)]
        finite = [end for end in ends if math.isfinite(end)]
        return min(finite) if finite else None

    def _expire(self, now: float) -> list[_Key]:
        """The keys held now; forgets keys that have surely been let go."""
        held = []
        for key, known in list(self._keys.items()):
            if not known.latched and self._held(known, now):
                held.append(known)
            elif self._let_go(known, now):
                del self._keys[key]
            # else: not held now, but its first repeat may still come (or it is latched)
        return held

    def _is_repeat(self, known: _Key, now: float) -> bool:
        if known.repeating or self.real_releases:
            return self._held(known, now)
        return now - known.first <= self.first_repeat_s

    def _held(self, known: _Key, now: float) -> bool:
        return now < self._ends(known)

    def _ends(self, known: _Key) -> float:
        if self.real_releases:
            return math.inf
        if known.repeating:
            return known.last + self.deadman_s
        return known.first + self.tap_s

    def _let_go(self, known: _Key, now: float) -> bool:
        """True when a key has surely been let go: no repeat for long enough (or its release).

        A latched key needs the longer silence even once it repeats: a busy
        event loop can hold repeats back for a few hundred ms, and a held key
        must not look let go, then pressed again, and resume after a stop.
        """
        if self.real_releases:
            return False  # only its release frees it
        quiet = self.deadman_s if known.repeating and not known.latched else self.first_repeat_s
        return now - known.last > quiet


def _clip(value: int) -> int:
    return max(-1, min(1, value))
