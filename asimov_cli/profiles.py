"""The profile file, `profiles.toml` in the config directory: where it is, its shape, its mode.

Reading it is the only disk access of connection resolution (asimov_cli.config
merges its values under flags and the environment). A file that holds a
secret must not be readable by other users.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from asimov_cli.config_dir import config_dir
from asimov_cli.session.errors import UsageError
from asimov_cli.wire.protocols import PROTOCOL_CHOICES

PROFILE_FILE_NAME = "profiles.toml"

TEXT_KEYS = ("url", "room", "token", "api_key", "api_secret", "identity")
NUMBER_KEYS = ("connect_timeout", "discovery_timeout", "rejoin_timeout")
CHOICE_KEYS = ("protocol",)  # auto, cloud or sdk (asimov_cli.wire.protocols)
PROFILE_KEYS = TEXT_KEYS + NUMBER_KEYS + CHOICE_KEYS
SECRET_KEYS = ("api_secret", "token")


@dataclass(frozen=True)
class ProfileFile:
    """A parsed `profiles.toml`: its path, permission bits, profiles and default name."""

    path: Path
    mode: int
    profiles: Mapping[str, Mapping[str, str | float]]
    default: str | None = None

    @property
    def holds_secret(self) -> bool:
        """True when any profile carries an API secret or a token."""
        return any(profile.get(key) for profile in self.profiles.values() for key in SECRET_KEYS)


def profile_path(env: Mapping[str, str]) -> Path:
    """`$ASIMOV_CONFIG_DIR/profiles.toml`, else the user config dir's (e.g. ~/.config/asimov)."""
    return config_dir(env) / PROFILE_FILE_NAME


def load_profile_file(path: Path) -> ProfileFile | None:
    """Read and check the shape of a profile file; None when it does not exist."""
    try:
        raw = path.read_bytes()
        mode = stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        return None
    except OSError as error:
        raise UsageError(f"cannot read {path}: {error.strerror}") from None
    import tomllib  # only when there is a profile file: `asimov --help` never reads one

    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise UsageError(f"{path} is not valid TOML: {error}") from None
    return parse_profile_file(path, mode, data)


def parse_profile_file(path: Path, mode: int, data: Mapping[str, object]) -> ProfileFile:
    """Check a decoded profile file's shape; a UsageError names the first problem."""
    unknown = sorted(set(data) - {"default", "profiles"})
    if unknown:
        raise UsageError(f"{path}: unknown top-level key {unknown[0]!r} (known: default, profiles)")
    default = data.get("default")
    if default is not None and not isinstance(default, str):
        raise UsageError(f"{path}: 'default' must be a profile name (a string)")
    tables = data.get("profiles", {})
    if not isinstance(tables, dict):
        raise UsageError(f"{path}: 'profiles' must be a table of [profiles.NAME] tables")
    profiles: dict[str, dict[str, str | float]] = {}
    for name, table in tables.items():
        if not isinstance(table, dict):
            raise UsageError(f"{path}: profiles.{name} must be a table")
        profiles[name] = _parse_profile(path, name, table)
    if default is not None and default not in profiles:
        raise UsageError(f"{path}: default profile {default!r} is not defined")
    return ProfileFile(path, mode, profiles, default)


def _parse_profile(path: Path, name: str, table: dict[str, object]) -> dict[str, str | float]:
    profile: dict[str, str | float] = {}
    for key, value in table.items():
        if key == "robot":  # its name before saved robots took `--robot`
            raise UsageError(
                f"{path}: profiles.{name}.robot is now `identity` (the robot's participant "
                "identity): rename the key"
            )
        if key not in PROFILE_KEYS:
            known = ", ".join(PROFILE_KEYS)
            raise UsageError(f"{path}: profile {name!r} has unknown key {key!r} (known: {known})")
        if key in NUMBER_KEYS:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise UsageError(f"{path}: profiles.{name}.{key} must be a number of seconds")
            profile[key] = float(value)
        elif key in CHOICE_KEYS:
            if value not in PROTOCOL_CHOICES:
                choices = ", ".join(PROTOCOL_CHOICES)
                raise UsageError(f"{path}: profiles.{name}.{key} must be one of {choices}")
            profile[key] = str(value)
        elif isinstance(value, str):
            profile[key] = value
        else:
            raise UsageError(f"{path}: profiles.{name}.{key} must be a string")
    return profile


def check_profile_permissions(profile_file: ProfileFile) -> str | None:
    """Refuse a secret readable by other users; a warning line for any other loose file."""
    if os.name == "nt" or not profile_file.mode & 0o077:
        return None
    path = profile_file.path
    if profile_file.holds_secret:
        raise UsageError(
            f"{path} holds a secret but other users can read it; run: chmod 600 {path}"
        )
    return f"{path} is readable by other users (mode {profile_file.mode:o}); consider chmod 600"
