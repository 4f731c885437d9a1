"""Telemetry and events as JSON-ready dicts, and one compact JSON line per object.

The output follows protobuf's own JSON mapping (`json_format`, with proto field
names and every field printed) with two deliberate differences: 64-bit
integers are JSON numbers rather than strings, and an absent sub-message (or an
unset arm of a oneof) is `null` rather than missing. Keys keep the proto's
field order.
Each float32 becomes the shortest decimal that reads back to the same float32,
exactly as json_format chooses it (`%.6g`, then more digits until the value
survives a round trip through float32); NaN and infinities become the strings
"NaN", "Infinity" and "-Infinity".

Telemetry arrives at 10 Hz per robot (200 Hz on the UDP lane) and `tail --json`
must keep up with it and with a recording replayed at full speed, so the hot
paths convert a frame's float arrays in one go (`telemetry_dict` for an
EdgeTelemetry, `message_dict` for any repeated float field): orjson prints a
float32 array with the shortest round-trip digits, and for finite values from
2**-13 up to 2**19 that is the very decimal json_format settles on (checked for
every float32 in that range; the opt-in test
`test_fast_path_matches_json_format_for_every_float32_in_range` repeats it).
Zeros are printed alike everywhere; any other value takes the per-value route.
"""

from __future__ import annotations

import math
import struct
import unicodedata
from collections.abc import Callable
from operator import attrgetter
from typing import Any

import numpy as np
import orjson
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

from asimov_cli.wire import edge_cloud_pb2 as pb

_F32 = struct.Struct("<f")
_FLOAT32_INTO_JSON = orjson.OPT_SERIALIZE_NUMPY


def shortest_float32(value: float) -> float | str:
    """The float json_format prints for a float32 `value` (NaN/inf as its strings)."""
    if value != value:
        return "NaN"
    if value in (math.inf, -math.inf):
        return "Infinity" if value > 0 else "-Infinity"
    precision = 6
    rounded = float(f"{value:.{precision}g}")
    while _F32.unpack(_F32.pack(rounded))[0] != value:
        precision += 1
        rounded = float(f"{value:.{precision}g}")
    return rounded


# The fast path is exact only where orjson's shortest float32 digits and
# json_format's search agree: finite values from 2**-13 up to (not including)
# 2**19, i.e. float32 exponent fields 114..145. A window of 32 exponents lets one
# addition per lane test it: 142 + e lands in 256..287 exactly for e in range.
_SAFE_EXP_LOW = 127 - 13
_LANE_BITS = 32


class _LaneMasks:
    """Per-lane constants that check a whole packed float32 array as one big integer."""

    def __init__(self, count: int) -> None:
        def lanes(word: int) -> int:
            return int.from_bytes(word.to_bytes(4, "little") * count, "little")

        self.exponent = lanes(0xFF)
        self.bias = lanes(0x100 - _SAFE_EXP_LOW)
        self.window = lanes(0x1E0)
        self.inside = lanes(0x100)

    def unsafe_lanes(self, packed: bytes) -> int:
        """Zero when every lane is in the safe range; else non-zero bits in each other lane."""
        exponent = (int.from_bytes(packed, "little") >> 23) & self.exponent
        return ((exponent + self.bias) & self.window) ^ self.inside


_MASKS: dict[int, _LaneMasks] = {}


def float32_values(packed: bytes) -> list[Any]:
    """Little-endian float32 data (a packed repeated float) as json_format's values."""
    count = len(packed) >> 2
    masks = _MASKS.get(count)
    if masks is None:
        masks = _MASKS.setdefault(count, _LaneMasks(count))
    values: list[Any] = orjson.loads(
        orjson.dumps(np.frombuffer(packed, "<f4"), option=_FLOAT32_INTO_JSON)
    )
    unsafe = masks.unsafe_lanes(packed)
    while unsafe:
        lane = ((unsafe & -unsafe).bit_length() - 1) // _LANE_BITS
        unsafe &= ~(0xFFFFFFFF << (lane * _LANE_BITS))
        # orjson already wrote ±0 right; everything else takes the exact route.
        if packed[lane * 4 : lane * 4 + 4] not in (b"\0\0\0\0", b"\0\0\0\x80"):
            values[lane] = shortest_float32(_F32.unpack_from(packed, lane * 4)[0])
    return values


