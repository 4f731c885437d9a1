"""Motor temperature thresholds and levels: the values, with no file and no UI.

The defaults are the facts' (§3): the vendor's example guard warns at 60 °C,
the firmware's overtemperature trips at 80 °C and clears at 70 °C. The
dashboard reads a user's own from `dashboard.toml` (asimov_cli.tui.thresholds);
`asimov status` judges a hot joint by the same values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from enum import StrEnum

PLAUSIBLE_MIN_C = -50.0
PLAUSIBLE_MAX_C = 200.0
"""A motor reading outside this range is a broken sensor or a bad frame, not a temperature."""


class TempLevel(StrEnum):
    """How worrying one motor temperature is."""

    OK = "ok"
    WARM = "warm"  # at or over the warning level
    HOT = "hot"  # at or over the clear point: the firmware would still be tripped here
    TRIP = "trip"  # at or over the overtemperature trip
    INVALID = "invalid"  # NaN, infinite, or outside PLAUSIBLE_MIN_C..PLAUSIBLE_MAX_C


@dataclass(frozen=True)
class TempThresholds:
    """Warning, clear and trip temperatures in °C; checked when made."""

    warn_c: float = 60.0
    clear_c: float = 70.0
    trip_c: float = 80.0

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{field.name} must be a number of °C, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{field.name} must be a finite number of °C, got {value!r}")
        if not self.warn_c < self.trip_c:
            raise ValueError(f"warn_c ({self.warn_c:g}) must be below trip_c ({self.trip_c:g})")
        if not self.clear_c <= self.trip_c:
            raise ValueError(
                f"clear_c ({self.clear_c:g}) must not be above trip_c ({self.trip_c:g})"
            )

    def level(self, temp_c: float) -> TempLevel:
        """The level of one reading; INVALID for NaN, infinity or an implausible value."""
        # `not a <= x <= b` is also true for NaN.
        if not PLAUSIBLE_MIN_C <= temp_c <= PLAUSIBLE_MAX_C:
            return TempLevel.INVALID
        if temp_c >= self.trip_c:
            return TempLevel.TRIP
        if temp_c >= self.clear_c:
            return TempLevel.HOT
        if temp_c >= self.warn_c:
            return TempLevel.WARM
        return TempLevel.OK
