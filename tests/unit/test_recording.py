"""The MCAP recorder and reader: bytes kept exactly, times, metadata, chunks on disk, damage.

Files are read back with the MCAP project's own reader (`mcap.reader` with
`mcap_protobuf`'s decoder, as Foxglove's readers do) and the maker's classes
(`asimov_protocol.v1.edge_cloud_pb2`), never only with asimov's reader.
"""

from __future__ import annotations

import errno
import os
import shutil
from pathlib import Path
from typing import Any

import pytest
import strategies
from asimov_protocol.v1 import edge_cloud_pb2 as maker
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from asimov_cli.recording.format import ASIMOV_METADATA, SCHEMA_NAMES
from asimov_cli.recording.reader import RecordingReader
from asimov_cli.recording.writer import Recorder
from asimov_cli.session.errors import BadRecording, RecordingFailed, UsageError
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

T0_US = 1_700_000_000_000_000


def telemetry(sequence: int, stamp_us: int = T0_US) -> pb.EdgeTelemetry:
    return pb.EdgeTelemetry(
        timestamp_us=stamp_us, sequence=sequence, fw_mode=pb.FW_MODE_STAND, joint_pos=[0.1] * 25
    )


def record_frames(recorder: Recorder, count: int, start: int = 0) -> list[bytes]:
    payloads = []
    for i in range(start, start + count):
        message = telemetry(i, T0_US + i * 100_000)
        payload = message.SerializeToString()
        recorder.on_telemetry(payload, T0_US + i * 100_000 + 7, message)
        payloads.append(payload)
    return payloads


def mcap_messages(path: Path) -> list[tuple[str, int, int, bytes, Any]]:
    """(topic, log_time, publish_time, data, decoded) with the MCAP project's reader."""
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        return [
            (channel.topic, message.log_time, message.publish_time, message.data, decoded)
            for _schema, channel, message, decoded in reader.iter_decoded_messages()
        ]


def test_a_recording_holds_each_flow_on_its_channel_with_the_makers_schemas(tmp_path: Path) -> None:
    path = tmp_path / "r.mcap"
    recorder = Recorder.create(path)
    frame = telemetry(7)
    event = pb.EdgeEvent(timestamp_us=T0_US + 5, sequence=3, error=pb.EdgeError(message="x"))
    command = codec.CommandEncoder(lambda: T0_US + 9).envelope(codec.velocity(vx=0.3))
    recorder.on_telemetry(frame.SerializeToString(), T0_US + 100, frame)
    recorder.on_event(event.SerializeToString(), T0_US + 200, event)
    recorder.on_command(command.SerializeToString(), T0_US + 300, command)
    recorder.add_metadata(ASIMOV_METADATA, {"robot_identity": "robot-1", "room": "r"})
    recorder.finish()

    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    channels = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    assert {topic: schema.name for topic, schema in channels.items()} == SCHEMA_NAMES
    assert {schema.encoding for schema in channels.values()} == {"protobuf"}
    assert summary.statistics is not None and summary.statistics.message_count == 3

    got = {topic: rest for topic, *rest in mcap_messages(path)}
    # Log time: when received or sent; publish time: the message's own timestamp_us.
    assert got["telemetry"][:2] == [(T0_US + 100) * 1000, T0_US * 1000]
    assert got["events"][:2] == [(T0_US + 200) * 1000, (T0_US + 5) * 1000]
    assert got["commands"][:2] == [(T0_US + 300) * 1000, (T0_US + 9) * 1000]
    assert maker.EdgeTelemetry.FromString(got["telemetry"][2]).sequence == 7
    assert maker.EdgeEvent.FromString(got["events"][2]).error.message == "x"
    assert maker.CloudCommand.FromString(got["commands"][2]).velocity.vx == pytest.approx(0.3)
    # The schema alone (no asimov code) decodes it, as Foxglove does.
    assert got["commands"][3].velocity.vx == pytest.approx(0.3)

    with RecordingReader(path) as reader:
        assert [m.topic for m in reader.messages()] == ["telemetry", "events", "commands"]
    assert reader.complete and reader.damage is None
    assert reader.metadata[ASIMOV_METADATA] == {"robot_identity": "robot-1", "room": "r"}


