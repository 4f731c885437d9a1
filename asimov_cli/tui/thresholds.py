"""Motor temperature thresholds: the one place they live, and the file that changes them.

The defaults are the facts' (§3): the vendor's example guard warns at 60 °C,
the firmware's overtemperature trips at 80 °C and clears at 70 °C. A user
changes them in `dashboard.toml`, next to `profiles.toml` in the asimov config
directory (`$ASIMOV_CONFIG_DIR`, else the user config dir, e.g. ~/.config/asimov):

    [temperature]
    warn_c = 55.0
    clear_c = 70.0
    trip_c = 80.0

Any key may be left out (it keeps its default). Other tables in the file are
not this module's and are left alone. No Textual, no Rich: the standard library and platformdirs.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from enum import StrEnum
from pathlib import Path

from asimov_cli.config_dir import config_dir

DASHBOARD_FILE_NAME = "dashboard.toml"
TEMPERATURE_TABLE = "temperature"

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


def dashboard_config_path(env: Mapping[str, str]) -> Path:
    """Where `dashboard.toml` is: the directory `profiles.toml` is looked up in."""
    return config_dir(env) / DASHBOARD_FILE_NAME


def load_thresholds(env: Mapping[str, str]) -> TempThresholds:
    """The thresholds from `dashboard.toml`, or the defaults when there is no such file.

    A file that cannot be read or parsed, an unknown key in `[temperature]`,
    or a value that is not a number or breaks the rules of TempThresholds
    raises ValueError with one line naming the file and the key.
    """
    path = dashboard_config_path(env)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return TempThresholds()
    except OSError as error:
        raise ValueError(f"{path}: cannot be read: {error.strerror or error}") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None
    return thresholds_from_table(path, data.get(TEMPERATURE_TABLE))


def thresholds_from_table(path: Path, table: object) -> TempThresholds:
    """TempThresholds from the parsed `[temperature]` table (None: all defaults)."""
    if table is None:
        return TempThresholds()
    if not isinstance(table, dict):
        raise ValueError(f"{path}: {TEMPERATURE_TABLE} must be a table ([{TEMPERATURE_TABLE}])")
    known = tuple(field.name for field in fields(TempThresholds))
    values: dict[str, float] = {}
    for key, value in table.items():
        name = f"{TEMPERATURE_TABLE}.{key}"
        if key not in known:
            raise ValueError(f"{path}: unknown key {name} (known: {', '.join(known)})")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{path}: {name} must be a number of °C, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{path}: {name} must be a finite number of °C, got {value!r}")
        values[key] = float(value)
    try:
        return TempThresholds(**values)
    except ValueError as error:
        raise ValueError(f"{path}: [{TEMPERATURE_TABLE}] {error}") from None
