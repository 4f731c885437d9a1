"""Pure codec: validated command builders, the CloudCommand envelope, and decoders.

Nothing here does I/O. Builders raise `CommandError` (a ValueError with one
clear sentence) before anything can be sent; decoders never raise on bad bytes,
they count what they could not read and let the stream go on.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

from google.protobuf.message import DecodeError, Message

from asimov_cli.wire import edge_cloud_pb2 as pb

JOINT_COUNT = 25
VX_LIMIT = 2.0  # m/s
VY_LIMIT = 1.0  # m/s
VYAW_LIMIT = 2.0  # rad/s
KP_MAX = 500.0
KD_MAX = 5.0
# LiveKit's guidance for one reliable data packet (facts §2); the SDK refuses
# anything over 64,000 bytes, but large reliable packets stall the channel.
MAX_COMMAND_BYTES = 15 * 1024
FLOAT32_MAX = 3.4028234663852886e38

CommandBody = pb.VelocityCommand | pb.TrajectoryRequest | pb.ModeCommand
ModeName = Literal["STAND", "DAMP"]


class CommandError(ValueError):
    """A command that must not be sent; the message says why in one sentence."""


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CommandError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise CommandError(f"{name} must be a finite number, got {value}")
    return float(value)


def _float32(name: str, value: float) -> float:
    value = _finite(name, value)
    if abs(value) > FLOAT32_MAX:
        # The wire carries float32: a larger finite value would arrive as infinity.
        raise CommandError(
            f"{name} must fit a 32-bit float (at most {FLOAT32_MAX:.7g}), got {value:g}"
        )
    return value


def _within(name: str, value: float, low: float, high: float, unit: str) -> float:
    value = _finite(name, value)
    if not low <= value <= high:
        raise CommandError(f"{name}={value:g} is outside {low:g}..{high:g} {unit}".rstrip())
    return value


def velocity(vx: float = 0.0, vy: float = 0.0, vyaw: float = 0.0) -> pb.VelocityCommand:
    """A validated VelocityCommand (vx ±2 m/s, vy ±1 m/s, vyaw ±2 rad/s)."""
    return pb.VelocityCommand(
        vx=_within("vx", vx, -VX_LIMIT, VX_LIMIT, "m/s"),
        vy=_within("vy", vy, -VY_LIMIT, VY_LIMIT, "m/s"),
        vyaw=_within("vyaw", vyaw, -VYAW_LIMIT, VYAW_LIMIT, "rad/s"),
    )


def zero_velocity() -> pb.VelocityCommand:
    """The stop command sent on every way out of a motion command."""
    return pb.VelocityCommand(vx=0.0, vy=0.0, vyaw=0.0)


def mode(name: ModeName) -> pb.ModeCommand:
    """A ModeCommand by name: "STAND" or "DAMP" (never by number; see modes.py)."""
    if name == "STAND":
        return pb.ModeCommand(mode=pb.MODE_STAND)
    if name == "DAMP":
        return pb.ModeCommand(mode=pb.MODE_DAMP)
    raise CommandError(f"mode must be STAND or DAMP, got {name!r}")


def _gains(name: str, values: Sequence[float] | None, high: float) -> list[float]:
    if values is None or len(values) == 0:
        return []
    if len(values) != JOINT_COUNT:
        raise CommandError(f"{name} needs {JOINT_COUNT} values or none, got {len(values)}")
    return [_within(f"{name}[{i}]", v, 0.0, high, "") for i, v in enumerate(values)]


def joint_segment(
    positions: Sequence[float],
    kp: Sequence[float] | None = None,
    kd: Sequence[float] | None = None,
    duration: float = 0.0,
) -> pb.JointSegment:
    """A validated JointSegment: 25 finite positions (rad); kp 0–500, kd 0–5, all or none."""
    if len(positions) != JOINT_COUNT:
        raise CommandError(
            f"a joint segment needs exactly {JOINT_COUNT} positions, got {len(positions)}"
        )
    pos = [_float32(f"positions[{i}]", v) for i, v in enumerate(positions)]
    dur = _finite("duration", duration)
    if dur < 0:
        raise CommandError(f"duration must not be negative, got {dur:g}")
    dur = _float32("duration", dur)
    return pb.JointSegment(
        positions=pos, kp=_gains("kp", kp, KP_MAX), kd=_gains("kd", kd, KD_MAX), duration=dur
    )


def full_trajectory(
    segments: Sequence[pb.JointSegment], upper_only: bool = False
) -> pb.TrajectoryRequest:
    """A TrajectoryRequest carrying the segments in full."""
    if not segments:
        raise CommandError("a trajectory needs at least one segment")
    return pb.TrajectoryRequest(
        full=pb.FullTrajectory(segments=list(segments)), upper_only=upper_only
    )


def stored_trajectory(trajectory_id: str, upper_only: bool = False) -> pb.TrajectoryRequest:
    """A TrajectoryRequest naming a trajectory stored on the robot."""
    if not trajectory_id.strip():
        raise CommandError("a stored trajectory id must not be empty")
    return pb.TrajectoryRequest(id=trajectory_id, upper_only=upper_only)


def check_command(body: CommandBody) -> None:
    """Re-check a command body however it was built; CommandError names the first problem.

    The builders above validate as they build, but a body can also be made
    directly from the generated classes. Everything sent goes through here.
    """
    if isinstance(body, pb.VelocityCommand):
        velocity(body.vx, body.vy, body.vyaw)
    elif isinstance(body, pb.ModeCommand):
        if body.mode not in (pb.MODE_STAND, pb.MODE_DAMP):
            raise CommandError(f"mode must be MODE_STAND or MODE_DAMP, got {body.mode}")
    elif isinstance(body, pb.TrajectoryRequest):
        source = body.WhichOneof("source")
        if source == "id":
            stored_trajectory(body.id)
        elif source == "full":
            if not body.full.segments:
                raise CommandError("a trajectory needs at least one segment")
            for i, seg in enumerate(body.full.segments):
                try:
                    joint_segment(seg.positions, seg.kp, seg.kd, seg.duration)
                except CommandError as error:
                    raise CommandError(f"segment {i}: {error}") from None
        else:
            raise CommandError("a trajectory needs a stored id or a full trajectory")
    else:
        raise CommandError(f"not a command body: {type(body).__name__}")


def now_us() -> int:
    """Wall-clock time in microseconds since the epoch."""
    return time.time_ns() // 1000


SEQUENCE_TICK_US = 10_000
"""One step of the clock that seeds command sequence numbers: 10 ms (uint32 wraps in ~497 days)."""
_UINT32 = 0xFFFFFFFF


def clock_sequence(clock_us: int) -> int:
    """The sequence number the wall clock gives at `clock_us`: 10 ms units, as a uint32, never 0."""
    return ((clock_us // SEQUENCE_TICK_US) & _UINT32) or 1


def serial_ahead(a: int, b: int) -> bool:
    """True when uint32 `a` is after `b` in serial-number order (RFC 1982), across a wrap."""
    return 0 < ((a - b) & _UINT32) < 0x80000000


class SequenceCounter:
    """Command sequence numbers for one session: one above the last, never 0.

    By default numbering starts at `first_sequence`; with `clock_seeded` it
    follows the cross-process rule instead: each number is the last one plus
    one, but never below `clock_sequence(now)`, and never 0. A process started
    later therefore never sends a lower number than one started earlier, as
    long as no process sends more than 100 commands per second for long (each
    would run ahead of the clock) and the wall clock does not step back. How
    the robot scopes and orders sequence numbers is not published (facts §3),
    so this is the safe reading: a later `asimov stop` is always newer. Both
    protocols (CloudCommand, RobotCommand) number their commands this way.
    """

    def __init__(self, first_sequence: int = 1, *, clock_seeded: bool = False) -> None:
        self._clock_seeded = clock_seeded
        # Clock-seeded: the first number takes the clock (read when it is used).
        self._next: int | None = None if clock_seeded else (first_sequence & _UINT32) or 1

    def peek(self, clock_us: int) -> int:
        """The number a command built at `clock_us` would carry."""
        last = self._next
        if not self._clock_seeded:
            assert last is not None
            return last
        clock = clock_sequence(clock_us)
        if last is None or serial_ahead(clock, last):
            return clock
        return last

    def take(self, sequence: int) -> None:
        """`sequence` (from `peek`) was used: the next is one above it, skipping 0 on wrap."""
        self._next = ((sequence + 1) & _UINT32) or 1


class CommandEncoder:
    """Wraps command bodies in CloudCommand envelopes for one session.

    Every envelope carries `timestamp_us` and the next number of a
    `SequenceCounter` (see there for `first_sequence` and `clock_seeded`).
    """

    def __init__(
        self,
        clock_us: Callable[[], int] = now_us,
        first_sequence: int = 1,
        *,
        clock_seeded: bool = False,
    ) -> None:
        self._clock_us = clock_us
        self._sequence = SequenceCounter(first_sequence, clock_seeded=clock_seeded)

    @property
    def next_sequence(self) -> int:
        """The sequence number the next envelope would carry if it were built now."""
        return self._sequence.peek(self._clock_us())

    def envelope(self, body: CommandBody) -> pb.CloudCommand:
        """The next CloudCommand for `body`; raises CommandError if it is too large."""
        timestamp_us = self._clock_us()
        sequence = self._sequence.peek(timestamp_us)
        cmd = pb.CloudCommand(timestamp_us=timestamp_us, sequence=sequence)
        if isinstance(body, pb.VelocityCommand):
            cmd.velocity.CopyFrom(body)
        elif isinstance(body, pb.TrajectoryRequest):
            cmd.trajectory.CopyFrom(body)
        elif isinstance(body, pb.ModeCommand):
            cmd.mode.CopyFrom(body)
        else:
            raise CommandError(f"not a command body: {type(body).__name__}")
        size = cmd.ByteSize()
        if size > MAX_COMMAND_BYTES:
            raise CommandError(
                f"command is {size} bytes, over the {MAX_COMMAND_BYTES}-byte packet limit"
            )
        self._sequence.take(sequence)
        return cmd


@dataclass
class DecodeStats:
    """What a decoder could not read: counted, never raised."""

    ok: int = 0
    empty: int = 0
    malformed: int = 0
    last_error: str = ""

    @property
    def bad(self) -> int:
        """Payloads that were dropped (empty or malformed)."""
        return self.empty + self.malformed

    def reject(self, reason: str) -> None:
        """Count a payload already counted `ok` as malformed: it parsed, but cannot be used."""
        self.ok -= 1
        self.malformed += 1
        self.last_error = reason


def parse_into(message: Message, payload: bytes, stats: DecodeStats) -> bool:
    """Parse `payload` into `message`; False (and a count in `stats`) when it cannot be read."""
    if not payload:
        stats.empty += 1
        stats.last_error = f"empty {type(message).__name__} payload"
        return False
    try:
        message.ParseFromString(payload)
    except (DecodeError, ValueError, RuntimeError) as exc:
        stats.malformed += 1
        stats.last_error = f"malformed {type(message).__name__} ({len(payload)} bytes): {exc}"
        return False
    stats.ok += 1
    return True


def decode_telemetry(payload: bytes, stats: DecodeStats) -> pb.EdgeTelemetry | None:
    """Parse one telemetry frame; None (and a count in `stats`) when it cannot be read."""
    message = pb.EdgeTelemetry()
    return message if parse_into(message, payload, stats) else None


def decode_event(payload: bytes, stats: DecodeStats) -> pb.EdgeEvent | None:
    """Parse one system event; None (and a count in `stats`) when it cannot be read."""
    message = pb.EdgeEvent()
    return message if parse_into(message, payload, stats) else None


def decode_command(payload: bytes) -> pb.CloudCommand | None:
    """Parse one CloudCommand (the robot's side); None when it cannot be read."""
    message = pb.CloudCommand()
    return message if parse_into(message, payload, DecodeStats()) else None
