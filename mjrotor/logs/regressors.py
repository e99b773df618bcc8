"""The terms an identification fits, and their regressors from the analytic model.

Every force and torque term of the model is linear in its coefficient, so the regressor of a
coefficient (what the wrench changes by per unit of it) is the analytic model's wrench
(:func:`mjrotor.physics.newton_euler.wrench`, through :func:`.predict.wrenches`) evaluated with
a parameter row in which that coefficient is 1 and every other term is off. The fit therefore
uses the model's own terms, each written once (eqs. 9-16 and the rotor aerodynamics), never a
copy of them.

Force terms (the specific force times the mass): ``b`` (a scale of the base's thrust
coefficients), ``k_d``, ``k_z``, ``k_h`` (rotor drag, induced inflow, translational lift, the same
for every rotor), ``c_lin_x/y/z`` (linear body drag) and ``c_quad_x/y/z`` (quadratic body drag).
Torque terms: ``I_xx``, ``I_yy``, ``I_zz`` (the inertia's diagonal, eq. 8), ``d`` (a scale of the
base's drag-torque coefficients, or d itself where the base has none), ``k_flap`` (flapping
moment) and ``c_ang_x/y/z`` (angular body drag).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import cas_columns
from ..physics import newton_euler as ne
from .predict import probe_row


@dataclass(frozen=True)
class Term:
    name: str
    label: str
    unit: str
    stage: str  # "force" | "torque"
    needs: str  # the excitation a log needs to tell it
    required: bool = False  # kept whatever its estimate (the model cannot do without it)


FORCE_TERMS = (
    Term("b", "thrust coefficient b", "N s^2", "force", "thrust that changes (climbs, descents, accelerations)", True),
    Term("k_d", "rotor drag k_d", "N/(m/s)/(rad/s)", "force",
         "horizontal airspeed at several thrust levels (to tell it from linear body drag)"),
    Term("k_z", "induced inflow k_z", "N/(m/s)/(rad/s)", "force",
         "vertical speed (climbs and descents) at several thrust levels"),
    Term("k_h", "translational lift k_h", "N/(m/s)^2", "force", "horizontal speed over a range of speeds"),
    *(Term(f"c_lin_{a}", f"linear body drag along {a}", "N s/m", "force",
           f"speed along body {a} over a range of speeds (to tell linear from quadratic drag)") for a in "xyz"),
    *(Term(f"c_quad_{a}", f"quadratic body drag c_D{a}", "N s^2/m^2", "force",
           f"speed along body {a} over a range of speeds (to tell quadratic from linear drag)") for a in "xyz"),
)  # fmt: skip
TORQUE_TERMS = (
    *(Term(f"I_{a}{a}", f"inertia I_{a}{a}", "kg m^2", "torque",
           f"angular accelerations about body {a} (steps or doublets of {r})", True)
      for a, r in zip("xyz", ("roll", "pitch", "yaw"), strict=True)),
    Term("d", "drag-torque coefficient d", "N m s^2", "torque", "yaw accelerations (yaw steps)", True),
    Term("k_flap", "flapping moment k_flap", "N m/(m/s)/(rad/s)", "torque", "horizontal speed with per-rotor data"),
    *(Term(f"c_ang_{a}", f"angular body drag about {a}", "N m s/rad", "torque",
           f"body rates about {a} held for a while (sustained turns)") for a in "xyz"),
)  # fmt: skip
# nuisance terms of the force fit: the accelerometer's bias along body x and y (a constant in the
# specific force; not part of the airframe), dropped where the log cannot tell it from a term above.
# Along z the accelerometer is calibrated against the motion capture instead (scale and offset:
# :func:`mjrotor.logs.identify.calibrate_z`), since there its bias would stand in for the thrust.
BIAS_TERMS = tuple(Term(f"imu_bias_{a}", f"accelerometer bias along {a}", "m/s^2", "imu",
                        f"an airspeed that changes along body {a}", True) for a in "xy")
CALIBRATION_TERMS = (
    Term("imu_scale_z", "accelerometer scale along z (against the motion capture)", "1", "imu",
         "vertical accelerations (climbs, descents, turns)", True),
    Term("imu_offset_z", "accelerometer offset along z (against the motion capture)", "m/s^2", "imu",
         "vertical accelerations (climbs, descents, turns)", True),
)
TERMS = {t.name: t for t in (*FORCE_TERMS, *TORQUE_TERMS, *BIAS_TERMS, *CALIBRATION_TERMS)}
AXES = {"x": 0, "y": 1, "z": 2}


def d_is_scaled(base: Airframe) -> bool:
    """``d`` is fitted as a scale of the base's d_i where the base has them, else as d itself."""
    return bool(np.all(base.d > 0))


