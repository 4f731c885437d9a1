"""asimov-cli's robot_io.proto and the maker's `asimov.io` classes agree on every byte but eol.

For every message we keep (RobotCommand, RobotState and what they carry), values
serialised by one side parse to the same values on the other, in both
directions; the descriptors match field by field; the enums match value by
value. The one difference is RobotCommand's factory end-of-line arm (field 9,
EolCommand, EolAction): ours must not have it, and a maker's command that
carries it is, to our classes, only unknown bytes, never an arm.
"""

from __future__ import annotations

import subprocess
import sys
from types import ModuleType
from typing import Any

import pytest
import strategies
from asimov_protocol.v1 import asimov_command_pb2 as vendor_command
from asimov_protocol.v1 import asimov_common_pb2 as vendor_common
from asimov_protocol.v1 import asimov_diagnostics_pb2 as vendor_diagnostics
from asimov_protocol.v1 import asimov_state_pb2 as vendor_state
from google.protobuf.descriptor import Descriptor, EnumDescriptor, FieldDescriptor
from google.protobuf.message import Message
from google.protobuf.unknown_fields import UnknownFieldSet
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.wire import robot_io
from asimov_cli.wire import robot_io_pb2 as io

VENDOR_MODULES: tuple[ModuleType, ...] = (
    vendor_command,
    vendor_state,
    vendor_common,
    vendor_diagnostics,
)
VENDOR_MESSAGES: dict[str, type[Message]] = {
    name: getattr(module, name)
    for module in VENDOR_MODULES
    for name in module.DESCRIPTOR.message_types_by_name
}
VENDOR_ENUMS: dict[str, EnumDescriptor] = {
    name: enum
    for module in VENDOR_MODULES
    for name, enum in module.DESCRIPTOR.enum_types_by_name.items()
}

NAMES: tuple[str, ...] = tuple(io.DESCRIPTOR.message_types_by_name)
EOL_ONLY_MESSAGES = {"EolCommand"}
EOL_ONLY_ENUMS = {"EolAction"}
EOL_ARM = "eol"


def classes(name: str) -> tuple[type[Message], type[Message]]:
    return getattr(io, name), VENDOR_MESSAGES[name]


def vendor_values(descriptor: Descriptor) -> st.SearchStrategy[dict[str, Any]]:
    """Values for a maker's message; RobotCommand never draws the eol arm (ours has none)."""
    if descriptor.name != "RobotCommand":
        return strategies.values(descriptor)
    arms = [f.name for f in descriptor.oneofs_by_name["command_data"].fields if f.name != EOL_ARM]
    return st.sampled_from([*arms, None]).flatmap(
        lambda arm: strategies.values(descriptor, arms={"command_data": arm})
    )


def without_eol(values: dict[str, Any]) -> dict[str, Any]:
    return {name: value for name, value in values.items() if name != EOL_ARM}


# ------------------------------------------------------------------ inventory
def test_we_have_every_message_and_enum_of_the_makers_but_the_eol_ones() -> None:
    assert set(NAMES) == set(VENDOR_MESSAGES) - EOL_ONLY_MESSAGES
    assert set(NAMES) == {
        "RobotCommand",
        "VelocityCommand",
        "AllTrajectory",
        "RobotState",
        "BatteryState",
        "EolMotorStatus",
        "Alert",
        "ThreadMetrics",
        "OnnxMetrics",
        "CanMetrics",
    }
    assert set(io.DESCRIPTOR.enum_types_by_name) == set(VENDOR_ENUMS) - EOL_ONLY_ENUMS
    assert set(io.DESCRIPTOR.enum_types_by_name) == {"ControlMode", "CommandControl"}


def test_the_makers_eol_arm_is_exactly_what_we_left_out() -> None:
    eol = vendor_command.RobotCommand.DESCRIPTOR.fields_by_name[EOL_ARM]
    assert eol.number == robot_io.EOL_FIELD_NUMBER == 9
    assert eol.message_type.name == "EolCommand"
    assert eol.containing_oneof is not None and eol.containing_oneof.name == "command_data"
    assert [v.name for v in VENDOR_ENUMS["EolAction"].values] == [
        "EOL_MOVE_MOTOR",
        "EOL_ZERO_ENCODER",
        "EOL_SET_CAN_ID",
        "EOL_FINALIZE",
    ]


