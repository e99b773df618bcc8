"""The stages of an identification (:mod:`.identify`): the data on uniform grids, the accelerometer's
calibration along z, and the force, torque and motor fits.

Every stretch of the log between gaps is resampled onto a uniform grid and low-passed,
regressors and measurements alike (:mod:`.grid`); the regressors are the model's own terms
(:mod:`.regressors`); the fits are least squares with blocked-jackknife standard errors
(:mod:`.lsq`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import cas_columns
from ..physics import newton_euler as ne
from ..types.telemetry import FlightLog
from ..util.constants import GRAVITY
from ..util.errors import InputError
from ..util.rotations import quat_to_matrix
from . import grid
from .lsq import BLOCKS, Fit, fit, select
from .predict import derivative, inputs_of, probe_row, wrenches
from .regressors import BIAS_TERMS, TERMS, inertia_regressors, rigid_torque
from .resample import interpolate, interpolate_quaternions

ALIKE = 0.95  # two estimates correlated beyond this act alike in the log


# ---------------------------------------------------------------------------------------------
# the data on uniform grids


@dataclass
class Gridded:
    """The training data on uniform grids, low-passed, stretch after stretch (n samples)."""

    accel: np.ndarray  # (n, 3) filtered specific force
    W: np.ndarray  # (K, n, 6) filtered wrenches of the parameter rows
    psi: np.ndarray | None  # (3, n, 3) filtered inertia regressors
    off: np.ndarray | None  # (n, 3) filtered rigid-body torque of the base's products of inertia
    block: np.ndarray  # (n,) jackknife block of each sample


def grid_log(log: FlightLog, step: float) -> list[FlightLog]:
    """The log's stretches between gaps, each resampled onto a uniform grid of ``step``."""
    out = []
    for sl in grid.segments(log.time):
        part = log.rows(sl)
        t = grid.uniform_grid(part.time, step)
        if len(t) < 3:
            continue
        values: dict[str, Any] = {}
        for name in part.present():
            arr = getattr(part, name)
            values[name] = (interpolate_quaternions(part.time, arr, t) if name == "quaternion"
                            else interpolate(part.time, arr, t))
        out.append(replace(part, time=t, events=[], **values))
    return out