def _bare(base: Airframe) -> np.ndarray:
    """The probe row of ``base`` with every force and torque term off (and no Gamma_B)."""
    row = probe_row(base).copy()
    row[ne.P_FLAGS] = 0
    row[ne.P_DRAG_LINEAR : ne.P_DRAG_QUADRATIC + 3] = 0.0
    n = base.n_rotors
    rotors = row[ne.HEADER :].reshape(n, ne.ROTOR)
    rotors[:, ne.K_GAMMA : ne.K_GAMMA + 6] = 0.0
    for k in (ne.K_KD, ne.K_KZ, ne.K_KH, ne.K_KFLAP, ne.K_J):
        rotors[:, k] = 0.0
    return row


def unit_row(base: Airframe, name: str) -> np.ndarray:
    """The parameter row whose wrench is the regressor of term ``name`` (not the inertia's)."""
    row = _bare(base)
    n = base.n_rotors
    rotors = row[ne.HEADER :].reshape(n, ne.ROTOR)
    zeros = np.zeros(n)
    if name == "b":
        gamma = cas_columns(base.positions, base.axes, base.spins, base.b, zeros)
        rotors[:, ne.K_GAMMA : ne.K_GAMMA + 6] = gamma.T
    elif name == "d":
        d = base.d if d_is_scaled(base) else np.ones(n)
        rotors[:, ne.K_GAMMA : ne.K_GAMMA + 6] = cas_columns(base.positions, base.axes, base.spins, zeros, d).T
    elif name in ("k_d", "k_z", "k_h", "k_flap"):
        key = {"k_d": ne.K_KD, "k_z": ne.K_KZ, "k_h": ne.K_KH, "k_flap": ne.K_KFLAP}[name]
        rotors[:, key] = 1.0
        row[ne.P_FLAGS] = ne.F_AERO
    elif name.startswith(("c_lin_", "c_quad_", "c_ang_")):
        kind, axis = name.rsplit("_", 1)
        start = {"c_lin": ne.P_DRAG_LINEAR, "c_quad": ne.P_DRAG_QUADRATIC, "c_ang": ne.P_DRAG_ANGULAR}[kind]
        row[start + AXES[axis]] = 1.0
        row[ne.P_FLAGS] = ne.F_DRAG
    else:  # pragma: no cover - the inertia has no parameter-row regressor
        raise KeyError(name)
    return row


def rigid_torque(inertia: np.ndarray, omega: np.ndarray, omega_dot: np.ndarray) -> np.ndarray:
    """(T, 3) the torque eq. (8) needs for the logged motion: I omega_dot + omega x I omega."""
    return omega_dot @ inertia.T + np.cross(omega, omega @ inertia.T)


def inertia_regressors(omega: np.ndarray, omega_dot: np.ndarray) -> np.ndarray:
    """(3, T, 3): for I_xx, I_yy, I_zz, the torque eq. (8) takes per unit of each (I = E_kk)."""
    return np.stack([rigid_torque(np.diag(np.eye(3)[k]), omega, omega_dot) for k in range(3)])
