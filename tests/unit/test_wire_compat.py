"""asimov-cli's proto and the maker's `asimov_protocol` agree on every byte.

For every message, values serialised by one side parse to the same values on
the other, in both directions; the two descriptors match field by field; and
the Mode/FirmwareMode numbering trap is pinned.
"""

from __future__ import annotations

import struct
import subprocess
import sys

import pytest
import strategies
from asimov_protocol.v1 import edge_cloud_pb2 as vendor
from google.protobuf.descriptor import Descriptor, EnumDescriptor
from google.protobuf.message import Message
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.model.modes import RobotMode, mode_from_command, mode_from_telemetry
from asimov_cli.wire import edge_cloud_pb2 as pb

NAMES = strategies.MESSAGE_NAMES


def classes(name: str) -> tuple[type[Message], type[Message]]:
    return getattr(pb, name), getattr(vendor, name)


def test_every_message_and_enum_exists_on_both_sides() -> None:
    assert set(pb.DESCRIPTOR.message_types_by_name) == set(vendor.DESCRIPTOR.message_types_by_name)
    assert set(pb.DESCRIPTOR.enum_types_by_name) == set(vendor.DESCRIPTOR.enum_types_by_name)
    assert len(NAMES) == 14


@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_ours_serialised_parses_the_same_with_the_makers(name: str, data: st.DataObject) -> None:
    ours_cls, theirs_cls = classes(name)
    fields = data.draw(strategies.values(ours_cls.DESCRIPTOR), label="fields")
    ours = strategies.build(ours_cls, fields)
    theirs = theirs_cls.FromString(ours.SerializeToString())
    assert strategies.values_of(theirs) == strategies.values_of(ours)
    assert strategies.values_of(ours) == strategies.values_of(strategies.build(theirs_cls, fields))


@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_makers_serialised_parses_the_same_with_ours(name: str, data: st.DataObject) -> None:
    ours_cls, theirs_cls = classes(name)
    fields = data.draw(strategies.values(theirs_cls.DESCRIPTOR), label="fields")
    theirs = strategies.build(theirs_cls, fields)
    payload = theirs.SerializeToString()
    ours = ours_cls.FromString(payload)
    assert strategies.values_of(ours) == strategies.values_of(theirs)
    # Same bytes back: nothing was dropped into unknown fields on our side.
    assert ours.SerializeToString(deterministic=True) == theirs.SerializeToString(
        deterministic=True
    )


ARMS = [
    (name, oneof.name, arm.name)
    for name in NAMES
    for oneof in getattr(pb, name).DESCRIPTOR.oneofs
    for arm in oneof.fields
]


def test_the_oneof_arms_are_the_ones_the_contract_names() -> None:
    assert {(n, o, a) for n, o, a in ARMS} == {
        ("CloudCommand", "command", "velocity"),
        ("CloudCommand", "command", "trajectory"),
        ("CloudCommand", "command", "mode"),
        ("TrajectoryRequest", "source", "id"),
        ("TrajectoryRequest", "source", "full"),
        ("EdgeEvent", "event", "error"),
        ("EdgeEvent", "event", "diagnostics"),
        ("EdgeEvent", "event", "controller"),
    }


@pytest.mark.parametrize(("name", "oneof", "arm"), ARMS)
@given(data=st.data())
def test_each_oneof_arm_survives_both_directions(
    name: str, oneof: str, arm: str, data: st.DataObject
) -> None:
    ours_cls, theirs_cls = classes(name)
    fields = data.draw(strategies.values(ours_cls.DESCRIPTOR, arms={oneof: arm}))
    ours = strategies.build(ours_cls, fields)
    theirs = theirs_cls.FromString(ours.SerializeToString())
    assert theirs.WhichOneof(oneof) == arm
    assert ours_cls.FromString(theirs.SerializeToString()).WhichOneof(oneof) == arm
    assert strategies.values_of(theirs) == strategies.values_of(ours)


@given(
    st.lists(strategies.FLOAT32, min_size=1, max_size=60),
    strategies.UINT64,
    strategies.UINT64,
)
def test_packed_floats_and_64_bit_values_cross_exactly(
    floats: list[float], stamp: int, video: int
) -> None:
    ours = pb.EdgeTelemetry(
        timestamp_us=stamp, last_video_timestamp_us=video, joint_pos=floats, imu_gyro=floats
    )
    payload = ours.SerializeToString()
    # Packed: one tag (field 10, wire type 2), the byte length, then float32 data.
    packed = struct.pack(f"<{len(floats)}f", *floats)
    assert bytes([10 << 3 | 2]) + _varint(len(packed)) + packed in payload
    theirs = vendor.EdgeTelemetry.FromString(payload)
    assert theirs.timestamp_us == stamp and theirs.last_video_timestamp_us == video
    assert strategies.values_of(theirs) == strategies.values_of(ours)


