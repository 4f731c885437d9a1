"""Replaying a recording of an SDK-protocol robot, one from before that protocol, and mixtures.

Recordings are written with the real Recorder, or by hand with the MCAP
project's writer (recordings.write_mcap) for files the Recorder never makes.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from asimov_protocol.v1 import asimov_command_pb2 as maker_command
from asimov_protocol.v1 import edge_cloud_pb2 as maker_cloud
from recordings import EPOCH, T0_US, robot_state, write_mcap
from test_replay import Sink, play

from asimov_cli.model.modes import RobotMode
from asimov_cli.recording.writer import Recorder
from asimov_cli.session.errors import BadRecording
from asimov_cli.session.session import RobotSession
from asimov_cli.transports.replay import ReplayTransport
from asimov_cli.wire.protocols import WireProtocol

PERIOD_US = 100_000


def write_sdk_recording(path: Path, frames: int = 4) -> list[bytes]:
    """`frames` RobotState frames 0.1 s apart and one RobotCommand, as `--record` writes them."""
    recorder = Recorder.create(path, protocol=WireProtocol.SDK)
    payloads = []
    for i in range(1, frames + 1):
        payload = robot_state(i, T0_US + i * PERIOD_US).SerializeToString()
        recorder.on_telemetry(payload, T0_US + i * PERIOD_US + 3, None)
        payloads.append(payload)
        if i == 1:
            command = maker_command.RobotCommand(sequence=1, protocol_version=1, mode=1)
            recorder.on_command(command.SerializeToString(), T0_US + 2 * PERIOD_US, None)
    recorder.add_metadata("asimov", {"source": "sim", "protocol": "sdk"})
    recorder.finish()
    return payloads


async def test_an_sdk_recording_plays_its_state_frames_and_says_sdk(tmp_path: Path) -> None:
    path = tmp_path / "sdk.mcap"
    payloads = write_sdk_recording(path)
    transport = ReplayTransport(path, speed=math.inf)
    assert transport.protocol is WireProtocol.CLOUD  # not known before open
    sink = Sink()
    await play(transport, sink)
    assert transport.protocol is WireProtocol.SDK
    # State frames go where telemetry frames go, with the times they were received.
    assert sink.calls == [
        *(("telemetry", (p, T0_US + i * PERIOD_US + 3)) for i, p in enumerate(payloads, 1)),
        ("ended", None),
    ]
    assert transport.metadata()["protocol"] == "sdk"


async def test_a_session_on_an_sdk_replay_reads_robot_state(tmp_path: Path) -> None:
    path = tmp_path / "sdk.mcap"
    write_sdk_recording(path)
    async with RobotSession(ReplayTransport(path, speed=math.inf)) as session:
        frames = [frame async for frame in session.telemetry()]
        assert session.protocol is WireProtocol.SDK
    assert [frame.sequence for frame in frames] == [1, 2, 3, 4]
    assert all(frame.state is not None for frame in frames)
    last = frames[-1].state
    assert last is not None and last.firmware_epoch_id == EPOCH
    assert last.battery.soc_percent == pytest.approx(87.0)
    assert frames[-1].mode is RobotMode.STAND


async def test_a_recording_from_before_the_sdk_protocol_plays_as_cloud(tmp_path: Path) -> None:
    path = tmp_path / "old.mcap"
    frames = [
        maker_cloud.EdgeTelemetry(timestamp_us=T0_US + i, sequence=i).SerializeToString()
        for i in range(3)
    ]
    write_mcap(
        path,
        [[("telemetry", "menlo.edge.EdgeTelemetry", frame) for frame in frames]],
        metadata={"source": "sim"},
    )
    transport = ReplayTransport(path, speed=math.inf)
    sink = Sink()
    await play(transport, sink)
    assert transport.protocol is WireProtocol.CLOUD
    assert transport.metadata()["protocol"] == "cloud"
    assert [value[0] for kind, value in sink.calls if kind == "telemetry"] == frames  # type: ignore[index]


TELEMETRY = (
    "telemetry",
    "menlo.edge.EdgeTelemetry",
    maker_cloud.EdgeTelemetry().SerializeToString(),
)
STATE = ("state", "asimov.io.RobotState", robot_state(1).SerializeToString())
MIXED = "mixes the cloud protocol's `telemetry` and the SDK protocol's `state`"


async def test_a_file_with_telemetry_and_state_is_refused_at_open(tmp_path: Path) -> None:
    path = tmp_path / "mixed.mcap"
    write_mcap(path, [[TELEMETRY, TELEMETRY], [STATE]])
    transport = ReplayTransport(path, speed=math.inf)
    with pytest.raises(BadRecording, match=MIXED) as refused:
        await transport.open(Sink())
    assert refused.value.exit_code == 2
    await transport.close()


async def test_a_cut_file_whose_mixture_comes_late_plays_to_it_then_ends_the_link(
    tmp_path: Path,
) -> None:
    """Without a summary the mixture shows only where its second protocol's channel is."""
    whole = tmp_path / "mixed.mcap"
    write_mcap(whole, [[TELEMETRY, TELEMETRY], [STATE]])
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole.read_bytes()[:-200])  # into the summary: every chunk is intact
    transport = ReplayTransport(cut, speed=math.inf)
    sink = Sink()
    await play(transport, sink)
    assert [kind for kind, _ in sink.calls] == ["telemetry", "telemetry", "lost"]
    error = sink.calls[-1][1]
    assert isinstance(error, BadRecording) and MIXED in str(error) and error.exit_code == 2
