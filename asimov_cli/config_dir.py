"""The user's asimov configuration directory, on its own so any layer can find its files.

`$ASIMOV_CONFIG_DIR`, else the platform's user config directory for "asimov"
(e.g. ~/.config/asimov on Linux). `profiles.toml` and the dashboard's
`dashboard.toml` live there. Standard library and platformdirs only.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

ENV_CONFIG_DIR = "ASIMOV_CONFIG_DIR"


def config_dir(env: Mapping[str, str]) -> Path:
    """The directory asimov reads its configuration files from."""
    directory = env.get(ENV_CONFIG_DIR)
    if not directory:
        import platformdirs

        directory = platformdirs.user_config_dir("asimov")
    return Path(directory)
