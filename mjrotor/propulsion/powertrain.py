"""Motor, ESC and avionics: from shaft power to electrical power.

    P_el = sum_i P_shaft,i / (eta_motor eta_ESC) + P_avionics,    P_shaft,i = d_i w_i^3

(the static law Q = d w^2 of eq. 14 gives P = Q w). A coaxial lower rotor's
wake penalty is already in its d and b (:mod:`.coax`), so no extra coax factor appears here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GRAM_FORCE = 9.80665e-3  # N


@dataclass(frozen=True)
class PowerTrain:
    motor_efficiency: float  # shaft power / electrical power into the motor, (0, 1]
    esc_efficiency: float  # power into the motor / power into the ESC, (0, 1]
    avionics_power: float = 0.0  # W, flight controller, sensors, radio

    @property
    def efficiency(self) -> float:
        return self.motor_efficiency * self.esc_efficiency

    def electrical_power(self, shaft_power: float | np.ndarray) -> float | np.ndarray:
        """Battery power (W) for a total shaft power (W); broadcasts over arrays."""
        return np.asarray(shaft_power) / self.efficiency + self.avionics_power


def shaft_power(d: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Per-rotor shaft power d w^3 (W) from Q = d w^2 (eq. 14); broadcasts."""
    return np.asarray(d) * np.abs(np.asarray(omega)) ** 3


def grams_per_watt(thrust_n: float | np.ndarray, power_w: float | np.ndarray) -> float | np.ndarray:
    """Efficiency in g/W: thrust in gram-force per watt."""
    return np.asarray(thrust_n) / GRAM_FORCE / np.asarray(power_w)
