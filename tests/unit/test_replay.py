"""ReplayTransport and the session's taps: pace, end, loop, damage, refusals, recording faults.

Recordings are written with the real Recorder; the replay is driven with an
injected clock, so the pace is checked exactly, not timed.
"""

from __future__ import annotations

import asyncio
import math
from pathlib import Path

import pytest

from asimov_cli.model.state import LinkHealth
from asimov_cli.motion.guard import MotionGuard
from asimov_cli.recording.writer import Recorder
from asimov_cli.session.errors import BadRecording, ReadOnlySource, RecordingFailed
from asimov_cli.session.session import RobotSession
from asimov_cli.transports.replay import ReplayTransport
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

T0_US = 1_700_000_000_000_000


def write_recording(path: Path, frames: int = 5, period_us: int = 100_000) -> list[bytes]:
    """`frames` telemetry frames `period_us` apart, an event after the first, one command."""
    recorder = Recorder.create(path)
    payloads = []
    for i in range(frames):
        message = pb.EdgeTelemetry(timestamp_us=T0_US + i, sequence=i, fw_mode=pb.FW_MODE_STAND)
        payload = message.SerializeToString()
        recorder.on_telemetry(payload, T0_US + i * period_us, message)
        payloads.append(payload)
        if i == 0:
            event = pb.EdgeEvent(sequence=1, controller=pb.ControllerEvent(current="walk"))
            recorder.on_event(event.SerializeToString(), T0_US + 1, event)
            command = codec.CommandEncoder(lambda: T0_US).envelope(codec.velocity(vx=0.1))
            recorder.on_command(command.SerializeToString(), T0_US + 2, command)
    recorder.finish()
    return payloads


