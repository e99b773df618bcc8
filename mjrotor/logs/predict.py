"""What a model says of a logged flight, sample by sample: body force and torque, specific force,
angular acceleration.

The forces are the analytic model's own (:func:`mjrotor.physics.newton_euler.wrench`, eqs. 9-11
with the rotor aerodynamics, the gyroscopic torque (10), the motors' reaction and body drag),
evaluated at each logged state with the logged actuation: no force term is written again here.
The logged rotor speeds are the rotor states; their rate of change (for the motors' reaction)
enters through the motor model's rate: with a time constant ``TAU_PROBE`` and the command
(w + TAU_PROBE w_dot)^2 the model's d w/dt is the logged w_dot. A log with only the total thrust
gives each rotor w_i^2 = T / (N b_ref) (the speeds of an even split).

:func:`parameter_rows_for` and :func:`sample_wrenches` are what the identification evaluates its
regressors with (one parameter row per term, :mod:`.regressors`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.airframe import Airframe
from ..physics import newton_euler as ne
from ..physics.analytic import parameter_row
from ..physics.forcemodel import Effects
from ..types.telemetry import FlightLog
from ..util.jit import njit
from ..util.rotations import quat_to_matrix
from .resample import interpolate

TAU_PROBE = 1e-3  # s: the motor time constant through which a logged w_dot reaches the reaction torque
NO_GROUND = Effects(ground_effect=False)


@njit
def sample_wrenches(prms, R, vb, wb, rotor, cmd, out):
    """out[k, t] = the body wrench (fx fy fz tx ty tz) of parameter row k at sample t: ``prms``
    (K, P LANES) each row as a block of the analytic model (:func:`mjrotor.physics.newton_euler.to_blocks`
    of one row: every lane that row), the samples flown ``LANES`` at a time across the lanes; R (T, 3, 3)
    body -> world, vb and wb (T, 3) v^B and omega^B, rotor (T, N) the rotor states, cmd (T, N) the
    commands (rad^2/s^2). No wind, at height 0 (the parameter rows switch ground effect off)."""
    L = ne.LANES
    K = prms.shape[0]
    T = R.shape[0]
    n = rotor.shape[1]
    yr = np.zeros(n * L)
    c = np.zeros(n * L)
    rates = np.zeros(n * L)
    yw = np.zeros(3 * L)
    yz = np.zeros(L)
    dw = np.zeros(3 * L)
    s = np.zeros(ne.SCRATCH * L)
    for k in range(K):
        prm = prms[k]
        for t0 in range(0, T, L):
            m = min(L, T - t0)
            for j in range(m):
                t = t0 + j
                for i in range(n):
                    yr[i * L + j] = rotor[t, i]
                    c[i * L + j] = cmd[t, i]
                for a in range(3):
                    yw[a * L + j] = wb[t, a]
                    s[(ne.S_VB + a) * L + j] = vb[t, a]
                    for b in range(3):
                        s[(ne.S_R + 3 * a + b) * L + j] = R[t, a, b]
            ne.wrench(yr, yw, yz, c, dw, prm, s, rates, m)
            for j in range(m):
                for a in range(3):
                    out[k, t0 + j, a] = s[(ne.S_F + a) * L + j]
                    out[k, t0 + j, 3 + a] = s[(ne.S_T + a) * L + j]


@dataclass
class Inputs:
    """A model's inputs at each sample of a log (T samples, N rotors)."""

    time: np.ndarray  # (T,)
    R: np.ndarray  # (T, 3, 3) body -> world
    velocity: np.ndarray  # (T, 3) world
    v_body: np.ndarray  # (T, 3)
    omega_body: np.ndarray  # (T, 3)
    rotor_omega: np.ndarray  # (T, N) rad/s
    rotor_rate: np.ndarray  # (T, N) rad/s^2 (zero for a thrust-only log)

    @property
    def commands(self) -> np.ndarray:
        """The probe commands that make the model's motor rate the logged one."""
        return np.maximum(self.rotor_omega + TAU_PROBE * self.rotor_rate, 0.0) ** 2


def reference_b(airframe: Airframe) -> float:
    """The thrust coefficient a thrust-only log's thrust was computed with: the identified
    airframe's ``identified.thrust_reference_b``, else the airframe's own (mean) b."""
    ident = airframe.identified
    if ident is not None and ident.thrust_reference_b is not None:
        return float(ident.thrust_reference_b)
    return float(np.mean(airframe.b))


def actuation_delay(airframe: Airframe) -> float:
    """How late (s) the log an airframe was identified from has its actuation against the IMU (0
    for an airframe not identified): a replay of that log reads the actuation that much ahead."""
    ident = airframe.identified
    return float(ident.actuation_delay) if ident is not None else 0.0


