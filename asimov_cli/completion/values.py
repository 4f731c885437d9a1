"""Option values that complete from a fixed list, so the static tree can hold them."""

from __future__ import annotations

from collections.abc import Callable, Sequence


class StaticValues:
    """Completion values that never change while the program runs (field names, say).

    Give Typer the bound method: `typer.Option(..., autocompletion=StaticValues(f).complete)`.
    scripts/gen-completions finds it behind that method and copies the values into
    the completion tree; any other autocompletion function is asked at TAB time.
    """

    def __init__(self, source: Callable[[], Sequence[str]]) -> None:
        self._source = source
        self._values: tuple[str, ...] | None = None

    @property
    def values(self) -> tuple[str, ...]:
        """Every value, in the order they are offered (computed once, on first use)."""
        if self._values is None:
            self._values = tuple(self._source())
        return self._values

    def complete(self, incomplete: str) -> list[str]:
        """The values that start with `incomplete`."""
        return [value for value in self.values if value.startswith(incomplete)]
