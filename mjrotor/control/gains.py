"""Controller gains derived from the airframe, not tuned per airframe.

The cascade (position -> velocity -> attitude -> body rate -> rotor speeds) is one chain of
integrators behind the motor lag. Linearised about hover, a horizontal axis is

    tau s^5 x + s^4 x = g * alpha_cmd        (x'' = g theta, theta'' = alpha, motor lag tau)

and a cascade of proportional loops with gains K_rate, K_att, K_vel, K_pos (innermost first)
gives the characteristic polynomial

    tau s^5 + s^4 + K_rate s^3 + K_rate K_att s^2 + K_rate K_att K_vel s + K_rate K_att K_vel K_pos.

The s^4 coefficient is fixed at 1/tau: the poles sum to -1/tau. Placing n poles at -lambda and
the last at -(1/tau - n lambda) gives every gain in closed form (:func:`cascade_gains`); with
all five at -lambda, lambda = 1/(5 tau) and K_rate = 2 lambda, K_att = lambda, K_vel = lambda/2,
K_pos = lambda/5. Vertical and yaw are the same with two integrators (Fz and yaw torque act
directly): poles (s + lambda)^2 (s + 1/tau - 2 lambda).

tau is the *design lag*: the motor time constant tau_m of the airframe, made faster by
overdriving the measured rotor speeds (the controller reads the actual, lagged Omega from the
state, as ESC RPM telemetry gives it, and commands Omega_act + k (Omega_des - Omega_act), so
each rotor follows Omega_des with a virtual time constant tau_v = tau_m / k), plus half a
control period for the zero-order hold. The overdrive is capped (``max_overdrive``) and tau_v
never goes below ``min_lag_periods`` control periods, which keeps the loop well inside the
sampling rate. Mass and inertia scale accelerations into force and torque (F = m a,
T = I alpha + omega x I omega); control authority sets the limits: the tilt that keeps a thrust
reserve, the horizontal acceleration g tan(tilt), the angular accelerations each axis can
reach at hover (the square-root laws of :func:`sqrt_law` decelerate within them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import ROW_NAMES, cas_matrix, hover_allocation, independent_rows
from ..util.constants import GRAVITY
from ..util.errors import ControlError, InputError

THRUST_RESERVE = 0.75  # fraction of max thrust the position loop may ask for; the rest is for attitude


def cascade_gains(tau: float, n: int, lam: float) -> tuple[float, ...]:
    """P gains (innermost first) of an n-loop cascade behind a first-order lag tau.

    Places n poles at -lam and the remaining one at -(1/tau - n lam) (the pole sum is fixed by
    the lag). Requires lam <= 1/((n + 1) tau) so that the extra pole is the fastest.
    """
    if tau <= 0 or lam <= 0:
        raise InputError(f"cascade gains need tau > 0 and lambda > 0, got tau={tau}, lambda={lam}")
    p = 1.0 / tau - n * lam
    if p < lam * (1.0 - 1e-9):
        raise InputError(f"lambda {lam:.4g} rad/s is too fast for lag {tau:.4g} s: at most {1.0 / ((n + 1) * tau):.4g}")
    poly = np.poly1d([1.0])
    for root in [lam] * n + [p]:
        poly = poly * np.poly1d([1.0, root])
    c = poly.coeffs[::-1]  # c[k]: coefficient of s^k; c[n + 1] = 1, c[n] = 1/tau
    gains = [tau * c[n - 1]]
    for j in range(2, n + 1):
        gains.append(c[n - j] / c[n - j + 1])
    return tuple(float(g) for g in gains)


@dataclass(frozen=True)
class Gains:
    """Everything the cascade needs, derived by :func:`derive_gains` (SI units)."""

    control_period: float  # s
    motor_lag: float  # s, tau_m (largest over the rotors)
    virtual_lag: float  # s, tau_v: the lag the rotors follow under overdrive
    design_lag: float  # s, tau_v + T/2
    bandwidth: float  # rad/s, lambda
    overdrive: np.ndarray  # (N,) k_i = (1 - exp(-T/tau_v)) / (1 - exp(-T/tau_i)), spinning up
    pos_xy: float  # 1/s
    vel_xy: float  # 1/s
    pos_z: float  # 1/s
    vel_z: float  # 1/s
    att: np.ndarray  # (3,) rad/s per rad (roll, pitch, yaw)
    rate: np.ndarray  # (3,) 1/s
    tilt_max: float  # rad
    acc_xy_max: float  # m/s^2
    acc_up_max: float  # m/s^2
    acc_down_max: float  # m/s^2
    vel_xy_max: float  # m/s
    vel_z_max: float  # m/s
    ang_acc_max: np.ndarray  # (3,) rad/s^2 reachable at hover about each body axis
    rate_max: np.ndarray  # (3,) rad/s
    thrust_to_weight: float
    overdrive_down: np.ndarray  # (N,) the same with the spin-down time constants
    lag_on_omega: bool  # the motor lags w (compensate in w), not w^2 (the paper's motor)

    def describe(self) -> str:
        return (
            f"design lag {1e3 * self.design_lag:.1f} ms (motor {1e3 * self.motor_lag:.1f} ms, overdrive "
            f"{float(np.max(self.overdrive)):.2f}x), bandwidth {self.bandwidth:.1f} rad/s; gains pos "
            f"{self.pos_xy:.2f}/{self.pos_z:.2f}, vel {self.vel_xy:.2f}/{self.vel_z:.2f}, att "
            f"{np.round(self.att, 2).tolist()}, rate {np.round(self.rate, 2).tolist()}; tilt max "
            f"{math.degrees(self.tilt_max):.1f} deg, T/W {self.thrust_to_weight:.2f}"
        )


def hover_torque_margin(airframe: Airframe, gamma: np.ndarray | None = None) -> np.ndarray:
    """Largest |torque| about each body axis reachable from hover with every rotor in [0, w_max^2]
    (the other controls held): the symmetric margin along each torque column of Gamma^+."""
    g = cas_matrix(airframe) if gamma is None else gamma
    rows = independent_rows(g)
    pinv = np.linalg.pinv(g[list(rows)])
    hover = hover_allocation(airframe, g).omega2
    top = airframe.omega_max**2
    out = np.zeros(3)
    for axis in range(3):
        if 3 + axis not in rows:
            continue
        d = pinv[:, rows.index(3 + axis)]
        limits = [h / abs(x) for h, x in zip(hover, d, strict=True) if abs(x) > 1e-300]
        limits += [(t - h) / abs(x) for h, x, t in zip(hover, d, top, strict=True) if abs(x) > 1e-300]
        out[axis] = max(min(limits), 0.0) if limits else 0.0
    return out


def derive_gains(
    airframe: Airframe,
    control_period: float = 0.002,
    *,
    max_overdrive: float = 2.5,
    min_lag_periods: float = 4.0,
    tilt_cap_deg: float = 35.0,
    vel_xy_max: float = 3.0,
    vel_z_max: float = 2.0,
    rate_cap: tuple[float, float, float] = (6.0, 6.0, 3.0),
) -> Gains:
    """Gains and limits of the cascade for ``airframe`` at ``control_period`` (module docstring)."""
    T = float(control_period)
    if not (math.isfinite(T) and T > 0):
        raise InputError(f"control period must be a positive number of seconds, got {control_period!r}")
    if max_overdrive < 1.0:
        raise InputError(f"max_overdrive must be >= 1, got {max_overdrive}")
    gamma = cas_matrix(airframe)
    rows = independent_rows(gamma)
    missing = [ROW_NAMES[r] for r in (2, 3, 4, 5) if r not in rows]
    if missing:
        raise ControlError(
            f"{airframe.name}: its CAS matrix cannot set {', '.join(missing)} independently; "
            "a position controller needs Fz, Tphi, Ttheta and Tpsi"
        )
    max_thrust = float(np.clip(gamma[2], 0.0, None) @ airframe.omega_max**2)
    ratio = max_thrust / airframe.weight
    if ratio <= 1.0 / THRUST_RESERVE:
        raise ControlError(
            f"{airframe.name}: max thrust {max_thrust:.3f} N is {ratio:.2f} x its weight; closed-loop flight needs "
            f"more than {1.0 / THRUST_RESERVE:.2f} x (a thrust reserve for attitude control)"
        )
    # the motors' time constants: spin-up and spin-down for the motor on w, one for the paper's on w^2
    lag_on_omega = airframe.motor_model == "omega"
    if lag_on_omega:
        up = np.array([r.propulsion.tau_up for r in airframe.rotors])
        down = np.array([r.propulsion.tau_down for r in airframe.rotors])
    else:
        up = down = airframe.time_constants
    tau_m = float(max(np.max(up), np.max(down)))
    tau_v = max(tau_m / max_overdrive, min_lag_periods * T)
    beta_v = -math.expm1(-T / tau_v)

    def overdrive_for(taus: np.ndarray) -> np.ndarray:
        beta = np.where(taus > 0, -np.expm1(-T / np.where(taus > 0, taus, 1.0)), 1.0)
        return beta_v / beta

    overdrive = overdrive_for(up)
    design_lag = tau_v + 0.5 * T
    lam = 1.0 / (5.0 * design_lag)
    k_rate, k_att, k_vel, k_pos = cascade_gains(design_lag, 4, lam)
    k_vz, k_z = cascade_gains(design_lag, 2, lam)
    tilt = min(math.radians(tilt_cap_deg), math.acos(1.0 / (THRUST_RESERVE * ratio)))
    margin = hover_torque_margin(airframe, gamma)
    inertia = np.diag(airframe.inertia)
    return Gains(
        control_period=T,
        motor_lag=tau_m,
        virtual_lag=tau_v,
        design_lag=design_lag,
        bandwidth=lam,
        overdrive=overdrive,
        pos_xy=k_pos,
        vel_xy=k_vel,
        pos_z=k_z,
        vel_z=k_vz,
        att=np.array([k_att, k_att, k_z]),
        rate=np.array([k_rate, k_rate, k_vz]),
        tilt_max=tilt,
        acc_xy_max=GRAVITY * math.tan(tilt),
        acc_up_max=min(THRUST_RESERVE * ratio - 1.0, 0.5) * GRAVITY,
        acc_down_max=0.5 * GRAVITY,
        vel_xy_max=vel_xy_max,
        vel_z_max=vel_z_max,
        ang_acc_max=margin / inertia,
        rate_max=np.array(rate_cap, dtype=float),
        thrust_to_weight=ratio,
        overdrive_down=overdrive_for(down),
        lag_on_omega=lag_on_omega,
    )
