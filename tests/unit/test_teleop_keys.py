"""HeldKeys: which teleop keys count as held, from presses, repeats and real releases."""

from __future__ import annotations

from asimov_cli.motion.limits import TELEOP_DEADMAN_S, TELEOP_FIRST_REPEAT_S, TELEOP_TAP_S
from asimov_cli.motion.teleop_keys import VX, VY, VYAW, Drive, HeldKeys

W = Drive(VX, +1)
S = Drive(VX, -1)
A = Drive(VY, +1)
Q = Drive(VYAW, +1)


def hold(keys: HeldKeys, key: str, drive: Drive, start: float, until: float) -> float:
    """A key held from `start`: the first press, a 0.5 s repeat delay, then repeats every 33 ms."""
    keys.press(key, drive, start)
    t = start + 0.5
    while t <= until:
        keys.press(key, drive, t)
        t += 0.033
    return t - 0.033  # the last repeat


def test_a_tap_moves_for_the_tap_time_only() -> None:
    keys = HeldKeys()
    assert keys.press("w", W, 10.0)
    assert keys.velocity_signs(10.0) == (1, 0, 0)
    assert keys.velocity_signs(10.0 + TELEOP_TAP_S - 0.01) == (1, 0, 0)
    assert keys.next_change(10.0) == 10.0 + TELEOP_TAP_S
    assert keys.velocity_signs(10.0 + TELEOP_TAP_S) == (0, 0, 0)


def test_a_held_key_stays_held_through_the_repeat_delay_and_stops_by_the_deadman() -> None:
    keys = HeldKeys()
    last = hold(keys, "w", W, 0.0, 3.0)
    for t in (0.1, 0.45, 0.55, 1.0, 2.0, last):
        assert keys.velocity_signs(t) == (1, 0, 0), t
    assert keys.next_change(last) == last + TELEOP_DEADMAN_S
    assert keys.velocity_signs(last + TELEOP_DEADMAN_S - 0.001) == (1, 0, 0)
    assert keys.velocity_signs(last + TELEOP_DEADMAN_S) == (0, 0, 0)


def test_a_repeat_after_the_tap_ended_resumes_within_the_first_repeat_window() -> None:
    keys = HeldKeys(tap_s=0.3)
    keys.press("w", W, 0.0)
    assert keys.velocity_signs(0.35) == (0, 0, 0)
    keys.press("w", W, 0.4)  # a slow terminal's first repeat
    assert keys.velocity_signs(0.5) == (1, 0, 0)
    keys.press("w", W, 5.0)  # long after: a new tap, not a repeat
    assert keys.next_change(5.0) == 5.0 + 0.3


def test_opposite_keys_cancel_and_axes_combine() -> None:
    keys = HeldKeys()
    keys.press("w", W, 0.0)
    keys.press("s", S, 0.0)
    keys.press("a", A, 0.0)
    keys.press("q", Q, 0.0)
    assert keys.velocity_signs(0.1) == (0, 1, 1)
    keys.press("up", W, 0.0)  # w and the up arrow do not add up past one step
    assert keys.velocity_signs(0.1)[VX] in (0, 1)


def test_a_key_held_across_a_stop_does_not_resume_until_let_go() -> None:
    keys = HeldKeys()
    last = hold(keys, "w", W, 0.0, 1.0)
    assert keys.latch_all(last)
    t = last
    while t < 3.0:  # still held: repeats keep coming
        t += 0.033
        assert not keys.press("w", W, t)
        assert keys.velocity_signs(t) == (0, 0, 0)
    # A repeat held back by a busy event loop is still the same hold.
    t += TELEOP_DEADMAN_S + 0.1
    assert not keys.press("w", W, t)
    # Let go (no repeat for the first-repeat time), then press again: it moves.
    t += TELEOP_FIRST_REPEAT_S + 0.01
    assert keys.velocity_signs(t) == (0, 0, 0)
    assert keys.press("w", W, t)
    assert keys.velocity_signs(t) == (1, 0, 0)


def test_a_stop_during_the_repeat_delay_still_latches_the_held_key() -> None:
    keys = HeldKeys()
    keys.press("w", W, 0.0)
    assert keys.latch_all(0.2)
    # The terminal's first repeat comes 0.5 s after the press: still the same hold.
    assert not keys.press("w", W, 0.5)
    assert not keys.press("w", W, 0.533)
    assert keys.velocity_signs(0.6) == (0, 0, 0)
    # A press long after is a new press.
    later = 0.533 + TELEOP_FIRST_REPEAT_S + 0.01
    assert keys.press("w", W, later)


def test_latch_all_reports_whether_anything_was_held() -> None:
    keys = HeldKeys()
    assert not keys.latch_all(0.0)
    keys.press("w", W, 0.0)
    assert not keys.latch_all(TELEOP_TAP_S + 0.1)  # the tap had ended


def test_real_releases_hold_a_key_until_it_is_released() -> None:
    keys = HeldKeys()
    keys.press("w", W, 0.0)
    keys.release("w")
    assert keys.real_releases
    assert keys.velocity_signs(0.0) == (0, 0, 0)
    keys.press("w", W, 1.0)
    keys.press("a", A, 1.1)  # two keys at once: only the last one repeats
    assert keys.velocity_signs(30.0) == (1, 1, 0)
    assert keys.next_change(30.0) is None
    keys.release("w")
    assert keys.velocity_signs(30.0) == (0, 1, 0)
    keys.latch_all(30.0)
    assert not keys.press("a", A, 31.0)  # latched until its release
    keys.release("a")
    assert keys.press("a", A, 32.0)


def test_release_all_forgets_every_key() -> None:
    keys = HeldKeys()
    keys.press("w", W, 0.0)
    keys.release_all()
    assert keys.velocity_signs(0.0) == (0, 0, 0)