class Sink:
    """A TransportSink that writes down what it was given, in order."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, object]] = []
        self.done = asyncio.Event()
        self.pending = 0
        self.streams = 1

    def on_telemetry(self, payload: bytes, received_us: int) -> None:
        self.calls.append(("telemetry", (payload, received_us)))

    def on_event(self, payload: bytes, received_us: int) -> None:
        self.calls.append(("event", received_us))

    def on_link_lost(self, error: Exception) -> None:
        self.calls.append(("lost", error))
        self.done.set()

    def on_link_interrupted(self, reason: str) -> None:
        self.calls.append(("interrupted", reason))

    def on_notice(self, topic: str, payload: bytes, sender: str) -> None:
        self.calls.append(("notice", topic))

    def on_source_ended(self) -> None:
        self.calls.append(("ended", None))
        self.done.set()

    def backlog(self) -> int:
        return self.pending

    def readers(self) -> int:
        return self.streams


class Clock:
    """Monotonic time that moves only when the replay sleeps."""

    def __init__(self) -> None:
        self.now = 50.0
        self.sleeps: list[float] = []

    def __call__(self) -> float:
        return self.now

    async def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now += seconds


async def play(transport: ReplayTransport, sink: Sink) -> None:
    await transport.open(sink)
    await asyncio.wait_for(sink.done.wait(), 10)
    await transport.close()


@pytest.mark.parametrize(("speed", "gap"), [(1.0, 0.1), (2.0, 0.05), (0.5, 0.2)])
async def test_frames_come_at_the_recorded_pace_with_their_recorded_times(
    tmp_path: Path, speed: float, gap: float
) -> None:
    path = tmp_path / "r.mcap"
    payloads = write_recording(path)
    clock, sink = Clock(), Sink()
    await play(ReplayTransport(path, speed=speed, monotonic=clock, sleep=clock.sleep), sink)
    frames = [value for kind, value in sink.calls if kind == "telemetry"]
    assert frames == [(p, T0_US + i * 100_000) for i, p in enumerate(payloads)]
    # The event came 1 µs after the first frame; each later frame comes one gap after the last.
    tiny = gap / 100_000
    expected = [tiny, gap - tiny, gap, gap, gap]
    assert clock.sleeps == [pytest.approx(x, abs=1e-9) for x in expected]
    # The command the recording client sent is not played back as if the robot sent it.
    assert [kind for kind, _ in sink.calls] == ["telemetry", "event", *["telemetry"] * 4, "ended"]


async def test_max_speed_never_sleeps_and_waits_for_a_slow_reader(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    write_recording(path, frames=20)
    clock, sink = Clock(), Sink()
    transport = ReplayTransport(path, speed=math.inf, monotonic=clock, sleep=clock.sleep)
    sink.pending = 100  # a reader far behind: the replay holds back (up to 1 s of real time)
    await transport.open(sink)
    await asyncio.sleep(0.05)
    held = len(sink.calls)
    sink.pending = 0
    await asyncio.wait_for(sink.done.wait(), 10)
    await transport.close()
    assert held <= 1
    assert clock.sleeps == []
    assert sum(kind == "telemetry" for kind, _ in sink.calls) == 20


async def test_nothing_is_played_before_the_command_reads(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    write_recording(path, frames=3)
    sink = Sink()
    sink.streams = 0
    transport = ReplayTransport(path, speed=math.inf)
    await transport.open(sink)
    await asyncio.sleep(0.1)
    assert sink.calls == []  # a frame delivered now would be lost: nobody reads yet
    sink.streams = 1
    await asyncio.wait_for(sink.done.wait(), 10)
    await transport.close()
    assert sum(kind == "telemetry" for kind, _ in sink.calls) == 3


async def test_loop_starts_over_and_close_stops_it(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    write_recording(path, frames=3)
    clock, sink = Clock(), Sink()
    transport = ReplayTransport(path, speed=math.inf, loop=True, monotonic=clock)
    await transport.open(sink)
    while transport.passes < 3:
        await asyncio.sleep(0.001)
    await transport.close()
    assert sum(kind == "telemetry" for kind, _ in sink.calls) >= 9
    assert ("ended", None) not in sink.calls


async def test_a_damaged_file_plays_to_the_damage_then_ends_the_link(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    write_recording(path, frames=5)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 200])  # into the summary: every chunk is intact
    sink = Sink()
    await play(ReplayTransport(cut, speed=math.inf), sink)
    assert sum(kind == "telemetry" for kind, _ in sink.calls) == 5
    kind, error = sink.calls[-1]
    assert kind == "lost" and isinstance(error, BadRecording)
    assert "cut.mcap" in str(error) and error.exit_code == 2


async def test_a_recording_refuses_commands_and_nothing_reaches_the_file(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    write_recording(path)
    before = path.read_bytes()
    async with RobotSession(ReplayTransport(path, speed=math.inf)) as session:
        with pytest.raises(ReadOnlySource, match="cannot take commands"):
            await session.send(codec.zero_velocity())
        with pytest.raises(ReadOnlySource):
            await session.transport.send_command(b"\x00")
        assert not session.sent
    assert path.read_bytes() == before


async def test_the_session_streams_end_cleanly_when_the_recording_is_over(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    write_recording(path, frames=4)
    async with RobotSession(ReplayTransport(path, speed=math.inf)) as session:
        sequences = [frame.sequence async for frame in session.telemetry()]
        assert session.source_ended
        assert [f async for f in session.telemetry()] == []  # a late reader ends at once too
    assert sequences == [0, 1, 2, 3]


class FailingTap:
    """A tap whose disk fills up after `room` payloads."""

    def __init__(self, room: int) -> None:
        self.room = room
        self.seen: list[bytes] = []

    def _take(self, payload: bytes) -> None:
        if len(self.seen) >= self.room:
            raise RecordingFailed("recording to x.mcap failed: No space left on device")
        self.seen.append(payload)

    def on_telemetry(self, payload: bytes, received_us: int, message: object) -> None:
        self._take(payload)

    def on_event(self, payload: bytes, received_us: int, message: object) -> None:
        self._take(payload)

    def on_command(self, payload: bytes, sent_us: int, message: object) -> None:
        self._take(payload)


async def test_a_failing_tap_ends_streams_and_motions_but_the_final_zero_still_goes(
    tmp_path: Path,
) -> None:
    from test_session import FakeTransport

    transport = FakeTransport()
    tap = FailingTap(room=2)
    async with RobotSession(transport, taps=[tap]) as session:  # type: ignore[list-item]
        frame = pb.EdgeTelemetry(sequence=1, fw_mode=pb.FW_MODE_MOVE)
        transport.deliver_telemetry(frame)
        assert session.health is LinkHealth.FRESH
        guard = MotionGuard(session)
        sent = await session.send(codec.velocity(vx=0.2))
        assert tap.seen[-1] == sent.SerializeToString()  # exactly the bytes that were sent
        stream = session.telemetry()
        reading = asyncio.ensure_future(anext(stream))
        await asyncio.sleep(0)
        transport.deliver_telemetry(pb.EdgeTelemetry(sequence=2, fw_mode=pb.FW_MODE_MOVE))
        assert session.fault is not None
        with pytest.raises(RecordingFailed):
            await reading  # the reader saw the frame's fault, not the frame
        with pytest.raises(RecordingFailed, match="No space left"):
            guard.check()
        zero = await session.send(codec.zero_velocity())  # the way out still works
        assert transport.payloads[-1] == zero.SerializeToString()
        assert len(tap.seen) == 2  # and the tap is not called again
