"""What `asimov status` measures while it samples: rate, arming, loss and the edge's clock.

`StatusWindow.add(frame)` for each frame received; `report(...)` at any time
for a `StatusReport`: the problems and verdict of asimov_cli.model.readiness
on the latest frame, and the numbers beside them. Times are the monotonic
clock (`TelemetryFrame.received_mono`, and the caller's `now`), so a replay
is judged as it plays.

- `state_rate_hz`: frames per second over the last `rate_window_s` (`rate_hz`);
- arming: asimov_cli.model.arming.ArmingWatch over every frame;
- `frames_lost`: gaps in the robot's sequence that no late frame filled
  (asimov_cli.model.sequence), since the window started;
- `clock_offset_ms`: the edge's wall clock minus this machine's when a frame
  arrived (one-way link latency included; positive: the edge is ahead), the
  median of the latest frames. Only the cloud protocol's EdgeTelemetry
  carries a wall clock (`timestamp_us`): an SDK robot's clock counts from its
  firmware's boot, so there it is None.
"""

from __future__ import annotations

import statistics
from collections import deque
from dataclasses import dataclass

from asimov_cli.model.arming import ArmingWatch
from asimov_cli.model.readiness import (
    Problem,
    Verdict,
    alert_names,
    assess,
    battery_percent,
    fault_names,
    hottest_joint,
    is_faulted,
    not_connected,
    verdict_of,
)
from asimov_cli.model.sequence import SequenceTracker
from asimov_cli.model.state import STALE_AFTER_S, TelemetryFrame
from asimov_cli.model.temperature import TempThresholds

RATE_WINDOW_S = 1.0
OFFSET_SAMPLES = 64


@dataclass(frozen=True)
class StatusReport:
    """One answer of `asimov status`: the verdict, the problems and the numbers (`as_json`)."""

    verdict: Verdict
    problems: tuple[Problem, ...]
    numbers: dict[str, object]

    @property
    def ready(self) -> bool:
        """True when no problem blocks (there is live state to act on)."""
        return not any(p.blocking for p in self.problems)

    def as_json(self) -> dict[str, object]:
        """The vendor's `menlo status --json` keys after robot/mode/host, then asimov's own."""
        return {
            "verdict": str(self.verdict),
            "ready": self.ready,
            "problems": [p.as_dict() for p in self.problems],
            **self.numbers,
        }


class StatusWindow:
    """Frames seen while sampling, and what they add up to (see the module docstring)."""

    def __init__(self, rate_window_s: float = RATE_WINDOW_S) -> None:
        self.rate_window_s = rate_window_s
        self.arming = ArmingWatch()
        self.sequence = SequenceTracker()
        self.frames = 0
        self._times: deque[float] = deque()
        self._offsets_us: deque[int] = deque(maxlen=OFFSET_SAMPLES)

    def add(self, frame: TelemetryFrame) -> None:
        """Count one received frame."""
        self.frames += 1
        self.arming.observe_frame(frame)
        self.sequence.add(frame.sequence, frame.message.fw_timestamp_us)
        self._times.append(frame.received_mono)
        edge_us = frame.message.timestamp_us
        if frame.state is None and edge_us > 0:
            self._offsets_us.append(edge_us - frame.received_us)

    def rate_hz(self, now: float) -> float:
        """Frames per second over the last `rate_window_s`.

        While frames keep coming, the rate between the window's first and last
        frame; once the latest is stale, the window's frames over the time
        since its first, so a robot that went silent falls toward 0.
        """
        times = self._times
        while times and now - times[0] > self.rate_window_s:
            times.popleft()
        if len(times) < 2:
            return 0.0
        fresh = now - times[-1] <= STALE_AFTER_S and times[-1] > times[0]
        return (len(times) - 1) / ((times[-1] if fresh else now) - times[0])

    def clock_offset_ms(self) -> float | None:
        """The edge's wall clock minus ours on arrival, median, ms; None when unknown."""
        if not self._offsets_us:
            return None
        return round(statistics.median(self._offsets_us) / 1000, 1)

    def report(
        self,
        latest: TelemetryFrame | None,
        *,
        now: float,
        thresholds: TempThresholds,
        link_error: str | None = None,
        allow_version_skew: bool = False,
        protocol: str | None = None,
    ) -> StatusReport:
        """The verdict on `latest` at `now`; `link_error`: why there is no session to judge."""
        age = None if latest is None else max(0.0, now - latest.received_mono)
        armed = self.arming.armed if latest is not None else None
        if link_error is not None:
            problems = [not_connected(link_error)]
            frame = None
        else:
            problems = assess(
                latest,
                age_s=age,
                armed=armed,
                thresholds=thresholds,
                allow_version_skew=allow_version_skew,
            )
            frame = latest
        hottest = hottest_joint(frame) if frame is not None else None
        numbers: dict[str, object] = {
            "robot_mode": str(frame.mode) if frame is not None else None,
            "armed": armed if frame is not None else None,
            "battery_percent": battery_percent(frame) if frame is not None else None,
            "faults": fault_names(frame) if frame is not None and is_faulted(frame) else [],
            "alerts": alert_names(frame) if frame is not None else [],
            "error_flags": frame.message.error_flags if frame is not None else None,
            "max_joint_temp_c": hottest[1] if hottest is not None else None,
            "state_rate_hz": round(self.rate_hz(now), 1),
            "state_age_s": round(age, 3) if frame is not None and age is not None else None,
            "fresh": frame is not None and not any(p.code == "stale_state" for p in problems),
            "protocol": protocol,
            "frames": self.frames,
            "frames_lost": self.sequence.lost,
            "clock_offset_ms": self.clock_offset_ms(),
        }
        return StatusReport(verdict_of(problems), tuple(problems), numbers)