def gridded(parts: list[FlightLog], base: Airframe, actuation: str, rows: np.ndarray, delay: float,
            h: np.ndarray | None, torque: bool) -> Gridded:
    accel, W, psi, off, blocks = [], [], [], [], []
    I = np.asarray(base.inertia, dtype=float)
    I_off = I - np.diag(np.diag(I))
    for part in parts:
        n = part.n_samples
        if h is not None and n < len(h) + 3:
            continue
        inputs = inputs_of(part, base, actuation, delay)
        assert part.accel is not None
        accel.append(grid.lowpass(part.accel, h))
        W.append(np.moveaxis(grid.lowpass(np.moveaxis(wrenches(rows, inputs), 0, 1), h), 1, 0))
        if torque:
            omega_dot = derivative(part.time, inputs.omega_body)
            raw = inertia_regressors(inputs.omega_body, omega_dot)
            psi.append(np.moveaxis(grid.lowpass(np.moveaxis(raw, 0, 1), h), 1, 0))
            off.append(grid.lowpass(rigid_torque(I_off, inputs.omega_body, omega_dot), h))
        blocks.append(part.time[grid.trimmed(n, h)])
    if not accel:
        raise InputError("the log's stretches between gaps are all shorter than the fit's low-pass filter; "
                         "give a higher --cutoff or a longer log")
    times = np.concatenate(blocks)
    order = np.argsort(np.argsort(times))
    block = np.minimum(order * BLOCKS // len(times), BLOCKS - 1)
    return Gridded(np.concatenate(accel), np.concatenate(W, axis=1),
                   np.concatenate(psi, axis=1) if torque else None,
                   np.concatenate(off) if torque else None, block)


def _stack(W: np.ndarray, cols: slice) -> np.ndarray:
    """(K, n, 6) -> (3 n, K): the axes of ``cols`` of every sample as rows."""
    part = W[:, :, cols]  # (K, n, 3)
    return part.transpose(1, 2, 0).reshape(-1, W.shape[0])


# ---------------------------------------------------------------------------------------------
# the stages

CALIBRATION_CUTOFF_HZ = 1.0  # the z calibration compares the IMU with the motion capture below this


def kinematic_specific_force(part: FlightLog) -> np.ndarray:
    """(T, 3) the specific force the logged motion had, R^T (d v / d t + g e3), body frame."""
    assert part.quaternion is not None and part.velocity is not None
    a = derivative(part.time, part.velocity)
    a[:, 2] += GRAVITY
    return np.einsum("tji,tj->ti", quat_to_matrix(part.quaternion), a)


def calibrate_z(train: FlightLog) -> Fit | None:
    """The accelerometer's scale and offset along body z against the specific force of the
    logged motion (``f_imu,z = scale f_kin,z + offset``), both low-passed at
    CALIBRATION_CUTOFF_HZ (the velocity's derivative is noisy, the attitude may lag): along z a
    bias of the accelerometer would otherwise pass for thrust. None for a log too short to tell."""
    rows_k, rows_i, blocks = [], [], []
    for part in grid_log(train, grid.median_step(train.time)):
        h = grid.taps(CALIBRATION_CUTOFF_HZ, grid.median_step(part.time))
        if h is not None and part.n_samples < len(h) + 3:
            continue
        assert part.accel is not None
        rows_k.append(grid.lowpass(kinematic_specific_force(part)[:, 2], h))
        rows_i.append(grid.lowpass(part.accel[:, 2], h))
        blocks.append(part.time[grid.trimmed(part.n_samples, h)])
    if not rows_k or sum(len(r) for r in rows_k) < 20:
        return None
    fk, fi = np.concatenate(rows_k), np.concatenate(rows_i)
    if np.std(fk) < 0.05:  # no vertical acceleration to tell a scale by
        return None
    times = np.concatenate(blocks)
    block = np.minimum(np.argsort(np.argsort(times)) * BLOCKS // len(times), BLOCKS - 1)
    return fit(np.column_stack([fk, np.ones_like(fk)]), fi, ["imu_scale_z", "imu_offset_z"], block)


def z_corrected(part: FlightLog, calibration: Fit | None) -> FlightLog:
    if calibration is None or part.accel is None:
        return part
    accel = part.accel.copy()
    accel[:, 2] = (accel[:, 2] - calibration.get("imu_offset_z")) / calibration.get("imu_scale_z")
    return replace(part, accel=accel)


def force_fit(data: Gridded, base: Airframe, names: list[str], select_terms: bool) -> Fit:
    """The force terms ``names`` and the accelerometer's bias (:data:`.regressors.BIAS_TERMS`) fitted
    to the specific force times the mass; a bias the log cannot tell from a force term (their
    estimates correlated beyond ALIKE) is dropped and the fit repeated without it."""
    n = data.accel.shape[0]
    bias = np.zeros((3 * n, len(BIAS_TERMS)))
    for j in range(len(BIAS_TERMS)):
        bias[j::3, j] = base.mass
    X = np.concatenate([_stack(data.W[: len(names)], slice(0, 3)), bias], axis=1)
    all_names = [*names, *(t.name for t in BIAS_TERMS)]
    y = (base.mass * data.accel).reshape(-1)
    blocks = np.repeat(data.block, 3)
    required = {k for k in all_names if TERMS[k].required}
    if not select_terms:
        return fit(X, y, all_names, blocks, jackknife=False)
    keep = list(range(len(all_names)))
    dropped: dict[str, tuple[float, float, str]] = {}
    while True:
        result = select(X[:, keep], y, [all_names[i] for i in keep], required, blocks)
        alike = _bias_alike(result)
        if alike is None:
            result.dropped.update(dropped)
            return result
        name, other, rho = alike
        j = result.names.index(name)
        dropped[name] = (float(result.value[j]), float(result.se[j]), f"not told apart from {TERMS[other].label} "
                         f"(correlation {rho:.2f}): assumed 0")
        keep.remove(all_names.index(name))


def _bias_alike(result: Fit) -> tuple[str, str, float] | None:
    """The bias most correlated beyond ALIKE with a force term, with that term and the correlation."""
    worst = None
    for i, name in enumerate(result.names):
        if not name.startswith("imu_bias_"):
            continue
        for j, other in enumerate(result.names):
            if other.startswith("imu_bias_"):
                continue
            rho = result.correlation[i, j]
            if np.isfinite(rho) and abs(rho) > ALIKE and (worst is None or abs(rho) > abs(worst[2])):
                worst = (name, other, float(rho))
    return worst


def search_delay(parts: list[FlightLog], base: Airframe, actuation: str, rows: np.ndarray, names: list[str],
                  h: np.ndarray | None, step: float, span: float,
                  progress: Callable[[int, int], None] | None) -> tuple[float, float]:
    """The delay (s) of least force residual: whole log steps over +-span, then quarter steps."""
    n = max(1, int(round(span / step)))
    coarse = [k * step for k in range(-n, n + 1)]
    fine_offsets = [-0.75, -0.5, -0.25, 0.25, 0.5, 0.75]
    total = len(coarse) + len(fine_offsets)
    scores: dict[float, float] = {}

    def score(d: float) -> float:
        if d not in scores:
            scores[d] = force_fit(gridded(parts, base, actuation, rows, d, h, False), base, names, False).rms
            if progress is not None:
                progress(len(scores), total)
        return scores[d]

    best = min(coarse, key=score)
    best = min([best] + [best + f * step for f in fine_offsets], key=score)
    return best, 0.25 * step


def torque_fit(data: Gridded, base: Airframe, known: np.ndarray, names: list[str]) -> Fit:
    assert data.psi is not None
    Xi = data.psi.transpose(1, 2, 0).reshape(-1, 3)  # (3n, 3)
    Xo = -_stack(data.W, slice(3, 6))  # the optional terms' torques, moved to the left
    assert data.off is not None
    y = (known - data.off).reshape(-1)  # the base's products of inertia stay as they are (known)
    X = np.concatenate([Xi, Xo], axis=1)
    all_names = ["I_xx", "I_yy", "I_zz", *names]
    required = {n for n in all_names if TERMS[n].required}
    return select(X, y, all_names, required, np.repeat(data.block, 3))


def motor_fit(log: FlightLog, base: Airframe) -> tuple[Fit, str] | None:
    """tau_up, tau_down and w_max from tau_s w_dot + w = w_max u (on w^2 for motor_model omega2),
    per rotor and sample with forward differences; None without commands and speeds."""
    if log.rotor_speed is None or log.rotor_command is None:
        return None
    t = log.time
    rows_X, rows_y, blocks = [], [], []
    squared = base.motor_model == "omega2"
    for sl in grid.segments(t):
        tt = t[sl]
        w = log.rotor_speed[sl] ** 2 if squared else log.rotor_speed[sl]
        u = log.rotor_command[sl] ** 2 if squared else log.rotor_command[sl]
        dt = np.diff(tt)[:, None]
        wdot = np.diff(w, axis=0) / dt
        wmid = 0.5 * (w[1:] + w[:-1])
        uk = u[:-1]
        use = (uk > 1e-6) & (uk < 1.0 - 1e-9) & (log.rotor_command[sl][:-1] > 1e-6)
        up = (wdot > 0) & use
        down = (wdot < 0) & use
        X = np.stack([np.where(up, wdot, 0.0), np.where(down, wdot, 0.0), -uk], axis=-1)[use]
        rows_X.append(X)
        rows_y.append(-wmid[use])
        blocks.append(np.broadcast_to(tt[:-1, None], use.shape)[use])
    X = np.concatenate(rows_X)
    y = np.concatenate(rows_y)
    if len(y) < 10 or not np.any(X[:, 0]) or not np.any(X[:, 1]):
        return None
    times = np.concatenate(blocks)
    order = np.argsort(np.argsort(times, kind="stable"), kind="stable")
    block = np.minimum(order * BLOCKS // len(times), BLOCKS - 1)
    names = ["tau_up", "tau_down", "omega2_max" if squared else "omega_max"]
    return fit(X, y, names, block), ("omega2" if squared else "omega")


def known_torque(parts: list[FlightLog], base: Airframe, actuation: str, delay: float, coef: dict[str, float],
                  h: np.ndarray | None) -> np.ndarray:
    """(n, 3) the torque of what is known when the torque terms are fitted: b and the rotor
    aerodynamics of the force fit, the gyroscopic and reaction torques of the base's rotors."""
    row = probe_row(base).copy()
    n = base.n_rotors
    rotors = row[ne.HEADER :].reshape(n, ne.ROTOR)
    gamma = rotors[:, ne.K_GAMMA : ne.K_GAMMA + 6]
    gamma[:] = cas_columns(base.positions, base.axes, base.spins, base.b * coef["b"], np.zeros(n)).T
    for k, key in ((ne.K_KD, "k_d"), (ne.K_KZ, "k_z"), (ne.K_KH, "k_h")):
        rotors[:, k] = coef[key]
    rotors[:, ne.K_KFLAP] = 0.0
    flags = int(row[ne.P_FLAGS]) & ~(ne.F_DRAG | ne.F_AERO)
    if coef["k_d"] or coef["k_z"] or coef["k_h"]:
        flags |= ne.F_AERO
    row[ne.P_FLAGS] = flags
    row[ne.P_DRAG_LINEAR : ne.P_DRAG_QUADRATIC + 3] = 0.0
    out = []
    for part in parts:
        if h is not None and part.n_samples < len(h) + 3:
            continue
        w = wrenches(row, inputs_of(part, base, actuation, delay))[0][:, 3:]
        out.append(grid.lowpass(w, h))
    return np.concatenate(out)
