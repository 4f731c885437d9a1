"""Motor temperatures and the firmware's temperature alerts.

Each motor is a first-order thermal mass: Joule heating (`HEAT_C_PER_A2S` x
current²) against cooling toward ambient with time constant `COOL_TAU_S`. A
knee at 1 m/s settles near 95 °C, so only brisk walking for minutes (or a
`time_scale`) trips the overtemperature alert; at 0.3 m/s it settles near 50 °C.

Two alerts per motor, each with its own hysteresis and independent of the
other (a motor above 80 °C reports both):

- MOTOR_OVERTEMP (critical): set at 80 °C, cleared below 70 °C (the spec).
- MOTOR_TEMP_HIGH (warning): set at 60 °C (the vendor's example guard),
  cleared below 55 °C.

`value` (the temperature that set the alert) and `threshold` (the trip
temperature) are whole °C.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass

from asimov_cli.model.alerts import MOTOR_OVERTEMP, MOTOR_TEMP_HIGH, Severity
from asimov_cli.sim.config import (
    OVERTEMP_CLEAR_C,
    OVERTEMP_TRIP_C,
    TEMP_HIGH_CLEAR_C,
    TEMP_HIGH_TRIP_C,
)
from asimov_cli.wire import edge_cloud_pb2 as pb

HEAT_C_PER_A2S = 0.0075
COOL_TAU_S = 120.0


@dataclass(frozen=True)
class AlertRule:
    """One alert with hysteresis: set at `trip_c`, cleared below `clear_c`."""

    alert_id: int
    severity: Severity
    trip_c: float
    clear_c: float


RULES = (
    AlertRule(MOTOR_OVERTEMP, Severity.CRITICAL, OVERTEMP_TRIP_C, OVERTEMP_CLEAR_C),
    AlertRule(MOTOR_TEMP_HIGH, Severity.WARNING, TEMP_HIGH_TRIP_C, TEMP_HIGH_CLEAR_C),
)


@dataclass
class ActiveAlert:
    """An alert condition that is currently set."""

    rule: AlertRule
    source_id: int
    first_set_us: int
    value_c: float

    def to_wire(self) -> pb.FirmwareAlert:
        """The FirmwareAlert as telemetry carries it."""
        return pb.FirmwareAlert(
            id=self.rule.alert_id,
            severity=int(self.rule.severity),
            value=max(0, round(self.value_c)),
            threshold=round(self.rule.trip_c),
            first_set_us=self.first_set_us,
            source_id=self.source_id,
        )


class Thermal:
    """Temperatures of the 25 motors and the alerts they raise."""

    def __init__(
        self,
        ambient_c: float,
        count: int,
        rng: random.Random,
        hot: tuple[int, float] | None = None,
    ) -> None:
        self.ambient_c = ambient_c
        # Motors differ a little in how well they shed heat and where they start.
        self.heat_factor = [rng.uniform(0.9, 1.1) for _ in range(count)]
        self.temps = [ambient_c + rng.uniform(0.0, 1.5) for _ in range(count)]
        if hot is not None:
            motor, temp_c = hot
            self.temps[motor] = temp_c
        self.active: dict[tuple[int, int], ActiveAlert] = {}

    def check(self, fw_now_us: int) -> list[ActiveAlert]:
        """Evaluate the alerts at the temperatures now; return the ones newly set."""
        return self._update_alerts(fw_now_us)

    def step(self, dt: float, currents: Sequence[float], fw_now_us: int) -> list[ActiveAlert]:
        """Advance `dt` s with these currents; return the alerts that were newly set."""
        decay = math.exp(-dt / COOL_TAU_S)
        for i, amps in enumerate(currents):
            settle = self.ambient_c + HEAT_C_PER_A2S * self.heat_factor[i] * amps**2 * COOL_TAU_S
            self.temps[i] = settle + (self.temps[i] - settle) * decay
        return self._update_alerts(fw_now_us)

    def _update_alerts(self, fw_now_us: int) -> list[ActiveAlert]:
        raised = []
        for motor, temp in enumerate(self.temps):
            for rule in RULES:
                key = (rule.alert_id, motor)
                if key in self.active:
                    if temp < rule.clear_c:
                        del self.active[key]
                elif temp >= rule.trip_c:
                    alert = ActiveAlert(rule, motor, fw_now_us, temp)
                    self.active[key] = alert
                    raised.append(alert)
        return raised

    def has(self, alert_id: int) -> bool:
        """True while any motor has `alert_id` set."""
        return any(key[0] == alert_id for key in self.active)

    def wire_alerts(self) -> list[pb.FirmwareAlert]:
        """Active alerts for telemetry, ordered by alert id then motor."""
        return [self.active[key].to_wire() for key in sorted(self.active)]
