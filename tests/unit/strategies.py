"""Hypothesis strategies for every message of the wire contract, and helpers around them.

Values are drawn as plain nested dicts (field name -> value, sub-messages as
dicts, only the chosen oneof arm present), so the same draw can be built with
asimov-cli's classes or the maker's (`build`) and read back for comparison
(`values_of`). The strategies are derived from the descriptors, so a field added
to the proto is covered without touching this file.

Import as `import strategies` from tests in this folder (pytest puts the folder
of a test file on sys.path); other folders can add tests/unit to sys.path.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from google.protobuf.descriptor import Descriptor, FieldDescriptor
from google.protobuf.message import Message
from hypothesis import strategies as st

from asimov_cli.wire import edge_cloud_pb2 as pb

F = FieldDescriptor
UINT32 = st.integers(0, 2**32 - 1)
UINT64 = st.integers(0, 2**64 - 1)
INT32 = st.integers(-(2**31), 2**31 - 1)
INT64 = st.integers(-(2**63), 2**63 - 1)
# Every float32, including NaN, infinities, subnormals and negative zero.
FLOAT32 = st.floats(width=32)
FINITE_FLOAT32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
MAX_REPEATED = 30

MESSAGE_NAMES: tuple[str, ...] = tuple(pb.DESCRIPTOR.message_types_by_name)


def _enum_values(field: FieldDescriptor) -> st.SearchStrategy[int]:
    known = st.sampled_from([v.number for v in field.enum_type.values])
    # proto3 enums are open: a newer robot may send a number this build does not know.
    return st.one_of(known, known, INT32)


def scalar(field: FieldDescriptor) -> st.SearchStrategy[Any]:
    """Any value the wire can carry for one (non-message) field."""
    t = field.type
    if t == F.TYPE_FLOAT:
        return FLOAT32
    if t == F.TYPE_DOUBLE:
        return st.floats()
    if t == F.TYPE_BOOL:
        return st.booleans()
    if t == F.TYPE_STRING:
        return st.text(max_size=40)
    if t == F.TYPE_BYTES:
        return st.binary(max_size=40)
    if t == F.TYPE_ENUM:
        return _enum_values(field)
    if t in (F.TYPE_UINT32, F.TYPE_FIXED32):
        return UINT32
    if t in (F.TYPE_UINT64, F.TYPE_FIXED64):
        return UINT64
    if t in (F.TYPE_INT32, F.TYPE_SINT32, F.TYPE_SFIXED32):
        return INT32
    if t in (F.TYPE_INT64, F.TYPE_SINT64, F.TYPE_SFIXED64):
        return INT64
    raise AssertionError(f"no strategy for field type {t} ({field.full_name})")


def _field(field: FieldDescriptor) -> st.SearchStrategy[Any]:
    one = values(field.message_type) if field.type == F.TYPE_MESSAGE else scalar(field)
    if field.is_repeated:
        size = 4 if field.type == F.TYPE_MESSAGE else MAX_REPEATED
        return st.lists(one, max_size=size)
    return one


def values(
    descriptor: Descriptor, *, arms: dict[str, str | None] | None = None
) -> st.SearchStrategy[dict[str, Any]]:
    """Field values for one message; `arms` forces a oneof to one arm (or to none)."""
    plain = {
        f.name: _field(f)
        for f in descriptor.fields
        if f.containing_oneof is None and f.type != F.TYPE_MESSAGE
    }
    optional = {
        f.name: _field(f)
        for f in descriptor.fields
        if f.containing_oneof is None and f.type == F.TYPE_MESSAGE
    }
    oneofs = []
    for oneof in descriptor.oneofs:
        forced = (arms or {}).get(oneof.name, "")
        choices: list[st.SearchStrategy[dict[str, Any]]] = []
        for f in oneof.fields:
            if forced in ("", f.name):
                choices.append(_field(f).map(lambda v, name=f.name: {name: v}))
        if forced in ("", None):
            choices.append(st.just({}))
        oneofs.append(st.one_of(choices))

    @st.composite
    def draw(data: st.DrawFn) -> dict[str, Any]:
        out: dict[str, Any] = data(st.fixed_dictionaries(plain, optional=optional))
        for chosen in oneofs:
            out.update(data(chosen))
        return out

    return draw()


def build(cls: type[Message], fields: dict[str, Any]) -> Message:
    """A message of `cls` (either module's class) holding `fields`."""
    msg = cls()
    _fill(msg, fields)
    return msg


def _fill(msg: Message, fields: dict[str, Any]) -> None:
    descriptor = msg.DESCRIPTOR
    for name, value in fields.items():
        field = descriptor.fields_by_name[name]
        target = getattr(msg, name)
        if field.type == F.TYPE_MESSAGE:
            if field.is_repeated:
                for item in value:
                    _fill(target.add(), item)
            else:
                target.SetInParent()
                _fill(target, value)
        elif field.is_repeated:
            target.extend(value)
        else:
            setattr(msg, name, value)


def _comparable(field: FieldDescriptor, value: Any) -> Any:
    if field.type == F.TYPE_MESSAGE:
        return values_of(value)
    if field.type == F.TYPE_FLOAT:
        return "nan" if math.isnan(value) else struct.pack("<f", value)
    if field.type == F.TYPE_DOUBLE:
        return "nan" if math.isnan(value) else struct.pack("<d", value)
    return value


def values_of(msg: Message) -> dict[str, Any]:
    """Every field of `msg` in a form that compares exactly (floats by their bits).

    Unset sub-messages and oneof arms are None; scalars always have a value.
    """
    out: dict[str, Any] = {}
    for field in msg.DESCRIPTOR.fields:
        value = getattr(msg, field.name)
        if field.is_repeated:
            out[field.name] = [_comparable(field, v) for v in value]
        elif field.has_presence and not msg.HasField(field.name):
            out[field.name] = None
        else:
            out[field.name] = _comparable(field, value)
    return out


def messages(cls: type[Message]) -> st.SearchStrategy[Any]:
    """Random messages of one of asimov-cli's classes (any value the wire allows)."""
    return values(cls.DESCRIPTOR).map(lambda v: build(cls, v))


def telemetry_frames() -> st.SearchStrategy[pb.EdgeTelemetry]:
    """EdgeTelemetry shaped like a real frame: 25 joints, a full IMU, finite floats."""
    joints = st.lists(FINITE_FLOAT32, min_size=25, max_size=25)
    return st.builds(
        pb.EdgeTelemetry,
        timestamp_us=UINT64,
        fw_timestamp_us=UINT64,
        sequence=UINT32,
        fw_mode=st.sampled_from([pb.FW_MODE_DAMP, pb.FW_MODE_STAND, pb.FW_MODE_MOVE]),
        joint_pos=joints,
        joint_vel=joints,
        joint_current=joints,
        joint_temp=joints,
        imu_quat=st.lists(FINITE_FLOAT32, min_size=4, max_size=4),
        imu_gyro=st.lists(FINITE_FLOAT32, min_size=3, max_size=3),
        imu_gravity=st.lists(FINITE_FLOAT32, min_size=3, max_size=3),
        error_flags=UINT32,
        active_alerts=st.lists(messages(pb.FirmwareAlert), max_size=3),
        fw_age_ms=UINT32,
        applied_cmd=st.one_of(st.none(), messages(pb.AppliedCommandTiming)),
    )


def serialized(cls: type[Message]) -> st.SearchStrategy[bytes]:
    """Valid, non-empty wire payloads of `cls`."""
    return messages(cls).map(lambda m: m.SerializeToString()).filter(bool)
