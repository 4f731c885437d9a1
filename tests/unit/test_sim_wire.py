"""The simulated robot's bytes: the maker's decoder reads them, a seed repeats them."""

from __future__ import annotations

import itertools

from asimov_protocol.v1 import edge_cloud_pb2 as vendor

from asimov_cli.model.modes import RobotMode
from asimov_cli.sim import SimConfig, SimRobot
from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

NOW_US = 1_700_000_000_000_000


def fixed_clock() -> int:
    return NOW_US


def send(sim: SimRobot, body: codec.CommandBody, encoder: codec.CommandEncoder) -> bytes:
    payload = encoder.envelope(body).SerializeToString()
    sim.handle_command(payload, NOW_US - 2_000)
    return payload


def script(seed: int) -> tuple[list[bytes], list[bytes]]:
    """A fixed session: walk, turn, stop, damp; every frame and event as bytes."""
    sim = SimRobot(SimConfig(seed=seed, error_every_s=1.5), clock_us=fixed_clock)
    encoder = codec.CommandEncoder(fixed_clock)
    frames, events = [], []
    for i in range(40):
        if i < 20:
            send(sim, codec.velocity(vx=0.5, vyaw=0.2), encoder)
        elif i == 30:
            send(sim, codec.mode("DAMP"), encoder)
        sim.step(0.1)
        frames.append(sim.make_telemetry().SerializeToString())
        events += [e.SerializeToString() for e in sim.pop_events()]
    return frames, events


def test_telemetry_decodes_with_the_makers_package() -> None:
    sim = SimRobot(SimConfig())
    sim.step(0.2)
    theirs = vendor.EdgeTelemetry.FromString(sim.make_telemetry().SerializeToString())
    assert vendor.FirmwareMode.Name(theirs.fw_mode) == "FW_MODE_STAND"
    for field in ("joint_pos", "joint_vel", "joint_current", "joint_temp"):
        assert len(getattr(theirs, field)) == 25, field
    assert (len(theirs.imu_quat), len(theirs.imu_gyro), len(theirs.imu_gravity)) == (4, 3, 3)
    assert abs(sum(q * q for q in theirs.imu_quat) - 1.0) < 1e-5
    assert theirs.imu_gravity[2] < -0.99
    assert theirs.sequence == 1 and theirs.timestamp_us > 0 and theirs.fw_timestamp_us > 0


def test_sequence_increases_and_the_firmware_clock_has_its_own_origin() -> None:
    sim = SimRobot(SimConfig(), clock_us=fixed_clock)
    frames = []
    for _ in range(5):
        sim.step(0.1)
        frames.append(sim.make_telemetry())
    assert [f.sequence for f in frames] == [1, 2, 3, 4, 5]
    fw = [f.fw_timestamp_us for f in frames]
    assert all(80_000 < b - a < 120_000 for a, b in itertools.pairwise(fw))  # 0.1 s of sim time
    assert fw[0] < NOW_US // 1000  # counts from the firmware's boot, not the epoch
    assert all(f.fw_age_ms < 10 for f in frames)


def test_stale_fw_ms_ages_the_firmware_data() -> None:
    fresh = SimRobot(SimConfig(), clock_us=fixed_clock)
    stale = SimRobot(SimConfig(stale_fw_ms=800), clock_us=fixed_clock)
    for sim in (fresh, stale):
        sim.step(1.0)
    a, b = fresh.make_telemetry(), stale.make_telemetry()
    assert b.fw_age_ms >= 800 > a.fw_age_ms
    assert b.fw_timestamp_us <= stale.fw_time_us - 800_000 < a.fw_timestamp_us


def test_same_seed_same_bytes_other_seed_other_bytes() -> None:
    frames, events = script(seed=7)
    assert script(seed=7) == (frames, events)
    other_frames, _ = script(seed=8)
    assert other_frames != frames
    assert len(frames) == 40 and any(vendor.EdgeEvent.FromString(e).error.code for e in events)


def test_drop_fraction_is_roughly_honoured_and_keeps_the_gap_visible() -> None:
    sim = SimRobot(SimConfig(seed=3, drop_fraction=0.25))
    payloads = [sim.telemetry_frame() for _ in range(2000)]
    kept = [p for p in payloads if p is not None]
    assert 0.20 < 1 - len(kept) / 2000 < 0.30
    sequences = [pb.EdgeTelemetry.FromString(p).sequence for p in kept]
    assert sequences == sorted(sequences) and sequences[-1] > len(kept)
    assert all(p is not None for p in (SimRobot(SimConfig()).telemetry_frame() for _ in range(50)))


def test_corrupt_fraction_sends_frames_no_decoder_accepts() -> None:
    sim = SimRobot(SimConfig(seed=5, corrupt_fraction=0.3))
    stats = codec.DecodeStats()
    decoded = [codec.decode_telemetry(sim.telemetry_frame() or b"", stats) for _ in range(1000)]
    assert 0.25 < stats.malformed / 1000 < 0.35
    assert stats.ok == sum(1 for d in decoded if d is not None)
    assert all(len(d.joint_pos) == 25 for d in decoded if d is not None)


def test_every_command_is_recorded_byte_exact_and_garbage_is_counted() -> None:
    sim = SimRobot(SimConfig(), clock_us=fixed_clock)
    encoder = codec.CommandEncoder(fixed_clock)
    sent = [
        send(sim, codec.mode("DAMP"), encoder),
        send(sim, codec.velocity(vx=0.3), encoder),  # ignored in DAMP, still recorded
    ]
    assert sim.handle_command(b"\xff\xff\xff", NOW_US) is None
    assert sim.handle_command(b"", NOW_US) is None
    assert sim.undecodable == 2
    assert [r.payload for r in sim.commands] == sent
    assert [r.kind for r in sim.commands] == ["mode", "velocity"]
    assert [r.applied for r in sim.commands] == [True, False]
    assert sim.commands[0].command.mode.mode == pb.MODE_DAMP
    assert sim.commands[1].command.sequence == 2
    assert all(r.received_us == NOW_US - 2_000 for r in sim.commands)
    assert sim.mode is RobotMode.DAMP


def test_applied_command_timing_names_the_last_applied_command() -> None:
    sim = SimRobot(SimConfig(), clock_us=fixed_clock)
    encoder = codec.CommandEncoder(fixed_clock)
    assert not sim.make_telemetry().HasField("applied_cmd")
    send(sim, codec.velocity(vx=0.3), encoder)
    send(sim, codec.mode("DAMP"), encoder)
    send(sim, codec.velocity(vx=0.3), encoder)  # ignored: not applied
    timing = sim.make_telemetry().applied_cmd
    assert (timing.seq, timing.recv_us, timing.age_us) == (2, NOW_US - 2_000, 2_000)
    assert 0 < timing.proc_us < 1_000
