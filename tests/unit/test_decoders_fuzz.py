"""Decoders never raise on bad bytes: they count them and keep decoding."""

from __future__ import annotations

from collections.abc import Callable

import pytest
import strategies
from google.protobuf.message import Message
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.wire import codec
from asimov_cli.wire import edge_cloud_pb2 as pb

Decoder = Callable[[bytes, codec.DecodeStats], Message | None]
DECODERS: list[tuple[Decoder, type[Message]]] = [
    (codec.decode_telemetry, pb.EdgeTelemetry),
    (codec.decode_event, pb.EdgeEvent),
]
IDS = ["telemetry", "event"]
# Payloads no parser can read: a truncated varint, an invalid wire type, a
# length that runs past the end, a group that never closes.
GARBAGE = [b"\x08\xff", b"\x07", b"\x52\x64\x00\x00", b"\x0b", b"\xff" * 12]


@pytest.mark.parametrize(("decode", "cls"), DECODERS, ids=IDS)
@given(payloads=st.lists(st.binary(max_size=200), max_size=20))
def test_random_bytes_never_raise_and_every_payload_is_counted(
    decode: Decoder, cls: type[Message], payloads: list[bytes]
) -> None:
    stats = codec.DecodeStats()
    results = [decode(p, stats) for p in payloads]
    assert stats.ok + stats.empty + stats.malformed == len(payloads)
    assert stats.empty == payloads.count(b"")
    assert stats.ok == sum(r is not None for r in results)
    assert all(r is None or isinstance(r, cls) for r in results)


@given(st.binary(max_size=300))
def test_decode_command_never_raises(payload: bytes) -> None:
    result = codec.decode_command(payload)
    assert result is None or isinstance(result, pb.CloudCommand)


@pytest.mark.parametrize(("decode", "cls"), DECODERS, ids=IDS)
@pytest.mark.parametrize("garbage", GARBAGE)
def test_garbage_counts_as_malformed_and_the_next_payload_decodes(
    decode: Decoder, cls: type[Message], garbage: bytes
) -> None:
    good = cls(sequence=7).SerializeToString()
    stats = codec.DecodeStats()
    assert decode(garbage, stats) is None
    assert (stats.malformed, stats.empty, stats.ok) == (1, 0, 0)
    assert "malformed" in stats.last_error and cls.__name__ in stats.last_error
    decoded = decode(good, stats)
    assert decoded is not None and decoded.sequence == 7  # type: ignore[attr-defined]
    assert (stats.ok, stats.bad) == (1, 1)


@pytest.mark.parametrize(("decode", "cls"), DECODERS, ids=IDS)
def test_empty_payload_is_counted_apart_from_malformed(decode: Decoder, cls: type[Message]) -> None:
    stats = codec.DecodeStats()
    assert decode(b"", stats) is None
    assert (stats.empty, stats.malformed, stats.bad) == (1, 0, 1)
    assert "empty" in stats.last_error
    assert codec.decode_command(b"") is None


def _truncations(payload: bytes) -> st.SearchStrategy[bytes]:
    return st.integers(1, len(payload) - 1).map(lambda n: payload[:n])


@given(frame=strategies.telemetry_frames(), data=st.data())
def test_a_frame_cut_inside_its_joint_data_is_malformed(
    frame: pb.EdgeTelemetry, data: st.DataObject
) -> None:
    payload = frame.SerializeToString()
    # Fields go out in number order, so joint_pos (10, packed: tag, length 100,
    # then 100 bytes of floats) starts right after fields 1-4.
    head = pb.EdgeTelemetry(
        timestamp_us=frame.timestamp_us,
        fw_timestamp_us=frame.fw_timestamp_us,
        sequence=frame.sequence,
        fw_mode=frame.fw_mode,
    ).ByteSize()
    assert payload[head : head + 2] == b"\x52\x64"
    start = head + 2
    cut = data.draw(st.integers(start - 1, start + 99), label="cut")
    stats = codec.DecodeStats()
    assert codec.decode_telemetry(payload[:cut], stats) is None
    assert stats.malformed == 1
    decoded = codec.decode_telemetry(payload, stats)
    assert decoded == frame and stats.ok == 1


@pytest.mark.parametrize(("decode", "cls"), DECODERS, ids=IDS)
@given(data=st.data())
def test_truncated_payloads_never_raise_and_good_ones_still_decode(
    decode: Decoder, cls: type[Message], data: st.DataObject
) -> None:
    payload = data.draw(strategies.serialized(cls).filter(lambda p: len(p) > 1), label="payload")
    cut = data.draw(_truncations(payload), label="cut")
    stats = codec.DecodeStats()
    first = decode(cut, stats)
    assert (first is None) == (stats.malformed == 1)
    again = decode(payload, stats)
    assert again is not None
    assert again.SerializeToString(deterministic=True) == cls.FromString(payload).SerializeToString(
        deterministic=True
    )


@given(st.lists(st.one_of(st.just(b""), st.sampled_from(GARBAGE), st.just(b"good")), max_size=30))
def test_a_stream_of_mixed_payloads_keeps_decoding(kinds: list[bytes]) -> None:
    good = pb.EdgeTelemetry(sequence=99, joint_pos=[0.5] * 25).SerializeToString()
    stats = codec.DecodeStats()
    decoded = [codec.decode_telemetry(good if k == b"good" else k, stats) for k in kinds]
    assert stats.ok == kinds.count(b"good")
    assert stats.empty == kinds.count(b"")
    assert stats.malformed == len(kinds) - stats.ok - stats.empty
    assert all(
        d is not None and d.sequence == 99
        for d, k in zip(decoded, kinds, strict=True)
        if k == b"good"
    )