def _float_bytes_class() -> Callable[[bytes], Message]:
    """A twin of EdgeTelemetry that reads each packed float field as raw bytes.

    A packed repeated float and a `bytes` field share the length-delimited wire
    type, so parsing a serialised EdgeTelemetry with this twin hands back the
    float32 data untouched, ready for `float32_values`.
    """
    proto = descriptor_pb2.FileDescriptorProto(
        name="asimov_cli/wire/jsonify_float_bytes.proto",
        package="asimov_cli.wire.jsonify",
        syntax="proto3",
    )
    twin = proto.message_type.add(name="TelemetryFloatBytes")
    for field in _TELEMETRY_FLOATS:
        twin.field.add(
            name=field.name,
            number=field.number,
            type=FieldDescriptor.TYPE_BYTES,
            label=FieldDescriptor.LABEL_OPTIONAL,
        )
    pool = descriptor_pool.DescriptorPool()
    pool.Add(proto)
    cls = message_factory.GetMessageClass(
        pool.FindMessageTypeByName("asimov_cli.wire.jsonify.TelemetryFloatBytes")
    )
    return cls.FromString


_FLOAT_NAMES = (
    "joint_pos", "joint_vel", "joint_current", "joint_temp", "imu_quat", "imu_gyro", "imu_gravity",
)  # fmt: skip
_TELEMETRY_FLOATS = [pb.EdgeTelemetry.DESCRIPTOR.fields_by_name[name] for name in _FLOAT_NAMES]
_float_bytes_of = _float_bytes_class()
_float_fields = attrgetter(*_FLOAT_NAMES)
_FW_MODE_NAMES = {v.number: v.name for v in pb.FirmwareMode.DESCRIPTOR.values}
_head = attrgetter("timestamp_us", "fw_timestamp_us", "sequence", "fw_mode")
_tail = attrgetter(
    "error_flags", "alert_count", "fw_age_ms", "last_video_timestamp_us", "last_audio_timestamp_us"
)
_alert = attrgetter("id", "severity", "value", "threshold", "first_set_us", "source_id")
_applied = attrgetter("seq", "recv_us", "proc_us", "age_us")


def telemetry_dict(msg: pb.EdgeTelemetry) -> dict[str, object]:
    """One EdgeTelemetry as a dict: proto field names, every field, enums by name."""
    # Re-serialise rather than reuse the received bytes: our own encoding is
    # always packed, which the bytes-field twin relies on; a sender may not pack.
    chunks: tuple[bytes, ...] = _float_fields(_float_bytes_of(msg.SerializeToString()))
    values = float32_values(b"".join(chunks))
    pos, vel, current, temp, quat, gyro, _gravity = chunks
    a = len(pos) >> 2
    b = a + (len(vel) >> 2)
    c = b + (len(current) >> 2)
    d = c + (len(temp) >> 2)
    e = d + (len(quat) >> 2)
    f = e + (len(gyro) >> 2)
    timestamp_us, fw_timestamp_us, sequence, fw_mode = _head(msg)
    error_flags, alert_count, fw_age_ms, video_us, audio_us = _tail(msg)
    alerts = []
    for alert in msg.active_alerts:
        a_id, severity, value, threshold, first_set_us, source_id = _alert(alert)
        alerts.append(
            {
                "id": a_id,
                "severity": severity,
                "value": value,
                "threshold": threshold,
                "first_set_us": first_set_us,
                "source_id": source_id,
            }
        )
    applied: dict[str, int] | None = None
    if msg.HasField("applied_cmd"):
        seq, recv_us, proc_us, age_us = _applied(msg.applied_cmd)
        applied = {"seq": seq, "recv_us": recv_us, "proc_us": proc_us, "age_us": age_us}
    return {
        "timestamp_us": timestamp_us,
        "fw_timestamp_us": fw_timestamp_us,
        "sequence": sequence,
        "fw_mode": _FW_MODE_NAMES.get(fw_mode, fw_mode),
        "joint_pos": values[:a],
        "joint_vel": values[a:b],
        "joint_current": values[b:c],
        "joint_temp": values[c:d],
        "imu_quat": values[d:e],
        "imu_gyro": values[e:f],
        "imu_gravity": values[f:],
        "error_flags": error_flags,
        "alert_count": alert_count,
        "active_alerts": alerts,
        "fw_age_ms": fw_age_ms,
        "last_video_timestamp_us": video_us,
        "last_audio_timestamp_us": audio_us,
        "applied_cmd": applied,
    }


