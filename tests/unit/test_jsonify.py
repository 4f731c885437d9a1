"""JSON output matches protobuf's json_format, up to the documented differences only.

Differences (module docstring of asimov_cli.wire.jsonify): 64-bit integers are
numbers, not strings; absent sub-messages and unset oneof arms are null, not
missing. Everything else, floats included, must be the same value of the same
JSON type (a float stays a float, -0.0 stays negative).
"""

from __future__ import annotations

import inspect
import json
import math
import os
import random
import struct
from typing import Any

import pytest
import strategies
from google.protobuf import json_format
from google.protobuf.descriptor import Descriptor, FieldDescriptor
from google.protobuf.internal.type_checkers import ToShortestFloat
from google.protobuf.message import Message
from hypothesis import example, given
from hypothesis import strategies as st

from asimov_cli.model.text import is_unsafe
from asimov_cli.wire import edge_cloud_pb2 as pb
from asimov_cli.wire import jsonify
from asimov_cli.wire import robot_io_pb2 as io

F = FieldDescriptor
INT64_TYPES = {F.TYPE_INT64, F.TYPE_UINT64, F.TYPE_SINT64, F.TYPE_FIXED64, F.TYPE_SFIXED64}
JSON_FORMAT_OPTIONS = {
    "preserving_proto_field_name": True,
    "always_print_fields_with_no_presence": True,
    "unquote_int64_if_possible": True,
}


def test_the_json_format_options_exist_in_this_protobuf() -> None:
    parameters = inspect.signature(json_format.MessageToJson).parameters
    assert set(JSON_FORMAT_OPTIONS) <= set(parameters)


def normalised(descriptor: Descriptor, obj: dict[str, Any]) -> dict[str, Any]:
    """json_format's output with the documented differences applied, nothing more."""
    assert set(obj) <= set(descriptor.fields_by_name), set(obj) - set(descriptor.fields_by_name)
    out: dict[str, Any] = {}
    for field in descriptor.fields:
        if field.name not in obj:
            assert field.has_presence and not field.is_repeated, field.name
            out[field.name] = None
            continue
        value = obj[field.name]
        if field.type == F.TYPE_MESSAGE:
            sub = field.message_type
            value = (
                [normalised(sub, v) for v in value] if field.is_repeated else normalised(sub, value)
            )
        elif field.type in INT64_TYPES:
            value = [int(v) for v in value] if field.is_repeated else int(value)
        out[field.name] = value
    return out