def test_no_message_of_ours_has_or_reaches_the_eol_arm() -> None:
    ours = io.RobotCommand.DESCRIPTOR
    assert EOL_ARM not in ours.fields_by_name
    assert robot_io.EOL_FIELD_NUMBER not in ours.fields_by_number
    assert [f.name for f in ours.oneofs_by_name["command_data"].fields] == [
        "policy",
        "all_trajectory",
    ]
    assert not hasattr(io, "EolCommand") and not hasattr(io, "EolAction")
    for name in NAMES:
        for field in getattr(io, name).DESCRIPTOR.fields:
            assert field.message_type is None or field.message_type.name != "EolCommand"
            assert field.enum_type is None or field.enum_type.name != "EolAction"


# ---------------------------------------------------------------- descriptors
def _label(field: FieldDescriptor) -> str:
    if field.is_repeated:
        return "repeated"
    return "required" if field.is_required else "optional"


def _field_shape(field: FieldDescriptor) -> tuple[object, ...]:
    return (
        field.number,
        field.name,
        field.type,
        _label(field),
        field.is_packed,
        field.has_presence,
        field.containing_oneof.name if field.containing_oneof else None,
        field.message_type.name if field.message_type else None,
        field.enum_type.name if field.enum_type else None,
        field.json_name,
    )


def _message_shape(message: Descriptor, skip: frozenset[str] = frozenset()) -> list[object]:
    return [
        _field_shape(f)
        for f in sorted(message.fields, key=lambda f: f.number)
        if f.name not in skip
    ]


@pytest.mark.parametrize("name", NAMES)
def test_descriptors_match_field_by_field(name: str) -> None:
    ours, theirs = (cls.DESCRIPTOR for cls in classes(name))
    skip = frozenset({EOL_ARM}) if name == "RobotCommand" else frozenset()
    assert _message_shape(ours) == _message_shape(theirs, skip)
    assert [o.name for o in ours.oneofs] == [o.name for o in theirs.oneofs]
    for ours_oneof in ours.oneofs:
        theirs_oneof = theirs.oneofs_by_name[ours_oneof.name]
        assert [f.name for f in ours_oneof.fields] == [
            f.name for f in theirs_oneof.fields if f.name not in skip
        ]


@pytest.mark.parametrize("enum", ["ControlMode", "CommandControl"])
def test_enums_match_value_by_value(enum: str) -> None:
    ours = io.DESCRIPTOR.enum_types_by_name[enum]
    theirs = VENDOR_ENUMS[enum]
    assert [(v.name, v.number) for v in ours.values] == [(v.name, v.number) for v in theirs.values]


def test_enum_constants_are_the_published_numbers() -> None:
    for module in (io, vendor_common):
        assert (
            module.CONTROL_MODE_DAMP,
            module.CONTROL_MODE_STAND,
            module.CONTROL_MODE_MOVE,
            module.CONTROL_MODE_FAULT_DAMP,
        ) == (0, 1, 2, 5)
        assert (module.COMMAND_CONTROL_POLICY, module.COMMAND_CONTROL_TRAJECTORY) == (0, 1)


def test_our_file_lives_apart_from_the_makers_in_one_pool() -> None:
    assert io.DESCRIPTOR.package == "asimov_cli.wire.sdk.v1"
    assert vendor_command.DESCRIPTOR.package == "asimov.io"
    assert io.DESCRIPTOR.name not in {m.DESCRIPTOR.name for m in VENDOR_MODULES}
    assert io.DESCRIPTOR.pool is vendor_command.DESCRIPTOR.pool


