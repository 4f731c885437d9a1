"""Soft limits: the SDK caps, a saved robot's limits in their place, and flags over both."""

from __future__ import annotations

import pytest

from asimov_cli.motion.walk import SDK_CAP_VX, SDK_CAP_VY, SDK_CAP_VYAW, SoftLimits
from asimov_cli.session.errors import UsageError


def test_without_flags_or_a_saved_robot_the_sdk_caps_apply() -> None:
    assert SoftLimits.from_options() == SoftLimits(SDK_CAP_VX, SDK_CAP_VY, SDK_CAP_VYAW)


def test_a_saved_robots_limits_replace_the_caps_and_a_flag_still_overrides() -> None:
    saved = (0.2, 0.1, 0.3)
    assert SoftLimits.from_options(saved=saved) == SoftLimits(0.2, 0.1, 0.3)
    assert SoftLimits.from_options(0.35, saved=saved) == SoftLimits(0.35, 0.1, 0.3)
    limits = SoftLimits.from_options(saved=saved)
    with pytest.raises(UsageError, match=r"above the soft limit 0\.2 m/s"):
        limits.check(0.3, 0.0, 0.0)


def test_nothing_goes_beyond_the_wire() -> None:
    assert SoftLimits.from_options(saved=(9.0, 9.0, 9.0)) == SoftLimits(2.0, 1.0, 2.0)
    with pytest.raises(UsageError, match="at most the wire's 2"):
        SoftLimits.from_options(2.5, saved=(0.2, 0.1, 0.3))
