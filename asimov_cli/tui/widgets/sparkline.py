"""Temperature sparklines: a joint's history squeezed into a few block characters."""

from __future__ import annotations

import math
from collections.abc import Sequence

BLOCKS = "▁▂▃▄▅▆▇█"
GAP = " "  # a stretch of time with no valid reading


def sparkline(
    samples: Sequence[float], recorded: int, capacity: int, width: int, low: float, high: float
) -> str:
    """The last `capacity` samples as `width` block characters on the fixed scale low..high.

    Each character stands for the same number of consecutive samples (the
    hottest of them is drawn), counted from the first sample ever `recorded`,
    so a character's samples do not shift as new ones arrive: the line scrolls
    one character at a time, the newest on the right. NaN and infinite
    readings are skipped; a character without a valid reading is a gap.
    """
    per_char = max(1, math.ceil(capacity / width))
    newest_bucket = (recorded - 1) // per_char
    first_bucket = newest_bucket - width + 1
    first_index = recorded - len(samples)  # the absolute index of samples[0]
    hottest: list[float | None] = [None] * width
    for offset, value in enumerate(samples):
        slot = (first_index + offset) // per_char - first_bucket
        if slot < 0 or not math.isfinite(value):
            continue
        current = hottest[slot]
        if current is None or value > current:
            hottest[slot] = value
    span = high - low
    chars = []
    for hot in hottest:
        if hot is None:
            chars.append(GAP)
            continue
        share = (hot - low) / span if span > 0 else 0.0
        step = round(share * (len(BLOCKS) - 1))
        chars.append(BLOCKS[max(0, min(len(BLOCKS) - 1, step))])
    return "".join(chars)
