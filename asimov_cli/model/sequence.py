"""What a stream's sequence numbers say about the link: frames lost, reordered, repeated.

`SequenceTracker.add(sequence, fw_timestamp_us)` for each received frame, in
the order received:

- lost: a gap in the sequence that no late frame filled;
- reordered: a late frame that filled a gap (it is then no longer lost);
- duplicates: a number seen already (or a gap too old to remember);
- restarts: the sequence falls back by more than 1000, or the firmware clock
  by more than 1 s (the vendor SDK's rule); counting goes on from the new
  number, and neither a restart nor the numbers it skipped count as lost.

Numbers are uint32 and compared as serial numbers, so a wrap is not a restart.
Memory is bounded: at most `max_missing` missing numbers are remembered for
reordering (the oldest are forgotten first; one of them arriving late then
counts as a duplicate, and it stays lost).
"""

from __future__ import annotations

RESTART_SEQUENCE_DROP = 1000
RESTART_FW_DROP_US = 1_000_000
_UINT32 = 0xFFFFFFFF
_HALF = 0x80000000


class SequenceTracker:
    """Counts losses, reordering, duplicates and restarts; see the module docstring."""

    def __init__(self, max_missing: int = 4096) -> None:
        self.max_missing = max_missing
        self.lost = 0
        self.reordered = 0
        self.duplicates = 0
        self.restarts = 0
        self.first: int | None = None
        self.highest: int | None = None
        self._last_fw_us: int | None = None
        # The numbers still missing, oldest first (an ordered set), for reordering.
        self.missing: dict[int, None] = {}

    def add(self, sequence: int, fw_timestamp_us: int) -> None:
        """Count one received frame's sequence number and firmware time."""
        highest, last_fw = self.highest, self._last_fw_us
        self._last_fw_us = fw_timestamp_us
        if highest is None:
            self.first = self.highest = sequence
            return
        ahead = (sequence - highest) & _UINT32
        behind = (highest - sequence) & _UINT32
        fw_went_back = last_fw is not None and fw_timestamp_us + RESTART_FW_DROP_US < last_fw
        if fw_went_back or (ahead >= _HALF and behind > RESTART_SEQUENCE_DROP):
            self.restarts += 1
            self.missing.clear()
            self.highest = sequence
        elif ahead == 0:
            self.duplicates += 1
        elif ahead < _HALF:
            self._note_missing(highest, ahead - 1)
            self.highest = sequence
        elif sequence in self.missing:
            del self.missing[sequence]
            self.lost -= 1
            self.reordered += 1
        else:
            self.duplicates += 1  # seen already, or a gap too old to remember

    def _note_missing(self, after: int, count: int) -> None:
        self.lost += count
        for offset in range(1, min(count, self.max_missing) + 1):
            self.missing[(after + offset) & _UINT32] = None
        while len(self.missing) > self.max_missing:
            del self.missing[next(iter(self.missing))]

    def summary(self) -> dict[str, int | None]:
        """{first, last, lost, reordered, duplicates, restarts}; first and last None before any."""
        return {
            "first": self.first,
            "last": self.highest,
            "lost": self.lost,
            "reordered": self.reordered,
            "duplicates": self.duplicates,
            "restarts": self.restarts,
        }