def _field_value(field: FieldDescriptor, value: Any) -> Any:
    cpp = field.cpp_type
    if cpp == FieldDescriptor.CPPTYPE_MESSAGE:
        return message_dict(value)
    if cpp == FieldDescriptor.CPPTYPE_ENUM and field.enum_type is not None:
        enum_value = field.enum_type.values_by_number.get(value)
        return value if enum_value is None else enum_value.name
    if cpp == FieldDescriptor.CPPTYPE_FLOAT:
        return shortest_float32(value)
    if cpp == FieldDescriptor.CPPTYPE_DOUBLE and not math.isfinite(value):
        return "NaN" if value != value else ("Infinity" if value > 0 else "-Infinity")
    return value


def message_dict(msg: Message) -> dict[str, object]:
    """Any message by the same rules as `telemetry_dict` (the general, slower route)."""
    out: dict[str, object] = {}
    # types-protobuf types DESCRIPTOR as a union of the Python and upb classes.
    fields: list[FieldDescriptor] = list(msg.DESCRIPTOR.fields)  # type: ignore[arg-type]
    for field in fields:
        value = getattr(msg, field.name)
        if field.is_repeated and field.cpp_type == FieldDescriptor.CPPTYPE_FLOAT:
            # A RobotState holds about 110 float32s and comes at 200 Hz over UDP: the
            # array route, exact as float32 (each value is one already).
            out[field.name] = float32_values(np.fromiter(value, "<f4", len(value)).tobytes())
        elif field.is_repeated:
            out[field.name] = [_field_value(field, v) for v in value]
        elif field.has_presence and not msg.HasField(field.name):
            out[field.name] = None
        else:
            out[field.name] = _field_value(field, value)
    return out


def event_dict(msg: pb.EdgeEvent) -> dict[str, object]:
    """One EdgeEvent as a dict; the unset arms of the `event` oneof are None."""
    return message_dict(msg)


def dumps_line(obj: object) -> str:
    """`obj` as one compact line of JSON ending in a newline.

    Keys must be strings. Python floats are written with their shortest
    round-trip digits; a bare NaN or infinity (which JSON cannot carry) becomes
    null, so put values through `telemetry_dict`/`event_dict` first.
    Strings are exact, and safe on a terminal: besides the U+0000–U+001F that
    JSON requires, DEL, the C1 controls and invisible format characters are
    written as `\\uNNNN` escapes (the set `asimov_cli.model.text` escapes).
    """
    line = orjson.dumps(obj, option=orjson.OPT_APPEND_NEWLINE)
    if line.isascii() and b"\x7f" not in line:
        return line.decode()
    # Such characters can only be inside strings, where an escape means the same.
    return "".join(_json_escape(char) for char in line.decode())


# Kept in step with asimov_cli.model.text (a lower layer cannot import it).
_TERMINAL_UNSAFE = frozenset({"Cc", "Cf", "Cs", "Zl", "Zp"})


def _json_escape(char: str) -> str:
    if char < "\x7f" or not (unicodedata.category(char) in _TERMINAL_UNSAFE or char == "\u2065"):
        return char
    code = ord(char)
    if code < 0x10000:
        return f"\\u{code:04x}"
    code -= 0x10000  # a UTF-16 surrogate pair, as JSON writes characters above U+FFFF
    return f"\\u{0xD800 + (code >> 10):04x}\\u{0xDC00 + (code & 0x3FF):04x}"
