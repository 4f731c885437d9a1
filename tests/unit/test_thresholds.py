"""Temperature thresholds: levels, and `dashboard.toml` in the asimov config directory."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from asimov_cli.profiles import profile_path
from asimov_cli.tui.thresholds import (
    TempLevel,
    TempThresholds,
    dashboard_config_path,
    load_thresholds,
)


@pytest.mark.parametrize(
    ("temp_c", "level"),
    [
        (25.0, TempLevel.OK),
        (59.9, TempLevel.OK),
        (60.0, TempLevel.WARM),
        (69.9, TempLevel.WARM),
        (70.0, TempLevel.HOT),
        (80.0, TempLevel.TRIP),
        (150.0, TempLevel.TRIP),
        (math.nan, TempLevel.INVALID),
        (math.inf, TempLevel.INVALID),
        (-math.inf, TempLevel.INVALID),
        (-60.0, TempLevel.INVALID),
        (250.0, TempLevel.INVALID),
    ],
)
def test_levels_with_the_defaults(temp_c: float, level: TempLevel) -> None:
    assert TempThresholds().level(temp_c) is level


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"warn_c": 80.0}, "warn_c"),
        ({"clear_c": 85.0}, "clear_c"),
        ({"trip_c": math.nan}, "trip_c"),
        ({"warn_c": True}, "warn_c"),
    ],
)
def test_bad_thresholds_are_refused(fields: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TempThresholds(**fields)  # type: ignore[arg-type]


def write(tmp_path: Path, text: str) -> dict[str, str]:
    (tmp_path / "dashboard.toml").write_text(text, encoding="utf-8")
    return {"ASIMOV_CONFIG_DIR": str(tmp_path)}


@pytest.mark.parametrize("configured", [True, False])
def test_the_file_sits_next_to_the_profiles(tmp_path: Path, configured: bool) -> None:
    env = {"ASIMOV_CONFIG_DIR": str(tmp_path)} if configured else {"ASIMOV_CONFIG_DIR": ""}
    assert dashboard_config_path(env) == profile_path(env).with_name("dashboard.toml")
    if configured:
        assert dashboard_config_path(env) == tmp_path / "dashboard.toml"


def test_no_file_means_the_defaults(tmp_path: Path) -> None:
    assert load_thresholds({"ASIMOV_CONFIG_DIR": str(tmp_path)}) == TempThresholds()


def test_the_file_changes_some_thresholds(tmp_path: Path) -> None:
    env = write(tmp_path, "[temperature]\nwarn_c = 55\ntrip_c = 78.5\n\n[teleop]\nother = 1\n")
    assert load_thresholds(env) == TempThresholds(warn_c=55.0, clear_c=70.0, trip_c=78.5)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[temperature]\nwarn_c = 'hot'\n", "temperature.warn_c must be a number"),
        ("[temperature]\nwarn_c = true\n", "temperature.warn_c must be a number"),
        ("[temperature]\ntrip_c = nan\n", "temperature.trip_c must be a finite"),
        ("[temperature]\nwarn = 50\n", "unknown key temperature.warn"),
        ("[temperature]\nwarn_c = 90\n", "warn_c .* must be below trip_c"),
        ("temperature = 5\n", "temperature must be a table"),
        ("[temperature\n", "not valid TOML"),
    ],
)
def test_a_bad_file_names_the_file_and_the_key(tmp_path: Path, text: str, message: str) -> None:
    env = write(tmp_path, text)
    with pytest.raises(ValueError, match=message) as raised:
        load_thresholds(env)
    assert str(tmp_path / "dashboard.toml") in str(raised.value)
    assert "\n" not in str(raised.value).strip()
