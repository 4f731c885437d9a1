"""The simulated robot's battery: what RobotState reports in `battery` (SDK protocol).

A simple, believable pack, not a cell model: 13 lithium-ion cells in series,
15 Ah. The pack current is the electronics' base load plus a share of the
motor currents, so it rises when the robot walks and falls to the base load in
DAMP. The state of charge falls by the charge drawn (so slowly: an hour of
standing takes about half of it); the voltage is the cells' open-circuit
voltage, linear in the state of charge, less the drop across the pack's
resistance. The hottest cell warms with the current and cools toward ambient.
No protection is simulated: `protection_flags` stays 0.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence

CELLS = 13
CAPACITY_AH = 15.0
RESISTANCE_OHM = 0.08
BASE_LOAD_A = 1.5
MOTOR_SHARE = 0.3
"""Pack amps per amp of motor current (the motors run at a lower voltage than the pack)."""

CELL_EMPTY_V = 3.3
CELL_FULL_V = 4.15
HEAT_C_PER_A = 0.4
"""How far above ambient the hottest cell settles per amp drawn."""

CELL_TAU_S = 600.0


class Battery:
    """The pack's charge, current and temperature, advanced with the motor currents."""

    def __init__(self, rng: random.Random, ambient_c: float) -> None:
        self.ambient_c = ambient_c
        self.soc_percent = rng.uniform(75.0, 95.0)
        self.current_a = BASE_LOAD_A
        self.max_cell_temp_c = ambient_c + rng.uniform(2.0, 4.0)
        self.protection_flags = 0

    @property
    def voltage_v(self) -> float:
        """Pack voltage under the present load."""
        cell = CELL_EMPTY_V + (CELL_FULL_V - CELL_EMPTY_V) * self.soc_percent / 100.0
        return CELLS * cell - RESISTANCE_OHM * self.current_a

    def step(self, dt: float, motor_currents: Sequence[float]) -> None:
        """Advance `dt` sim seconds with the motors drawing `motor_currents` (A)."""
        self.current_a = BASE_LOAD_A + MOTOR_SHARE * sum(abs(a) for a in motor_currents)
        drawn_percent = self.current_a * dt / 3600.0 / CAPACITY_AH * 100.0
        self.soc_percent = max(0.0, self.soc_percent - drawn_percent)
        settle = self.ambient_c + HEAT_C_PER_A * self.current_a
        decay = math.exp(-dt / CELL_TAU_S)
        self.max_cell_temp_c = settle + (self.max_cell_temp_c - settle) * decay
