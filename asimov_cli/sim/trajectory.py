"""Trajectory requests on the simulated firmware: schedules of PD targets, and sessions.

A `full` trajectory is a list of instantaneous PD targets, each held for its
`duration` (seconds; a missing, negative or non-finite duration counts as 0)
and then replaced by the next; the last one is held. The robot does not
interpolate, so the joints jump toward each target at the PD tracking rate.

Validation, as the firmware "validates, transforms and gates" (facts §3): a
segment without exactly 25 finite positions rejects the whole request; a
target outside a published joint limit is clamped to it, and the ankle
entries, read as motors A/B (`CLOUD_ANKLE_SPACE`, as telemetry reports
them), are moved to the nearest pair whose pitch and roll are within ±0.35 /
±0.10 rad. `kp` and `kd` are recorded but not simulated.

A `TrajectorySession` is MOVE/TRAJECTORY: it lives while packets keep coming.
Each request replaces the schedule from the moment it arrives. A joint the
request does not drive (the legs, for an `upper_only` one) holds the target it
had; at the start of a session, its measured position. When no request has
arrived for its timeout (`SimConfig.trajectory_timeout_s`, by default
`SESSION_TIMEOUT_S`) of link time the session has timed out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from asimov_cli.model.joints import ANKLE_PAIRS, DEFAULT_LIMITS, JOINT_COUNT, JOINT_NAMES
from asimov_cli.sim.gait import clamp_ankle
from asimov_cli.wire import edge_cloud_pb2 as pb

SESSION_TIMEOUT_S = 0.2
"""Link seconds without a trajectory packet before the firmware auto-DAMPs (the cloud docs, facts
§3; the vendor SDK says 2 s, the UDP lane's `TRAJECTORY_HOLD_S`)."""

FIRST_UPPER_JOINT = 12


@dataclass(frozen=True)
class Schedule:
    """A request's targets: (start in seconds after receipt, 25 positions) per segment."""

    segments: tuple[tuple[float, tuple[float, ...]], ...]
    upper_only: bool
    clamped: bool

    def target_at(self, elapsed_s: float) -> tuple[float, ...]:
        """The positions of the segment in effect `elapsed_s` after the request arrived."""
        active = self.segments[0][1]
        for start, positions in self.segments:
            if start <= elapsed_s:
                active = positions
        return active

    def overlay(self, base: Sequence[float], elapsed_s: float) -> list[float]:
        """`base` with the joints this request drives replaced by its targets now."""
        targets = list(base)
        first = FIRST_UPPER_JOINT if self.upper_only else 0
        targets[first:] = self.target_at(elapsed_s)[first:]
        return targets


def schedule_from(request: pb.TrajectoryRequest) -> Schedule | str:
    """The request's schedule, with targets brought within the limits, or why it is refused."""
    segments = list(request.full.segments) if request.WhichOneof("source") == "full" else []
    if not segments:
        return "ignored: trajectory without segments"
    schedule, start, clamped = [], 0.0, False
    for k, segment in enumerate(segments):
        if len(segment.positions) != JOINT_COUNT:
            return f"rejected: segment {k} has {len(segment.positions)} positions"
        if not all(math.isfinite(p) for p in segment.positions):
            return f"rejected: segment {k} has a non-finite position"
        positions = _within_limits(segment.positions)
        clamped = clamped or any(
            abs(p - q) > 1e-6 for p, q in zip(positions, segment.positions, strict=True)
        )
        schedule.append((start, tuple(positions)))
        duration = segment.duration
        start += duration if math.isfinite(duration) and duration > 0 else 0.0
    return Schedule(tuple(schedule), request.upper_only, clamped)


def _within_limits(values: Sequence[float]) -> list[float]:
    positions = []
    for name, value in zip(JOINT_NAMES, values, strict=True):
        limit = DEFAULT_LIMITS[name]
        positions.append(value if limit is None else max(limit.low, min(limit.high, value)))
    for a, b in ANKLE_PAIRS:
        positions[a], positions[b] = clamp_ankle(positions[a], positions[b])
    return positions


class TrajectorySession:
    """MOVE/TRAJECTORY: the schedule being played and when its last packet arrived.

    `timeout_s`: link seconds without a packet before the session has timed out.
    """

    def __init__(self, measured: Sequence[float], timeout_s: float = SESSION_TIMEOUT_S) -> None:
        self._hold = list(measured)
        self.timeout_s = timeout_s
        self._schedule: Schedule | None = None
        self._started_s = 0.0
        self.last_packet_link_s = -math.inf

    def replace(self, schedule: Schedule, sim_s: float, link_s: float) -> None:
        """Play `schedule` from now on; the packet refreshes the session."""
        self._hold = self.targets(sim_s)
        self._schedule = schedule
        self._started_s = sim_s
        self.last_packet_link_s = link_s

    def targets(self, sim_s: float) -> list[float]:
        """The PD targets of all 25 joints now."""
        if self._schedule is None:
            return list(self._hold)
        return self._schedule.overlay(self._hold, sim_s - self._started_s)

    def time_left(self, link_s: float) -> float:
        """Link seconds until the session times out (0 or less: it has)."""
        return self.last_packet_link_s + self.timeout_s - link_s