def same(a: Any, b: Any, path: str = "$") -> None:
    """Equal as JSON values of the same type; floats compared by their exact repr."""
    assert type(a) is type(b), f"{path}: {a!r} ({type(a).__name__}) vs {b!r} ({type(b).__name__})"
    if isinstance(a, dict):
        assert list(a) == list(b), path
        for key in a:
            same(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert repr(a) == repr(b), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


def _reject_constant(name: str) -> None:
    raise AssertionError(f"bare {name} in JSON output")


def ours(msg: Message) -> Any:
    if isinstance(msg, pb.EdgeTelemetry):
        line = jsonify.dumps_line(jsonify.telemetry_dict(msg))
    elif isinstance(msg, io.RobotState):
        line = jsonify.dumps_line(jsonify.message_dict(msg))
    else:
        assert isinstance(msg, pb.EdgeEvent)
        line = jsonify.dumps_line(jsonify.event_dict(msg))
    assert line.endswith("\n") and line.count("\n") == 1
    return json.loads(line, parse_constant=_reject_constant)


def theirs(msg: Message) -> dict[str, Any]:
    text = json_format.MessageToJson(msg, **JSON_FORMAT_OPTIONS)  # type: ignore[arg-type]
    return normalised(msg.DESCRIPTOR, json.loads(text))


@given(strategies.messages(pb.EdgeTelemetry))
@example(pb.EdgeTelemetry())
@example(pb.EdgeTelemetry(joint_pos=[0.0, -0.0, math.nan, math.inf, -math.inf, 1e-45, 3.4e38]))
def test_any_telemetry_matches_json_format(msg: pb.EdgeTelemetry) -> None:
    same(ours(msg), theirs(msg))


@given(strategies.telemetry_frames())
def test_realistic_frames_match_json_format(msg: pb.EdgeTelemetry) -> None:
    same(ours(msg), theirs(msg))


@given(strategies.messages(io.RobotState))
@example(io.RobotState())
@example(io.RobotState(joint_pos=[0.0, -0.0, math.nan, math.inf, -math.inf, 1e-45, 3.4e38]))
def test_any_robot_state_matches_json_format(msg: io.RobotState) -> None:
    # The SDK's state (200 Hz on the UDP lane) takes message_dict's float-array route.
    same(ours(msg), theirs(msg))


@given(strategies.messages(pb.EdgeEvent))
@example(pb.EdgeEvent())
def test_any_event_matches_json_format(msg: pb.EdgeEvent) -> None:
    same(ours(msg), theirs(msg))


def _json_format_float(value: float) -> Any:
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return "Infinity" if value > 0 else "-Infinity"
    return ToShortestFloat(value)


def _exact(values: list[float]) -> list[Any]:
    return [_json_format_float(v) for v in values]


@given(st.lists(strategies.FLOAT32, max_size=120))
def test_batched_float32_values_are_json_formats_choice(values: list[float]) -> None:
    packed = struct.pack(f"<{len(values)}f", *values)
    same(jsonify.float32_values(packed), _exact(values))


@pytest.mark.parametrize("sign", [0, 1])
def test_every_float32_exponent_takes_the_right_route(sign: int) -> None:
    """A sweep of every exponent field (normal, subnormal, inf/NaN) with random mantissas."""
    rng = random.Random(sign)
    words = [
        sign << 31 | exponent << 23 | mantissa
        for exponent in range(256)
        for mantissa in [0, 1, (1 << 23) - 1, *(rng.randrange(1 << 23) for _ in range(150))]
    ]
    packed = struct.pack(f"<{len(words)}I", *words)
    expected = _exact(list(struct.unpack(f"<{len(words)}f", packed)))
    same(jsonify.float32_values(packed), expected)
    for word, value in zip(words, expected, strict=True):
        single = jsonify.shortest_float32(struct.unpack("<f", struct.pack("<I", word))[0])
        same(single, value)


@pytest.mark.skipif(
    not os.environ.get("ASIMOV_FLOAT32_EXHAUSTIVE"),
    reason="minutes per sign; set ASIMOV_FLOAT32_EXHAUSTIVE=1 (e.g. after an orjson upgrade)",
)
@pytest.mark.timeout(7200)
@pytest.mark.parametrize("sign", [0, 1])
def test_fast_path_matches_json_format_for_every_float32_in_range(sign: int) -> None:
    """Every float32 the fast path trusts to orjson (exponent fields 114..145)."""
    chunk = 1 << 20
    for exponent in range(114, 146):
        for start in range(0, 1 << 23, chunk):
            words = [sign << 31 | exponent << 23 | m for m in range(start, start + chunk)]
            packed = struct.pack(f"<{chunk}I", *words)
            got = jsonify.float32_values(packed)
            exact = struct.unpack(f"<{chunk}f", packed)
            wrong = [v for v, g in zip(exact, got, strict=True) if ToShortestFloat(v) != g]
            assert not wrong, f"exponent {exponent}: {wrong[:5]}"


def test_text_is_the_short_decimal_and_enums_are_names() -> None:
    msg = pb.EdgeTelemetry(
        fw_mode=pb.FW_MODE_STAND, joint_pos=[0.3, 0.1, -2.5], timestamp_us=2**64 - 1
    )
    line = jsonify.dumps_line(jsonify.telemetry_dict(msg))
    assert '"joint_pos":[0.3,0.1,-2.5]' in line
    assert '"fw_mode":"FW_MODE_STAND"' in line
    assert '"timestamp_us":18446744073709551615' in line
    assert '"applied_cmd":null' in line
    assert " " not in line


def test_an_enum_number_the_build_does_not_know_stays_a_number() -> None:
    assert jsonify.telemetry_dict(pb.EdgeTelemetry(fw_mode=9))["fw_mode"] == 9
    event = pb.EdgeEvent(error=pb.EdgeError(subsystem=42, code="X"))
    assert jsonify.event_dict(event)["error"] == {"subsystem": 42, "code": "X", "message": ""}


def test_every_field_is_present_with_lists_for_repeated_fields() -> None:
    d = jsonify.telemetry_dict(pb.EdgeTelemetry())
    assert list(d) == [f.name for f in pb.EdgeTelemetry.DESCRIPTOR.fields]
    assert d["joint_pos"] == [] and d["active_alerts"] == [] and d["applied_cmd"] is None
    assert d["fw_mode"] == "FW_MODE_DAMP"


def test_event_arms_that_are_not_set_are_null() -> None:
    event = pb.EdgeEvent(
        timestamp_us=5, controller=pb.ControllerEvent(previous="ble", current="cloud")
    )
    d = jsonify.event_dict(event)
    assert (d["error"], d["diagnostics"]) == (None, None)
    assert d["controller"] == {"previous": "ble", "current": "cloud", "reason": ""}
    empty = jsonify.event_dict(pb.EdgeEvent())
    assert (empty["error"], empty["diagnostics"], empty["controller"]) == (None, None, None)


def test_non_finite_floats_are_json_formats_strings() -> None:
    msg = pb.EdgeTelemetry(imu_gyro=[math.nan, math.inf, -math.inf])
    assert jsonify.telemetry_dict(msg)["imu_gyro"] == ["NaN", "Infinity", "-Infinity"]
    diag = pb.EdgeEvent(diagnostics=pb.EdgeDiagnostics(onnx_avg_ms=math.nan))
    assert jsonify.event_dict(diag)["diagnostics"]["onnx_avg_ms"] == "NaN"  # type: ignore[index]


@given(st.dictionaries(st.text(), st.one_of(st.text(), st.integers(-(2**63), 2**64 - 1))))
def test_dumps_line_is_one_compact_line_of_valid_json(obj: dict[str, Any]) -> None:
    line = jsonify.dumps_line(obj)
    assert line.endswith("\n") and "\n" not in line[:-1]
    assert json.loads(line) == obj
    # As json.dumps writes it, but with every terminal-unsafe character as a \u escape.
    plain = json.dumps(obj, separators=(",", ":"), ensure_ascii=False)
    assert (
        line
        == "".join(json.dumps(char)[1:-1] if is_unsafe(char) else char for char in plain) + "\n"
    )
    assert not any(is_unsafe(char) for char in line[:-1])


def test_dumps_line_escapes_c1_controls_and_format_characters() -> None:
    text = "\u009b2J \x7f \u202e \ufeff \U000e0041 é ✓"
    line = jsonify.dumps_line({"m": text})
    assert line == '{"m":"\\u009b2J \\u007f \\u202e \\ufeff \\udb40\\udc41 é ✓"}\n'
    assert json.loads(line) == {"m": text}


def test_dumps_line_never_writes_a_bare_nan() -> None:
    line = jsonify.dumps_line({"x": math.nan, "y": [math.inf]})
    assert json.loads(line, parse_constant=_reject_constant) == {"x": None, "y": [None]}
