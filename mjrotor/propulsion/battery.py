"""Battery: open-circuit voltage against state of charge, internal resistance (voltage sag), Peukert.

Internal-resistance model: the pack of ``cells`` in series has open-circuit
voltage V_oc(SOC) = cells * OCV_cell(SOC) and resistance R = cells * R_cell; drawing the power P,

    V = V_oc - I R,   P = V I   =>   I = (V_oc - sqrt(V_oc^2 - 4 R P)) / (2 R)

(no solution when P > V_oc^2 / (4 R): the pack cannot deliver that power). Charge is drawn at the
Peukert-corrected rate I_eff = I (I / I_ref)^(k - 1) (k = 1: none), SOC = 1 - q / C. A flight ends
when the usable fraction of the capacity is spent, when the loaded voltage falls below the cut-off,
or when the sag lowers the reachable rotor speed w_max(V) = w_max V / V_nominal below what the
vehicle needs (``min_voltage``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SECONDS_PER_HOUR = 3600.0

# Typical LiPo resting (open-circuit) cell voltage against state of charge, as widely published
# by RC-hobby sources (not a measurement of a specific pack): (SOC, V per cell).
LIPO_OCV: tuple[tuple[float, float], ...] = (
    (0.00, 3.27),
    (0.05, 3.61),
    (0.10, 3.69),
    (0.15, 3.71),
    (0.20, 3.73),
    (0.25, 3.75),
    (0.30, 3.77),
    (0.35, 3.79),
    (0.40, 3.80),
    (0.45, 3.82),
    (0.50, 3.84),
    (0.55, 3.85),
    (0.60, 3.87),
    (0.65, 3.91),
    (0.70, 3.95),
    (0.75, 3.98),
    (0.80, 4.02),
    (0.85, 4.08),
    (0.90, 4.11),
    (0.95, 4.15),
    (1.00, 4.20),
)


@dataclass(frozen=True)
class Battery:
    cells: int  # in series
    capacity: float  # C = A s (1 mAh = 3.6 C)
    # defaults and ranges of the fields below: mjrotor.model.schema.BatterySection
    usable_fraction: float  # of the capacity, before the flight ends
    cell_resistance: float  # ohm per cell (internal)
    cutoff_cell_voltage: float  # V per cell under load
    nominal_cell_voltage: float  # V per cell; the airframe's omega_max is at this voltage
    peukert_exponent: float  # k >= 1
    peukert_reference_current: float | None = None  # A; None: the 1-hour rate capacity / 3600 s
    ocv_soc: tuple[float, ...] = tuple(p[0] for p in LIPO_OCV)
    ocv_cell: tuple[float, ...] = tuple(p[1] for p in LIPO_OCV)

    @property
    def resistance(self) -> float:
        """Pack internal resistance (ohm)."""
        return self.cells * self.cell_resistance

    @property
    def nominal_voltage(self) -> float:
        return self.cells * self.nominal_cell_voltage

    @property
    def cutoff_voltage(self) -> float:
        return self.cells * self.cutoff_cell_voltage

    @property
    def capacity_mah(self) -> float:
        return self.capacity / 3.6

    @property
    def reference_current(self) -> float:
        if self.peukert_reference_current is not None:
            return self.peukert_reference_current
        return self.capacity / SECONDS_PER_HOUR

    def open_circuit_voltage(self, soc: float | np.ndarray) -> float | np.ndarray:
        """Pack V_oc (V) at a state of charge in [0, 1] (piecewise-linear table); broadcasts."""
        return self.cells * np.interp(soc, self.ocv_soc, self.ocv_cell)

    def current(self, power: float | np.ndarray, soc: float | np.ndarray) -> np.ndarray:
        """Pack current (A) for a power draw (W); NaN where the pack cannot deliver it."""
        v_oc = self.open_circuit_voltage(soc)
        p = np.asarray(power, dtype=float)
        r = self.resistance
        if r == 0.0:
            return p / v_oc
        disc = v_oc**2 - 4.0 * r * p
        root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))  # NaN in, NaN out: no invalid-value warning
        # (v - root) / 2r written as 2p / (v + root): no cancellation at small r p
        return 2.0 * p / (v_oc + root)

    def terminal_voltage(self, power: float | np.ndarray, soc: float | np.ndarray) -> np.ndarray:
        """Loaded pack voltage V = V_oc - I R (V); NaN where the power cannot be delivered."""
        return self.open_circuit_voltage(soc) - self.current(power, soc) * self.resistance

    def drain_current(self, current: float | np.ndarray) -> np.ndarray:
        """Rate at which charge is used, Peukert-corrected: I (I / I_ref)^(k - 1)."""
        i = np.asarray(current, dtype=float)
        if self.peukert_exponent == 1.0:
            return i
        return i * (np.abs(i) / self.reference_current) ** (self.peukert_exponent - 1.0)

    def speed_scale(self, voltage: float | np.ndarray) -> np.ndarray:
        """w_max(V) / w_max: reachable rotor speed scales with the loaded voltage (kV law)."""
        return np.asarray(voltage, dtype=float) / self.nominal_voltage


@dataclass(frozen=True)
class Discharge:
    """A constant-power discharge from full to the end of the flight."""

    time: float  # s
    reason: str  # what ended it (END_* below)
    soc_end: float
    current_start: float  # A
    current_end: float
    voltage_start: float  # V, loaded
    voltage_end: float
    charge_used: float  # C (Peukert-corrected)


END_USABLE = "usable capacity spent"
END_CUTOFF = "cut-off voltage"
END_THRUST = "voltage sag: w_max too low to hover"
END_POWER = "pack cannot deliver the power"


def _failure(battery: Battery, power: float, soc: float, min_voltage: float) -> str | None:
    v = float(battery.terminal_voltage(power, soc))
    if not np.isfinite(v):
        return END_POWER
    if v < battery.cutoff_voltage:
        return END_CUTOFF
    if v < min_voltage:
        return END_THRUST
    return None


def constant_power_discharge(
    battery: Battery, power: float, *, min_voltage: float = 0.0, n_points: int = 4001
) -> Discharge:
    """Time (s) the pack sustains ``power`` (W) from full charge, and what ends it.

    t = integral from SOC_end to 1 of C / I_eff(SOC) dSOC (trapezoidal rule on ``n_points``).
    SOC_end is the highest state of charge among: 1 - usable_fraction; the SOC where the loaded
    voltage reaches the cut-off or ``min_voltage`` (e.g. the voltage below which w_max(V) cannot
    hold hover), or where the power can no longer be delivered (found by bisection; the loaded
    voltage rises monotonically with SOC).
    """
    soc_min = 1.0 - battery.usable_fraction
    v_full = float(battery.terminal_voltage(power, 1.0))
    i_full = float(battery.current(power, 1.0))
    first = _failure(battery, power, 1.0, min_voltage)
    if first is not None:
        return Discharge(0.0, first, 1.0, i_full, i_full, v_full, v_full, 0.0)
    reason = END_USABLE
    soc_end = soc_min
    if _failure(battery, power, soc_min, min_voltage) is not None:
        lo, hi = soc_min, 1.0  # fails at lo, holds at hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if _failure(battery, power, mid, min_voltage) is None:
                hi = mid
            else:
                lo = mid
        soc_end = hi
        reason = _failure(battery, power, lo, min_voltage) or END_CUTOFF
    soc = np.linspace(soc_end, 1.0, n_points)
    rate = battery.drain_current(battery.current(power, soc))
    dt_dsoc = battery.capacity / rate
    time = float(np.sum(0.5 * (dt_dsoc[1:] + dt_dsoc[:-1]) * np.diff(soc)))
    return Discharge(
        time=time,
        reason=reason,
        soc_end=soc_end,
        current_start=i_full,
        current_end=float(battery.current(power, soc_end)),
        voltage_start=v_full,
        voltage_end=float(battery.terminal_voltage(power, soc_end)),
        charge_used=(1.0 - soc_end) * battery.capacity,
    )
