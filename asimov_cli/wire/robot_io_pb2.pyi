from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ControlMode(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CONTROL_MODE_DAMP: _ClassVar[ControlMode]
    CONTROL_MODE_STAND: _ClassVar[ControlMode]
    CONTROL_MODE_MOVE: _ClassVar[ControlMode]
    CONTROL_MODE_FAULT_DAMP: _ClassVar[ControlMode]

class CommandControl(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    COMMAND_CONTROL_POLICY: _ClassVar[CommandControl]
    COMMAND_CONTROL_TRAJECTORY: _ClassVar[CommandControl]
CONTROL_MODE_DAMP: ControlMode
CONTROL_MODE_STAND: ControlMode
CONTROL_MODE_MOVE: ControlMode
CONTROL_MODE_FAULT_DAMP: ControlMode
COMMAND_CONTROL_POLICY: CommandControl
COMMAND_CONTROL_TRAJECTORY: CommandControl

class VelocityCommand(_message.Message):
    __slots__ = ("vx", "vy", "vyaw")
    VX_FIELD_NUMBER: _ClassVar[int]
    VY_FIELD_NUMBER: _ClassVar[int]
    VYAW_FIELD_NUMBER: _ClassVar[int]
    vx: float
    vy: float
    vyaw: float
    def __init__(self, vx: _Optional[float] = ..., vy: _Optional[float] = ..., vyaw: _Optional[float] = ...) -> None: ...

class AllTrajectory(_message.Message):
    __slots__ = ("positions", "kp", "kd")
    POSITIONS_FIELD_NUMBER: _ClassVar[int]
    KP_FIELD_NUMBER: _ClassVar[int]
    KD_FIELD_NUMBER: _ClassVar[int]
    positions: _containers.RepeatedScalarFieldContainer[float]
    kp: _containers.RepeatedScalarFieldContainer[float]
    kd: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, positions: _Optional[_Iterable[float]] = ..., kp: _Optional[_Iterable[float]] = ..., kd: _Optional[_Iterable[float]] = ...) -> None: ...

class RobotCommand(_message.Message):
    __slots__ = ("mode", "command_control", "policy", "all_trajectory", "timestamp_us", "sequence", "protocol_version", "firmware_epoch_id")
    MODE_FIELD_NUMBER: _ClassVar[int]
    COMMAND_CONTROL_FIELD_NUMBER: _ClassVar[int]
    POLICY_FIELD_NUMBER: _ClassVar[int]
    ALL_TRAJECTORY_FIELD_NUMBER: _ClassVar[int]
    TIMESTAMP_US_FIELD_NUMBER: _ClassVar[int]
    SEQUENCE_FIELD_NUMBER: _ClassVar[int]
    PROTOCOL_VERSION_FIELD_NUMBER: _ClassVar[int]
    FIRMWARE_EPOCH_ID_FIELD_NUMBER: _ClassVar[int]
    mode: ControlMode
    command_control: CommandControl
    policy: VelocityCommand
    all_trajectory: AllTrajectory
    timestamp_us: int
    sequence: int
    protocol_version: int
    firmware_epoch_id: int
    def __init__(self, mode: _Optional[_Union[ControlMode, str]] = ..., command_control: _Optional[_Union[CommandControl, str]] = ..., policy: _Optional[_Union[VelocityCommand, _Mapping]] = ..., all_trajectory: _Optional[_Union[AllTrajectory, _Mapping]] = ..., timestamp_us: _Optional[int] = ..., sequence: _Optional[int] = ..., protocol_version: _Optional[int] = ..., firmware_epoch_id: _Optional[int] = ...) -> None: ...

class Alert(_message.Message):
    __slots__ = ("id", "severity", "value", "threshold", "first_set_us", "source_id")
    ID_FIELD_NUMBER: _ClassVar[int]
    SEVERITY_FIELD_NUMBER: _ClassVar[int]
    VALUE_FIELD_NUMBER: _ClassVar[int]
    THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    FIRST_SET_US_FIELD_NUMBER: _ClassVar[int]
    SOURCE_ID_FIELD_NUMBER: _ClassVar[int]
    id: int
    severity: int
    value: int
    threshold: int
    first_set_us: int
    source_id: int
    def __init__(self, id: _Optional[int] = ..., severity: _Optional[int] = ..., value: _Optional[int] = ..., threshold: _Optional[int] = ..., first_set_us: _Optional[int] = ..., source_id: _Optional[int] = ...) -> None: ...

class ThreadMetrics(_message.Message):
    __slots__ = ("max_cycle_us", "avg_cycle_us", "jitter_us")
    MAX_CYCLE_US_FIELD_NUMBER: _ClassVar[int]
    AVG_CYCLE_US_FIELD_NUMBER: _ClassVar[int]
    JITTER_US_FIELD_NUMBER: _ClassVar[int]
    max_cycle_us: int
    avg_cycle_us: int
    jitter_us: int
    def __init__(self, max_cycle_us: _Optional[int] = ..., avg_cycle_us: _Optional[int] = ..., jitter_us: _Optional[int] = ...) -> None: ...

class OnnxMetrics(_message.Message):
    __slots__ = ("avg_inference_ms", "max_inference_ms", "inference_count")
    AVG_INFERENCE_MS_FIELD_NUMBER: _ClassVar[int]
    MAX_INFERENCE_MS_FIELD_NUMBER: _ClassVar[int]
    INFERENCE_COUNT_FIELD_NUMBER: _ClassVar[int]
    avg_inference_ms: float
    max_inference_ms: float
    inference_count: int
    def __init__(self, avg_inference_ms: _Optional[float] = ..., max_inference_ms: _Optional[float] = ..., inference_count: _Optional[int] = ...) -> None: ...

class CanMetrics(_message.Message):
    __slots__ = ("frames_sent", "frames_received", "errors", "bus_offs")
    FRAMES_SENT_FIELD_NUMBER: _ClassVar[int]
    FRAMES_RECEIVED_FIELD_NUMBER: _ClassVar[int]
    ERRORS_FIELD_NUMBER: _ClassVar[int]
    BUS_OFFS_FIELD_NUMBER: _ClassVar[int]
    frames_sent: int
    frames_received: int
    errors: int
    bus_offs: int
    def __init__(self, frames_sent: _Optional[int] = ..., frames_received: _Optional[int] = ..., errors: _Optional[int] = ..., bus_offs: _Optional[int] = ...) -> None: ...

class BatteryState(_message.Message):
    __slots__ = ("voltage_v", "current_a", "soc_percent", "max_cell_temp_c", "protection_flags")
    VOLTAGE_V_FIELD_NUMBER: _ClassVar[int]
    CURRENT_A_FIELD_NUMBER: _ClassVar[int]
    SOC_PERCENT_FIELD_NUMBER: _ClassVar[int]
    MAX_CELL_TEMP_C_FIELD_NUMBER: _ClassVar[int]
    PROTECTION_FLAGS_FIELD_NUMBER: _ClassVar[int]
    voltage_v: float
    current_a: float
    soc_percent: float
    max_cell_temp_c: float
    protection_flags: int
    def __init__(self, voltage_v: _Optional[float] = ..., current_a: _Optional[float] = ..., soc_percent: _Optional[float] = ..., max_cell_temp_c: _Optional[float] = ..., protection_flags: _Optional[int] = ...) -> None: ...

class EolMotorStatus(_message.Message):
    __slots__ = ("motor_id", "position", "velocity", "current", "temperature", "error_code", "motor_name")
    MOTOR_ID_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_FIELD_NUMBER: _ClassVar[int]
    CURRENT_FIELD_NUMBER: _ClassVar[int]
    TEMPERATURE_FIELD_NUMBER: _ClassVar[int]
    ERROR_CODE_FIELD_NUMBER: _ClassVar[int]
    MOTOR_NAME_FIELD_NUMBER: _ClassVar[int]
    motor_id: int
    position: float
    velocity: float
    current: float
    temperature: float
    error_code: int
    motor_name: str
    def __init__(self, motor_id: _Optional[int] = ..., position: _Optional[float] = ..., velocity: _Optional[float] = ..., current: _Optional[float] = ..., temperature: _Optional[float] = ..., error_code: _Optional[int] = ..., motor_name: _Optional[str] = ...) -> None: ...

class RobotState(_message.Message):
    __slots__ = ("timestamp_us", "sequence", "current_mode", "joint_pos", "joint_vel", "joint_current", "joint_temp", "base_ang_vel", "projected_gravity", "base_quat", "error_flags", "last_cmd_sequence", "active_alerts", "policy_timing", "onnx_metrics", "can_health", "protocol_version", "eol_mode", "eol_status", "eol_complete", "battery", "firmware_epoch_id")
    TIMESTAMP_US_FIELD_NUMBER: _ClassVar[int]
    SEQUENCE_FIELD_NUMBER: _ClassVar[int]
    CURRENT_MODE_FIELD_NUMBER: _ClassVar[int]
    JOINT_POS_FIELD_NUMBER: _ClassVar[int]
    JOINT_VEL_FIELD_NUMBER: _ClassVar[int]
    JOINT_CURRENT_FIELD_NUMBER: _ClassVar[int]
    JOINT_TEMP_FIELD_NUMBER: _ClassVar[int]
    BASE_ANG_VEL_FIELD_NUMBER: _ClassVar[int]
    PROJECTED_GRAVITY_FIELD_NUMBER: _ClassVar[int]
    BASE_QUAT_FIELD_NUMBER: _ClassVar[int]
    ERROR_FLAGS_FIELD_NUMBER: _ClassVar[int]
    LAST_CMD_SEQUENCE_FIELD_NUMBER: _ClassVar[int]
    ACTIVE_ALERTS_FIELD_NUMBER: _ClassVar[int]
    POLICY_TIMING_FIELD_NUMBER: _ClassVar[int]
    ONNX_METRICS_FIELD_NUMBER: _ClassVar[int]
    CAN_HEALTH_FIELD_NUMBER: _ClassVar[int]
    PROTOCOL_VERSION_FIELD_NUMBER: _ClassVar[int]
    EOL_MODE_FIELD_NUMBER: _ClassVar[int]
    EOL_STATUS_FIELD_NUMBER: _ClassVar[int]
    EOL_COMPLETE_FIELD_NUMBER: _ClassVar[int]
    BATTERY_FIELD_NUMBER: _ClassVar[int]
    FIRMWARE_EPOCH_ID_FIELD_NUMBER: _ClassVar[int]
    timestamp_us: int
    sequence: int
    current_mode: ControlMode
    joint_pos: _containers.RepeatedScalarFieldContainer[float]
    joint_vel: _containers.RepeatedScalarFieldContainer[float]
    joint_current: _containers.RepeatedScalarFieldContainer[float]
    joint_temp: _containers.RepeatedScalarFieldContainer[float]
    base_ang_vel: _containers.RepeatedScalarFieldContainer[float]
    projected_gravity: _containers.RepeatedScalarFieldContainer[float]
    base_quat: _containers.RepeatedScalarFieldContainer[float]
    error_flags: int
    last_cmd_sequence: int
    active_alerts: _containers.RepeatedCompositeFieldContainer[Alert]
    policy_timing: ThreadMetrics
    onnx_metrics: OnnxMetrics
    can_health: _containers.RepeatedCompositeFieldContainer[CanMetrics]
    protocol_version: int
    eol_mode: bool
    eol_status: EolMotorStatus
    eol_complete: bool
    battery: BatteryState
    firmware_epoch_id: int
    def __init__(self, timestamp_us: _Optional[int] = ..., sequence: _Optional[int] = ..., current_mode: _Optional[_Union[ControlMode, str]] = ..., joint_pos: _Optional[_Iterable[float]] = ..., joint_vel: _Optional[_Iterable[float]] = ..., joint_current: _Optional[_Iterable[float]] = ..., joint_temp: _Optional[_Iterable[float]] = ..., base_ang_vel: _Optional[_Iterable[float]] = ..., projected_gravity: _Optional[_Iterable[float]] = ..., base_quat: _Optional[_Iterable[float]] = ..., error_flags: _Optional[int] = ..., last_cmd_sequence: _Optional[int] = ..., active_alerts: _Optional[_Iterable[_Union[Alert, _Mapping]]] = ..., policy_timing: _Optional[_Union[ThreadMetrics, _Mapping]] = ..., onnx_metrics: _Optional[_Union[OnnxMetrics, _Mapping]] = ..., can_health: _Optional[_Iterable[_Union[CanMetrics, _Mapping]]] = ..., protocol_version: _Optional[int] = ..., eol_mode: _Optional[bool] = ..., eol_status: _Optional[_Union[EolMotorStatus, _Mapping]] = ..., eol_complete: _Optional[bool] = ..., battery: _Optional[_Union[BatteryState, _Mapping]] = ..., firmware_epoch_id: _Optional[int] = ...) -> None: ...
