"""The dashboard's tests see no colour settings of the user's: NO_COLOR would make every
snapshot monochrome, and the App reads it when it is made."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(autouse=True)
def no_user_colour_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in list(os.environ):
        textual = name.startswith("TEXTUAL_") and not name.startswith("TEXTUAL_SNAPSHOT")
        if name in ("NO_COLOR", "FORCE_COLOR", "COLORTERM") or textual:
            monkeypatch.delenv(name)