def rotor_speeds(log: FlightLog, airframe: Airframe, actuation: str, delay: float = 0.0) -> np.ndarray:
    """(T, N) rotor speeds at the log's samples from its ``actuation``, read ``delay`` s later
    (a signal logged late is read ahead): the logged speeds, the commands through the motor's
    steady state (w = u w_max), or the even split of the thrust over the airframe's rotors."""
    t = log.time + delay if delay else log.time
    n = airframe.n_rotors
    if actuation == "rotor_speed":
        assert log.rotor_speed is not None
        return interpolate(log.time, log.rotor_speed, t) if delay else log.rotor_speed
    if actuation == "rotor_command":
        assert log.rotor_command is not None
        u = interpolate(log.time, log.rotor_command, t) if delay else log.rotor_command
        return u * airframe.omega_max
    assert log.thrust is not None
    thrust = np.interp(t, log.time, log.thrust) if delay else log.thrust
    w = np.sqrt(np.clip(thrust, 0.0, None) / (n * reference_b(airframe)))
    return np.repeat(w[:, None], n, axis=1)


def derivative(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """d x / d t at each sample (second-order differences on uneven steps, one-sided at the ends)."""
    if len(t) < 3:
        return np.zeros_like(x)
    return np.gradient(x, t, axis=0)


def inputs_of(log: FlightLog, airframe: Airframe, actuation: str, delay: float = 0.0) -> Inputs:
    """The model inputs at each sample of ``log`` (it has position, quaternion, velocity)."""
    assert log.quaternion is not None and log.velocity is not None
    R = quat_to_matrix(log.quaternion)
    vb = np.einsum("tji,tj->ti", R, log.velocity)
    wb = log.omega_body if log.omega_body is not None else np.zeros_like(vb)
    w = rotor_speeds(log, airframe, actuation, delay)
    rate = derivative(log.time, w) if actuation != "thrust" else np.zeros_like(w)
    return Inputs(log.time, R, log.velocity, vb, wb, w, rate)


def probe_row(airframe: Airframe, *, aerodynamics: bool = True) -> np.ndarray:
    """The analytic model's parameter row of ``airframe`` set up to take logged rotor speeds as
    its rotor states (:data:`TAU_PROBE`); ``aerodynamics=False``: thrust and drag torque of
    Gamma_B with the rigid body's own terms only (the nominal model)."""
    effects = NO_GROUND if aerodynamics else Effects(rotor_aero=False, ground_effect=False, body_drag=False)
    row = parameter_row(airframe, effects, ground=None)
    n = airframe.n_rotors
    rotors = row[ne.HEADER :].reshape(n, ne.ROTOR)
    reaction = airframe.motor_model == "omega" and bool(np.any(airframe.rotor_inertias))
    flags = int(row[ne.P_FLAGS]) & ~ne.F_REACTION
    if reaction:
        flags |= ne.F_REACTION
    row[ne.P_FLAGS] = flags
    row[ne.P_ROTOR_STATE] = ne.STATE_OMEGA
    rotors[:, ne.K_TAU_UP] = rotors[:, ne.K_TAU_DOWN] = TAU_PROBE
    rotors[:, ne.K_OMEGA_MIN] = 0.0
    rotors[:, ne.K_OMEGA_MAX] = math.inf
    rotors[:, ne.K_SLEW] = 0.0
    return row


def wrenches(rows: np.ndarray, inputs: Inputs) -> np.ndarray:
    """(K, T, 6) body wrenches of parameter rows (K, P) at the samples of ``inputs``."""
    rows = np.ascontiguousarray(np.atleast_2d(rows), dtype=float)
    out = np.zeros((rows.shape[0], len(inputs.time), 6))
    blocks = np.ascontiguousarray(np.concatenate([ne.to_blocks(row[None]) for row in rows]))
    sample_wrenches(blocks, np.ascontiguousarray(inputs.R), np.ascontiguousarray(inputs.v_body),
                    np.ascontiguousarray(inputs.omega_body), np.ascontiguousarray(inputs.rotor_omega),
                    np.ascontiguousarray(inputs.commands), out)
    return out


def angular_acceleration(airframe: Airframe, omega_body: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """eq. (8): omega_dot = I^-1 (T - omega x I omega), (T, 3)."""
    I = np.asarray(airframe.inertia, dtype=float)
    Iw = omega_body @ I.T
    return (torque - np.cross(omega_body, Iw)) @ np.linalg.inv(I).T


@dataclass
class Prediction:
    specific_force: np.ndarray  # (T, 3) m/s^2, body frame
    angular_acceleration: np.ndarray | None  # (T, 3) rad/s^2 (per-rotor actuation only)


def predict(log: FlightLog, airframe: Airframe, actuation: str, *, nominal: bool = False,
            delay: float | None = None) -> Prediction:
    """The model's specific force (and angular acceleration, with per-rotor actuation) at each
    sample of ``log``. ``nominal``: thrust b w^2 and drag torque d w^2 only, the thrust of a
    thrust-only log as logged (no thrust scale, no delay). ``delay``: how late the actuation is
    logged (default: the airframe's identified delay; 0 for the nominal model)."""
    if nominal and actuation == "thrust":
        assert log.thrust is not None
        f = np.zeros((log.n_samples, 3))
        f[:, 2] = log.thrust / airframe.mass
        return Prediction(f, None)
    if delay is None:
        delay = 0.0 if nominal else actuation_delay(airframe)
    inputs = inputs_of(log, airframe, actuation, delay)
    w = wrenches(probe_row(airframe, aerodynamics=not nominal), inputs)[0]
    alpha = None if actuation == "thrust" else angular_acceleration(airframe, inputs.omega_body, w[:, 3:])
    return Prediction(w[:, :3] / airframe.mass, alpha)
