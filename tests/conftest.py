"""Test-wide settings: Hypothesis profiles for a shared, noisy machine."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

# No per-example deadline: timing on a shared machine is not what these tests check.
settings.register_profile(
    "default", deadline=None, suppress_health_check=[HealthCheck.too_slow], max_examples=100
)
# CI replays the same examples every run, so a red build is never a dice roll.
settings.register_profile("ci", parent=settings.get_profile("default"), derandomize=True)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "default")
)
