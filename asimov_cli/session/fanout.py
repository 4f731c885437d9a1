"""`Fanout`: how a session hands telemetry and events to any number of readers."""

from __future__ import annotations

import asyncio
from typing import Generic, TypeVar

T = TypeVar("T")


class Fanout(Generic[T]):
    """Bounded queues, one per reader. A slow reader loses its oldest items, never blocks."""

    def __init__(self, maxsize: int) -> None:
        self._maxsize = maxsize
        self._queues: set[asyncio.Queue[object]] = set()

    def subscribe(self) -> asyncio.Queue[object]:
        queue: asyncio.Queue[object] = asyncio.Queue(self._maxsize)
        self._queues.add(queue)
        return queue

    def backlog(self) -> int:
        return max((queue.qsize() for queue in self._queues), default=0)

    def __len__(self) -> int:
        return len(self._queues)

    def unsubscribe(self, queue: asyncio.Queue[object]) -> None:
        self._queues.discard(queue)

    def publish(self, item: object) -> None:
        for queue in self._queues:
            if queue.full():
                queue.get_nowait()
            queue.put_nowait(item)
