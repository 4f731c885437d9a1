"""Motor temperature thresholds: the file that changes them.

The values and levels live in asimov_cli.model.temperature (re-exported here),
so `asimov status` judges a hot joint as the dashboard does. A user changes
them in `dashboard.toml`, next to `profiles.toml` in the asimov config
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
from dataclasses import fields
from pathlib import Path

from asimov_cli.config_dir import config_dir
from asimov_cli.model.temperature import (
    PLAUSIBLE_MAX_C,
    PLAUSIBLE_MIN_C,
    TempLevel,
    TempThresholds,
)

__all__ = [
    "DASHBOARD_FILE_NAME",
    "PLAUSIBLE_MAX_C",
    "PLAUSIBLE_MIN_C",
    "TEMPERATURE_TABLE",
    "TempLevel",
    "TempThresholds",
    "dashboard_config_path",
    "load_thresholds",
    "thresholds_from_table",
]

DASHBOARD_FILE_NAME = "dashboard.toml"
TEMPERATURE_TABLE = "temperature"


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