@settings(
    max_examples=40,
    suppress_health_check=[
        HealthCheck.function_scoped_fixture,
        HealthCheck.too_slow,
        HealthCheck.filter_too_much,
        HealthCheck.data_too_large,
    ],
)
@given(frames=st.lists(strategies.telemetry_frames(), min_size=1, max_size=3))
def test_payloads_are_kept_byte_for_byte(tmp_path: Path, frames: list[pb.EdgeTelemetry]) -> None:
    path = tmp_path / f"h{os.getpid()}-{id(frames)}.mcap"
    recorder = Recorder.create(path)
    payloads = [frame.SerializeToString() for frame in frames]
    for i, (frame, payload) in enumerate(zip(frames, payloads, strict=True)):
        recorder.on_telemetry(payload, T0_US + i, frame)
    recorder.finish()
    recorded = [data for _topic, _log, _pub, data, _decoded in mcap_messages(path)]
    assert recorded == payloads
    for frame, data in zip(frames, recorded, strict=True):
        assert strategies.values_of(maker.EdgeTelemetry.FromString(data)) == strategies.values_of(
            frame
        )
    path.unlink()


def test_an_existing_file_is_never_replaced(tmp_path: Path) -> None:
    path = tmp_path / "taken.mcap"
    path.write_bytes(b"precious")
    with pytest.raises(UsageError, match="already exists"):
        Recorder.create(path)
    assert path.read_bytes() == b"precious"


def test_a_path_that_cannot_be_created_fails_before_anything_is_recorded(tmp_path: Path) -> None:
    with pytest.raises(RecordingFailed, match=r"cannot record to .*No such file or directory"):
        Recorder.create(tmp_path / "missing-dir" / "r.mcap")


def test_chunks_reach_the_disk_before_the_file_is_finished(tmp_path: Path) -> None:
    """A process killed after a flush leaves those frames readable (here: a copy, unfinished)."""
    clock = [0.0]
    path = tmp_path / "live.mcap"
    recorder = Recorder.create(path, flush_interval=2.0, monotonic=lambda: clock[0])
    record_frames(recorder, 10)
    clock[0] = 2.5
    record_frames(recorder, 1, start=10)  # the 11th frame closes the chunk
    record_frames(recorder, 5, start=11)  # still in memory
    crashed = tmp_path / "crashed.mcap"
    shutil.copy(path, crashed)  # what is on disk if the process died now
    with RecordingReader(crashed) as reader:
        sequences = [maker.EdgeTelemetry.FromString(m.data).sequence for m in reader.messages()]
    assert sequences == list(range(11))
    assert not reader.complete
    assert reader.damage is not None and "without its summary: it was cut short" in reader.damage
    recorder.finish()
    with RecordingReader(path) as reader:
        assert len(list(reader.messages())) == 16


class FillingDisk:
    """A file that takes `room` bytes, then fails as a full disk does."""

    def __init__(self, path: Path, room: int) -> None:
        self.file = path.open("wb")
        self.room = room

    def write(self, data: bytes) -> int:
        if len(data) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.room -= len(data)
        return self.file.write(data)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.file, name)


def test_a_full_disk_is_one_recording_failed_then_silence(tmp_path: Path) -> None:
    disk = FillingDisk(tmp_path / "full.mcap", room=20_000)
    recorder = Recorder(tmp_path / "full.mcap", disk, flush_interval=0.0)  # type: ignore[arg-type]
    with pytest.raises(RecordingFailed, match="No space left on device") as failed:
        for _ in range(1000):
            record_frames(recorder, 1)
    # Every later write raises the same error, and finishing reports it once more.
    with pytest.raises(RecordingFailed) as again:
        record_frames(recorder, 1)
    assert again.value is failed.value
    with pytest.raises(RecordingFailed):
        recorder.finish()
    recorder.finish()  # a second finish is a no-op
    assert disk.file.closed


