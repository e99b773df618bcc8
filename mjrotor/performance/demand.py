"""What a closed-loop flight asks of an airframe: rotor speeds, saturation, energy and power.

The controller inverts each airframe's own model (its gains come from its mass, inertia and
Gamma_B), so on one mission every airframe that never saturates tracks alike; these figures are
what tells them apart:

* ``peak_rotor_speed_fraction``: the largest w_i / w_max,i of the flight;
* ``time_saturated_s``: the time during which some rotor was commanded to its limit (w_max, or
  0 while another rotor spins: the allocator clipped it);
* ``energy_j``, ``mean_electrical_power_w``, ``peak_electrical_power_w``: the electrical power
  sum d_i w_i^3 / (eta_motor eta_ESC) + P_avionics (:mod:`mjrotor.propulsion.powertrain`) and its
  integral over the flight; without a ``power`` section the shaft power sum d_i w_i^3 instead
  (``shaft_energy_j``, ``mean_shaft_power_w``, ``peak_shaft_power_w``).

They are computed from the kept samples: every step up to 100,000 steps; over a longer, thinned
flight (``record_every`` > 1) from every k-th step, unlike the tracking metrics, which are exact
over every step (:mod:`mjrotor.scenarios.everystep`). :data:`FROM_KEPT_SAMPLES` names them.
"""

from __future__ import annotations

import numpy as np

from ..model.airframe import Airframe
from ..propulsion.powertrain import shaft_power
from ..types.trajectory import Trajectory

FROM_KEPT_SAMPLES = ("peak_rotor_speed_fraction", "time_saturated_s", "energy_j", "mean_electrical_power_w",
                     "peak_electrical_power_w", "shaft_energy_j", "mean_shaft_power_w", "peak_shaft_power_w")
AT_LIMIT = 1e-6  # a command within this fraction of w_max of a bound is at that bound


def saturated_samples(airframe: Airframe, omega_cmd: np.ndarray) -> np.ndarray:
    """(T,) bool: some rotor commanded to w_max, or to 0 while another rotor is commanded to spin."""
    w_max = airframe.omega_max[None, :]
    cmd = np.asarray(omega_cmd, dtype=float)
    top = np.any(cmd >= w_max * (1.0 - AT_LIMIT), axis=1)
    off = cmd <= w_max * AT_LIMIT  # at 0 (or switched off: MOTOR_OFF is negative)
    bottom = np.any(off, axis=1) & ~np.all(off, axis=1)
    return top | bottom


def electrical_power_series(airframe: Airframe, omega: np.ndarray) -> np.ndarray | None:
    """(T,) electrical power (W) for rotor speeds (T, N): sum d_i w_i^3 / (eta_motor eta_ESC) +
    P_avionics; None when the airframe has no power train."""
    if airframe.power is None:
        return None
    shaft = shaft_power(airframe.d[None, :], np.asarray(omega)).sum(axis=1)
    return np.asarray(airframe.power.electrical_power(shaft), dtype=float)


def _integral(time: np.ndarray, values: np.ndarray) -> float:
    """Trapezoidal integral of a sampled series."""
    if len(time) < 2:
        return 0.0
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(time)))


def rotor_metrics(airframe: Airframe, traj: Trajectory) -> dict[str, float]:
    """The module's figures for one flight of ``airframe`` (see the module docstring)."""
    time = traj.time
    omega = np.abs(traj.omega)
    peak = float(np.max(omega / airframe.omega_max[None, :])) if omega.size else 0.0
    sat = saturated_samples(airframe, traj.omega_cmd)
    held = np.diff(time, append=time[-1]) if len(time) else np.zeros(0)  # each sample holds until the next
    out = {"peak_rotor_speed_fraction": peak, "time_saturated_s": float(np.sum(held[sat]))}
    power = electrical_power_series(airframe, omega)
    if power is not None:
        out.update(energy_j=_integral(time, power), mean_electrical_power_w=_mean(time, power),
                   peak_electrical_power_w=float(power.max()))
    else:
        shaft = shaft_power(airframe.d[None, :], omega).sum(axis=1)
        out.update(shaft_energy_j=_integral(time, shaft), mean_shaft_power_w=_mean(time, shaft),
                   peak_shaft_power_w=float(shaft.max()))
    return out


def _mean(time: np.ndarray, values: np.ndarray) -> float:
    span = float(time[-1] - time[0]) if len(time) > 1 else 0.0
    return _integral(time, values) / span if span > 0 else float(values[0])