def _varint(value: int) -> bytes:
    out = bytearray()
    while value > 0x7F:
        out.append(value & 0x7F | 0x80)
        value >>= 7
    return bytes([*out, value])


def _enum_shape(enum: EnumDescriptor) -> list[tuple[str, int]]:
    return [(v.name, v.number) for v in enum.values]


def _message_shape(message: Descriptor) -> list[tuple[object, ...]]:
    return [
        (
            f.number,
            f.name,
            f.type,
            f.is_repeated,
            f.is_packed,
            f.has_presence,
            f.containing_oneof.name if f.containing_oneof else None,
            f.message_type.name if f.message_type else None,
            f.enum_type.name if f.enum_type else None,
            f.json_name,
        )
        for f in sorted(message.fields, key=lambda f: f.number)
    ]


@pytest.mark.parametrize("name", NAMES)
def test_descriptors_match_field_by_field(name: str) -> None:
    ours, theirs = (cls.DESCRIPTOR for cls in classes(name))
    assert _message_shape(ours) == _message_shape(theirs)
    assert [o.name for o in ours.oneofs] == [o.name for o in theirs.oneofs]
    assert [e.name for e in ours.enum_types] == [e.name for e in theirs.enum_types]


@pytest.mark.parametrize("enum", ["Mode", "FirmwareMode", "Subsystem"])
def test_enums_match_value_by_value(enum: str) -> None:
    ours = pb.DESCRIPTOR.enum_types_by_name[enum]
    theirs = vendor.DESCRIPTOR.enum_types_by_name[enum]
    assert _enum_shape(ours) == _enum_shape(theirs)


def test_the_two_files_live_apart_in_one_pool() -> None:
    assert pb.DESCRIPTOR.package == "asimov_cli.wire.v1"
    assert vendor.DESCRIPTOR.package == "menlo.edge"
    assert pb.DESCRIPTOR.name != vendor.DESCRIPTOR.name
    assert pb.DESCRIPTOR.pool is vendor.DESCRIPTOR.pool


@pytest.mark.parametrize(
    "order",
    [
        "import asimov_cli.wire.edge_cloud_pb2, asimov_protocol.v1.edge_cloud_pb2",
        "import asimov_protocol.v1.edge_cloud_pb2, asimov_cli.wire.edge_cloud_pb2",
    ],
)
def test_both_modules_load_in_one_process_in_either_order(order: str) -> None:
    result = subprocess.run(
        [sys.executable, "-c", order + "; import asimov_cli.model.alerts"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr


def test_mode_numbering_trap_is_as_published() -> None:
    for module in (pb, vendor):
        assert (module.MODE_STAND, module.MODE_DAMP) == (0, 1)
        assert (module.FW_MODE_DAMP, module.FW_MODE_STAND, module.FW_MODE_MOVE) == (0, 1, 2)
    # The same mode, different numbers: only names may be compared.
    assert pb.MODE_DAMP != pb.FW_MODE_DAMP
    assert pb.MODE_STAND != pb.FW_MODE_STAND


def test_modes_map_by_name_not_number() -> None:
    assert mode_from_command(pb.MODE_DAMP) is RobotMode.DAMP
    assert mode_from_command(pb.MODE_STAND) is RobotMode.STAND
    assert mode_from_telemetry(pb.FW_MODE_DAMP) is RobotMode.DAMP
    assert mode_from_telemetry(pb.FW_MODE_STAND) is RobotMode.STAND
    assert mode_from_telemetry(pb.FW_MODE_MOVE) is RobotMode.MOVE
    # Read numerically, command 1 (DAMP) would be telemetry 1 (STAND).
    assert mode_from_command(1) is not mode_from_telemetry(1)


def test_modes_read_off_the_makers_bytes() -> None:
    command = vendor.CloudCommand(mode=vendor.ModeCommand(mode=vendor.MODE_DAMP))
    parsed = pb.CloudCommand.FromString(command.SerializeToString())
    assert mode_from_command(parsed.mode.mode) is RobotMode.DAMP
    frame = vendor.EdgeTelemetry(fw_mode=vendor.FW_MODE_DAMP, sequence=3)
    decoded = pb.EdgeTelemetry.FromString(frame.SerializeToString())
    assert mode_from_telemetry(decoded.fw_mode) is RobotMode.DAMP
    assert mode_from_telemetry(7) is RobotMode.UNKNOWN
    assert mode_from_command(7) is RobotMode.UNKNOWN