def test_not_mcap_and_missing_files_are_refused_at_once(tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(os.urandom(4096))
    with pytest.raises(BadRecording, match="is not an MCAP recording"):
        RecordingReader(junk)
    with pytest.raises(BadRecording, match=r"cannot read .*No such file"):
        RecordingReader(tmp_path / "nope.mcap")
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(BadRecording, match="is not an MCAP recording"):
        RecordingReader(empty)


@pytest.fixture(scope="module")
def finished_file(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    path = tmp_path_factory.mktemp("rec") / "ten-chunks.mcap"
    clock = [0.0]
    recorder = Recorder.create(path, flush_interval=1.0, monotonic=lambda: clock[0])
    for chunk in range(10):
        record_frames(recorder, 10, start=chunk * 10)
        clock[0] += 1.0
    recorder.finish()
    return path.read_bytes()


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_cut_or_corrupted_file_plays_an_intact_prefix_then_names_the_damage(
    tmp_path: Path, finished_file: bytes, data: st.DataObject
) -> None:
    # Positions as fractions of the file, so a stored example still fits a file that changed.
    damaged = bytearray(finished_file)
    span = len(damaged) - 8
    cut = 8 + round(span * data.draw(st.floats(0, 1), label="cut at"))
    flips = st.tuples(st.floats(0, 1, exclude_max=True), st.integers(1, 255))
    for where, mask in data.draw(st.lists(flips, max_size=3), label="flips"):
        damaged[8 + int(span * where)] ^= mask
    del damaged[cut:]
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(damaged))
    with RecordingReader(path) as reader:
        sequences = [maker.EdgeTelemetry.FromString(m.data).sequence for m in reader.messages()]
    # Whatever it played is the start of what was recorded, in order (CRCs catch changed chunks).
    assert sequences == list(range(len(sequences)))
    if cut < len(finished_file):
        assert reader.damage is not None or reader.complete


def test_discard_removes_a_file_with_nothing_in_it_and_only_such_a_file(tmp_path: Path) -> None:
    empty = Recorder.create(tmp_path / "empty.mcap")
    empty.discard()
    assert not (tmp_path / "empty.mcap").exists()
    full = Recorder.create(tmp_path / "full.mcap")
    record_frames(full, 1)
    full.discard()
    full.finish()
    with RecordingReader(tmp_path / "full.mcap") as reader:
        assert len(list(reader.messages())) == 1


async def test_fsync_runs_off_the_event_loop_and_its_failure_is_reported(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import asyncio
    import threading

    from asimov_cli.recording import writer

    threads: list[str] = []

    def failing_fsync(fd: int) -> None:
        threads.append(threading.current_thread().name)
        raise OSError(errno.EIO, os.strerror(errno.EIO))

    failures: list[Exception] = []
    recorder = Recorder.create(tmp_path / "eio.mcap", flush_interval=0.0)
    recorder.on_failure = failures.append
    monkeypatch.setattr(writer.os, "fsync", failing_fsync)
    with pytest.raises(RecordingFailed):  # finishing says so too, with no session to tell
        async with recorder:
            record_frames(recorder, 1)  # closes a chunk: its fsync goes to a thread
            for _ in range(100):
                if failures:
                    break
                await asyncio.sleep(0.01)
            assert threads and threads[0] != threading.current_thread().name
            await asyncio.sleep(0.05)
            # Told once, however many flushes then failed.
            assert [str(f) for f in failures] == [
                f"recording to {tmp_path / 'eio.mcap'} failed: {os.strerror(errno.EIO)}"
            ]
            with pytest.raises(RecordingFailed):
                record_frames(recorder, 1)  # and the recorder has stopped
