"""`asimov stats`'s window over a session: recorded time on a replay, the end of a source.

A fake recording plays hand-made frames as fast as the session takes them,
with recorded receive times spread over seconds: the window must follow the
recorded times, not the wall clock.
"""

from __future__ import annotations

import asyncio
from typing import Any

import pytest

from asimov_cli.commands.stats import measure
from asimov_cli.session.errors import LinkError, NotReached, RobotLeft
from asimov_cli.session.session import RobotSession
from asimov_cli.session.transport import Transport, TransportSink
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire.codec import now_us

RECORDED_US = 1_600_000_000_000_000


def payload(sequence: int) -> bytes:
    return pb.EdgeTelemetry(sequence=sequence, fw_age_ms=2).SerializeToString()


class FakeSource(Transport):
    """Plays `frames` (payload, received_us) once a reader is subscribed, then `ending`."""

    def __init__(
        self,
        frames: list[tuple[bytes, int]],
        *,
        recording: bool = True,
        ending: str = "ended",
        interrupt_after: int | None = None,
    ) -> None:
        self.frames = frames
        self.recording = recording
        self.ending = ending  # "ended", "lost" or "silent"
        self.interrupt_after = interrupt_after
        self._task: asyncio.Task[None] | None = None

    async def open(self, sink: TransportSink) -> None:
        self._task = asyncio.create_task(self._play(sink))

    async def _play(self, sink: TransportSink) -> None:
        await asyncio.sleep(0.05)  # the reader subscribes first
        for index, (data, received_us) in enumerate(self.frames):
            sink.on_telemetry(data, received_us)
            if index == self.interrupt_after:
                sink.on_link_interrupted("reconnecting")
            await asyncio.sleep(0.001 if self.recording else 0.01)  # a reader keeps up
        if self.ending == "ended":
            sink.on_source_ended()
        elif self.ending == "lost":
            sink.on_link_lost(RobotLeft("the robot left the room"))

    async def send_command(self, payload: bytes, *, lossy: bool = False) -> None:
        raise AssertionError("stats sends nothing")

    async def close(self) -> None:
        if self._task is not None:
            self._task.cancel()

    @property
    def description(self) -> str:
        return "a fake recording"

    @property
    def is_recording(self) -> bool:
        return self.recording


class FakeView:
    """What measure shows: the redraws and the final summary."""

    refreshes = True

    def __init__(self) -> None:
        self.updates: list[dict[str, Any]] = []
        self.finals: list[dict[str, Any]] = []

    def update(self, summary: dict[str, Any]) -> None:
        self.updates.append(summary)

    def final(self, summary: dict[str, Any]) -> None:
        self.finals.append(summary)


def recorded(count: int, period_s: float = 0.02) -> list[tuple[bytes, int]]:
    return [(payload(i + 1), RECORDED_US + round(i * period_s * 1e6)) for i in range(count)]


async def run(source: FakeSource, duration_s: float, timeout_s: float = 2.0) -> FakeView:
    view = FakeView()
    async with RobotSession(source) as session:
        await measure(session, duration_s, timeout_s, view)  # type: ignore[arg-type]
    return view


async def test_a_replay_window_is_recorded_time() -> None:
    # 3 s of recorded 50 Hz telemetry, played in a moment: the window takes 1 s of it.
    view = await run(FakeSource(recorded(150)), duration_s=1.0)
    (summary,) = view.finals
    assert summary["source"] == "recording"
    assert summary["frames"] == 51  # 0.00 s .. 1.00 s
    assert summary["window_s"] == 1.0 and summary["rate_hz"] == 50.0
    assert summary["sequence"]["last"] == 51


async def test_a_replay_that_ends_first_ends_the_window() -> None:
    view = await run(FakeSource(recorded(26)), duration_s=10.0)
    (summary,) = view.finals
    assert summary["frames"] == 26 and summary["window_s"] == 0.5
    assert summary["health"] == []  # no silence after the recorded end


async def test_a_gap_in_a_replay_is_seen_in_recorded_time() -> None:
    frames = recorded(10, 0.1)
    frames += [(payload(11 + i), RECORDED_US + 3_900_000 + i * 100_000) for i in range(5)]
    view = await run(FakeSource(frames), duration_s=10.0)
    (summary,) = view.finals
    assert [(h["at_s"], h["state"]) for h in summary["health"]] == [
        (1.4, "stale"),
        (2.9, "lost"),
        (3.9, "fresh"),
    ]


async def test_a_stream_that_ends_without_the_source_ending_is_a_link_error() -> None:
    source = FakeSource(recorded(5), ending="silent")
    view = FakeView()
    async with RobotSession(source) as session:
        task = asyncio.create_task(measure(session, 10.0, 2.0, view))  # type: ignore[arg-type]
        await asyncio.sleep(0.2)
        await session.close()
        with pytest.raises(LinkError, match="the link closed"):
            await task
    assert view.finals == []  # nothing more is printed


async def test_a_lost_link_propagates_its_error() -> None:
    with pytest.raises(RobotLeft):
        await run(FakeSource(recorded(5), ending="lost"), duration_s=10.0)


async def test_no_frame_is_not_reached() -> None:
    with pytest.raises(NotReached, match=r"no telemetry within 0\.2 s"):
        await run(FakeSource([], ending="silent"), duration_s=1.0, timeout_s=0.2)


async def test_a_live_interruption_is_a_health_transition() -> None:
    start = now_us()
    frames = [(payload(i + 1), start + i * 10_000) for i in range(20)]
    source = FakeSource(frames, recording=False, ending="silent", interrupt_after=5)
    view = await run(source, duration_s=0.3)
    (summary,) = view.finals
    assert summary["source"] == "live"
    assert [h["state"] for h in summary["health"]] == ["interrupted"]
    assert summary["health"][0]["reason"] == "reconnecting"


async def test_cancelling_shows_the_summary_so_far() -> None:
    source = FakeSource(recorded(5), ending="silent")
    view = FakeView()
    async with RobotSession(source) as session:
        task = asyncio.create_task(measure(session, 10.0, 2.0, view))  # type: ignore[arg-type]
        await asyncio.sleep(0.2)
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
    (summary,) = view.finals
    assert summary["frames"] == 5


async def test_a_window_with_nothing_to_redraw_waits_for_frames(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # --json or not a terminal: after the first second a refresh time in the past made
    # every wait a zero timeout, a busy loop (a core's worth of CPU at any rate).
    from asimov_cli.commands.follow import TimedReads

    waits: list[float] = []
    within = TimedReads.within

    async def counted(self: TimedReads[Any], timeout: float | None) -> Any:
        waits.append(timeout or 0.0)
        return await within(self, timeout)

    monkeypatch.setattr(TimedReads, "within", counted)
    start = now_us()
    frames = [(payload(i + 1), start + i * 10_000) for i in range(10)]
    source = FakeSource(frames, recording=False, ending="silent")
    view = FakeView()
    view.refreshes = False
    async with RobotSession(source) as session:
        await measure(session, 1.5, 2.0, view)  # type: ignore[arg-type]
    (summary,) = view.finals
    assert summary["frames"] == 10
    assert len(waits) < 30, f"{len(waits)} waits: a busy loop"