@pytest.mark.parametrize(
    "order",
    [
        "import asimov_cli.wire.robot_io_pb2, asimov_protocol.v1.asimov_command_pb2, "
        "asimov_protocol.v1.asimov_state_pb2",
        "import asimov_protocol.v1.asimov_state_pb2, asimov_protocol.v1.asimov_command_pb2, "
        "asimov_cli.wire.robot_io_pb2",
    ],
)
def test_both_modules_load_in_one_process_in_either_order(order: str) -> None:
    result = subprocess.run(
        [sys.executable, "-c", order + "; import asimov_cli.wire.edge_cloud_pb2"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr


# ----------------------------------------------------------------- round trips
@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_ours_serialised_parses_the_same_with_the_makers(name: str, data: st.DataObject) -> None:
    ours_cls, theirs_cls = classes(name)
    fields = data.draw(strategies.values(ours_cls.DESCRIPTOR), label="fields")
    ours = strategies.build(ours_cls, fields)
    theirs = theirs_cls.FromString(ours.SerializeToString())
    assert without_eol(strategies.values_of(theirs)) == strategies.values_of(ours)
    assert not UnknownFieldSet(theirs)  # every byte we wrote is a field the maker knows
    if name == "RobotCommand":
        assert theirs.WhichOneof("command_data") != EOL_ARM and not theirs.HasField(EOL_ARM)
    rebuilt = strategies.build(theirs_cls, fields)
    assert strategies.values_of(ours) == without_eol(strategies.values_of(rebuilt))


@pytest.mark.parametrize("name", NAMES)
@given(data=st.data())
def test_makers_serialised_parses_the_same_with_ours(name: str, data: st.DataObject) -> None:
    ours_cls, theirs_cls = classes(name)
    fields = data.draw(vendor_values(theirs_cls.DESCRIPTOR), label="fields")
    theirs = strategies.build(theirs_cls, fields)
    ours = ours_cls.FromString(theirs.SerializeToString())
    assert strategies.values_of(ours) == without_eol(strategies.values_of(theirs))
    # Same bytes back: nothing was dropped into unknown fields on our side.
    assert not UnknownFieldSet(ours)
    assert ours.SerializeToString(deterministic=True) == theirs.SerializeToString(
        deterministic=True
    )


def test_the_makers_robot_command_strategy_never_draws_eol() -> None:
    seen: set[str | None] = set()

    @given(vendor_values(vendor_command.RobotCommand.DESCRIPTOR))
    def draw(fields: dict[str, Any]) -> None:
        assert EOL_ARM not in fields
        seen.add(strategies.build(vendor_command.RobotCommand, fields).WhichOneof("command_data"))

    draw()
    assert seen == {"policy", "all_trajectory", None}


ARMS = [
    (name, oneof.name, arm.name)
    for name in NAMES
    for oneof in getattr(io, name).DESCRIPTOR.oneofs
    for arm in oneof.fields
]


def test_the_oneof_arms_are_the_ones_we_mean_to_have() -> None:
    assert ARMS == [
        ("RobotCommand", "command_data", "policy"),
        ("RobotCommand", "command_data", "all_trajectory"),
    ]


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
    assert without_eol(strategies.values_of(theirs)) == strategies.values_of(ours)


# ------------------------------------------------------------------------ eol
@given(strategies.values(vendor_command.RobotCommand.DESCRIPTOR, arms={"command_data": EOL_ARM}))
def test_a_makers_eol_command_is_only_unknown_bytes_to_ours(fields: dict[str, Any]) -> None:
    theirs = strategies.build(vendor_command.RobotCommand, fields)
    assert theirs.WhichOneof("command_data") == EOL_ARM
    ours = io.RobotCommand.FromString(theirs.SerializeToString())
    assert ours.WhichOneof("command_data") is None
    assert not ours.HasField("policy") and not ours.HasField("all_trajectory")
    # Every other field reads the same; the arm is kept only as unknown field 9.
    expected = without_eol(strategies.values_of(theirs))
    assert strategies.values_of(ours) == expected
    assert [u.field_number for u in UnknownFieldSet(ours)] == [robot_io.EOL_FIELD_NUMBER]
    assert robot_io.EOL_FIELD_NUMBER not in [f.number for f, _ in ours.ListFields()]
    # The bytes are kept, not understood: they are the maker's arm, unchanged.
    back = vendor_command.RobotCommand.FromString(ours.SerializeToString())
    assert back.WhichOneof("command_data") == EOL_ARM
    assert back.eol == theirs.eol


@pytest.mark.parametrize("action", [a.number for a in VENDOR_ENUMS["EolAction"].values])
def test_robot_io_decodes_an_eol_command_without_an_arm(action: int) -> None:
    theirs = vendor_command.RobotCommand(
        mode=vendor_common.CONTROL_MODE_DAMP,
        sequence=4,
        protocol_version=1,
        eol=vendor_command.EolCommand(action=action, motor_id=3, new_can_id=9),
    )
    ours = robot_io.decode_robot_command(theirs.SerializeToString())
    assert ours is not None
    assert ours.WhichOneof("command_data") is None
    assert (ours.mode, ours.sequence, ours.protocol_version) == (io.CONTROL_MODE_DAMP, 4, 1)
