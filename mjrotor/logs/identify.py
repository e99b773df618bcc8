"""Identify a vehicle from a flight log (``mjrotor identify LOG --airframe BASE -o FITTED.yaml``).

What a log can tell, by linear least squares (:mod:`.lsq`) on the model's own terms
(:mod:`.regressors`), each value with a standard error and a note where the log cannot tell it:

1. forces (the IMU's specific force times the mass; the log must hold attitude, velocity, IMU and
   an actuation): the thrust coefficient b (a scale of the base's), rotor drag k_d, induced inflow
   k_z, translational lift k_h, linear and quadratic body drag; and how late the actuation is
   logged against the IMU (a search over delays, the one of least residual);
2. torques (per-rotor speeds and body rates): the inertia's diagonal (eq. 8), the drag-torque
   coefficient d, the flapping moment, angular body drag, with b and the rotor aerodynamics of
   step 1 and the base's rotor inertia (gyroscopic and reaction torques) known;
3. motors (per-rotor commands and speeds): the spin-up and spin-down time constants and w_max,
   from tau w_dot + w = w_max u (the motor model on w; on w^2 for ``motor_model: omega2``).

The fit runs on a training part of the log (``split``, the first fraction of its time; or all of
it when a validation log is given) and the residuals are reported on both parts. Robust to what
real logs have: every stretch between gaps is put on a uniform grid (jittered timestamps) and
low-passed at ``cutoff`` Hz, regressors and measurements alike (vibration; the fit stays exact,
:mod:`.grid`); the actuation's delay is searched; standard errors are a blocked jackknife.
The mass is the base's (a specific force tells b / m, not m).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..model.airframe import Airframe, parse_airframe_text
from ..types.telemetry import FlightLog
from ..util.constants import GRAVITY
from ..util.errors import AirframeError, InputError
from ..util.rotations import quat_to_matrix
from . import grid
from .checks import require
from .lsq import Fit, fit, select
from .predict import Inputs, derivative, probe_row, rotor_speeds, wrenches
from .regressors import (
    BIAS_TERMS,
    CALIBRATION_TERMS,
    FORCE_TERMS,
    TERMS,
    TORQUE_TERMS,
    Term,
    d_is_scaled,
    inertia_regressors,
    rigid_torque,
    unit_row,
)
from .replay import aerodynamics_off, choose_actuation, residual_figures
from .resample import interpolate, interpolate_quaternions

DEFAULT_SPLIT = 0.7
DEFAULT_CUTOFF_HZ = 5.0
DELAY_STEPS = 5  # the delay search spans +-5 log steps (refined to a quarter step)
POOR = 0.3  # a value whose standard error exceeds this fraction of it is poorly determined
ALIKE = 0.95  # two estimates correlated beyond this act alike in the log
MIN_TRAIN_S = 2.0
MIN_ROTOR_RATE_HZ = 50.0  # rotor speeds logged slower than this cannot tell torques or motor time constants


@dataclass
class IdentifyOptions:
    split: float = DEFAULT_SPLIT  # fraction of the log's time to fit on (the first part)
    validate: FlightLog | None = None  # a validation log (then the whole log is fitted)
    cutoff: float = DEFAULT_CUTOFF_HZ  # Hz, the fit's low-pass
    max_delay: float | None = None  # s, the delay search's span (default: DELAY_STEPS log steps)
    actuation: str | None = None


@dataclass
class Value:
    name: str
    label: str
    unit: str
    value: float
    se: float  # standard error (nan where not fitted)
    status: str  # fitted | dropped | base (kept from the base: the log cannot tell it)
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"value": self.value, "standard_error": None if math.isnan(self.se) else self.se, "unit": self.unit,
                "status": self.status, "note": self.note}


@dataclass
class Identification:
    log: FlightLog
    base: Airframe
    fitted: Airframe
    yaml_text: str
    actuation: str
    values: list[Value]
    delay: float  # s, how late the actuation is logged
    delay_step: float  # s, the search's resolution
    residuals: dict[str, dict[str, Any]]  # part -> {"fitted": figures, "nominal": figures}
    split: dict[str, Any]
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "log": self.log.source, "base": self.base.name, "fitted": self.fitted.name, "actuation": self.actuation,
            "split": self.split, "delay_s": self.delay, "delay_resolution_s": self.delay_step,
            "values": {v.name: v.as_dict() for v in self.values}, "residuals": self.residuals,
            "notes": list(self.notes), "wall_time_s": self.seconds,
        }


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


def _grid_log(log: FlightLog, step: float) -> list[FlightLog]:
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


def _inputs(part: FlightLog, base: Airframe, actuation: str, delay: float) -> Inputs:
    assert part.quaternion is not None and part.velocity is not None
    R = quat_to_matrix(part.quaternion)
    vb = np.einsum("tji,tj->ti", R, part.velocity)
    wb = part.omega_body if part.omega_body is not None else np.zeros_like(vb)
    w = rotor_speeds(part, base, actuation, delay)
    rate = derivative(part.time, w) if actuation != "thrust" else np.zeros_like(w)
    return Inputs(part.time, R, part.velocity, vb, wb, w, rate)


def gridded(parts: list[FlightLog], base: Airframe, actuation: str, rows: np.ndarray, delay: float,
            h: np.ndarray | None, torque: bool) -> Gridded:
    accel, W, psi, off, blocks = [], [], [], [], []
    I = np.asarray(base.inertia, dtype=float)
    I_off = I - np.diag(np.diag(I))
    for part in parts:
        n = part.n_samples
        if h is not None and n < len(h) + 3:
            continue
        inputs = _inputs(part, base, actuation, delay)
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
    from .lsq import BLOCKS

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
    for part in _grid_log(train, grid.median_step(train.time)):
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
    from .lsq import BLOCKS

    times = np.concatenate(blocks)
    block = np.minimum(np.argsort(np.argsort(times)) * BLOCKS // len(times), BLOCKS - 1)
    return fit(np.column_stack([fk, np.ones_like(fk)]), fi, ["imu_scale_z", "imu_offset_z"], block)


def _z_corrected(part: FlightLog, calibration: Fit | None) -> FlightLog:
    if calibration is None or part.accel is None:
        return part
    accel = part.accel.copy()
    accel[:, 2] = (accel[:, 2] - calibration.get("imu_offset_z")) / calibration.get("imu_scale_z")
    return replace(part, accel=accel)


def _calibration_values(calibration: Fit | None) -> list[Value]:
    out = []
    for t in CALIBRATION_TERMS:
        if calibration is None:
            out.append(Value(t.name, t.label, t.unit, 1.0 if t.name == "imu_scale_z" else 0.0, math.nan, "base",
                             f"not calibrated: the log has too little vertical acceleration (needs {t.needs})"))
        else:
            out.append(Value(t.name, t.label, t.unit, calibration.get(t.name), calibration.se_of(t.name), "fitted",
                             "the IMU's, not the airframe's: the fit's specific force along z is the IMU's corrected "
                             "by it"))
    return out


def _force_fit(data: Gridded, base: Airframe, names: list[str], select_terms: bool) -> Fit:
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


def _search_delay(parts: list[FlightLog], base: Airframe, actuation: str, rows: np.ndarray, names: list[str],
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
            scores[d] = _force_fit(gridded(parts, base, actuation, rows, d, h, False), base, names, False).rms
            if progress is not None:
                progress(len(scores), total)
        return scores[d]

    best = min(coarse, key=score)
    best = min([best] + [best + f * step for f in fine_offsets], key=score)
    return best, 0.25 * step


def _torque_fit(data: Gridded, base: Airframe, known: np.ndarray, names: list[str]) -> Fit:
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
    from .lsq import BLOCKS

    order = np.argsort(np.argsort(times, kind="stable"), kind="stable")
    block = np.minimum(order * BLOCKS // len(times), BLOCKS - 1)
    names = ["tau_up", "tau_down", "omega2_max" if squared else "omega_max"]
    return fit(X, y, names, block), ("omega2" if squared else "omega")


# ---------------------------------------------------------------------------------------------
# the whole identification


def _split(log: FlightLog, options: IdentifyOptions) -> tuple[FlightLog, FlightLog, dict[str, Any]]:
    if options.validate is not None:
        return log, options.validate, {"training": f"all of {log.source}", "validation": options.validate.source,
                                       "training_s": [float(log.time[0]), float(log.time[-1])]}
    f = options.split
    if not (0.0 < f < 1.0):
        raise InputError(f"--split {f!r}: expected a fraction between 0 and 1 (the first part of the log to fit on)")
    t_split = float(log.time[0] + f * log.duration)
    train, val = log.between(None, t_split), log.between(t_split, None)
    if train.duration < MIN_TRAIN_S or val.n_samples < 2:
        raise InputError(f"{log.source}: {log.duration:.3g} s is too short to fit on {f:g} of it and validate on the "
                         f"rest (the fit needs {MIN_TRAIN_S:g} s at least)")
    return train, val, {"training_s": [float(log.time[0]), t_split], "validation_s": [t_split, float(log.time[-1])],
                        "fraction": f}


def identify(log: FlightLog, base: Airframe, options: IdentifyOptions | None = None, *, name: str | None = None,
             base_ref: str | None = None, log_name: str | None = None,
             progress: Callable[[int, int], None] | None = None) -> Identification:
    """Fit ``base`` to ``log`` (see the module's docstring); ``name`` names the fitted airframe,
    ``base_ref`` is how its ``identified.base`` refers to the base, ``log_name`` to the log."""
    options = options or IdentifyOptions()
    start = time.perf_counter()
    actuation = choose_actuation(log, options.actuation)
    need = {"accel": "the specific force the forces are fitted to", "quaternion": "the attitude",
            "velocity": "the airspeed of the drag terms"}
    require(log, need, "identify")
    if log.per_rotor and log.n_rotors != base.n_rotors:
        raise InputError(f"{log.source}: the log has {log.n_rotors} rotors (omega_i / u_i columns), the base "
                         f"{base.name} {base.n_rotors}")
    if not (math.isfinite(options.cutoff) and options.cutoff > 0):
        raise InputError(f"--cutoff {options.cutoff!r}: expected a positive frequency in Hz")
    train, val, split = _split(log, options)
    step = grid.median_step(train.time)
    h = grid.taps(options.cutoff, step)
    calibration = calibrate_z(train)
    parts = [_z_corrected(p, calibration) for p in _grid_log(train, step)]
    per_rotor = actuation != "thrust"
    speeds_fast = log.rotor_speed is not None and log.rate_of("rotor_speed") >= MIN_ROTOR_RATE_HZ
    torque = per_rotor and speeds_fast and log.omega_body is not None
    force_names = [t.name for t in FORCE_TERMS]
    torque_names = [t.name for t in TORQUE_TERMS if not t.name.startswith("I_")]
    rows = np.array([unit_row(base, n) for n in force_names + (torque_names if torque else [])])
    span = options.max_delay if options.max_delay is not None else DELAY_STEPS * step
    delay, delay_step = _search_delay(parts, base, actuation, rows[: len(force_names)], force_names, h, step, span,
                                      progress)
    data = gridded(parts, base, actuation, rows, delay, h, torque)
    ffit = _force_fit(data, base, force_names, True)
    values: list[Value] = []
    notes: list[str] = []
    coef: dict[str, float] = {}
    for t in FORCE_TERMS:
        _collect(values, coef, t, ffit, base)
    imu_bias = [_bias_value(t, ffit) for t in BIAS_TERMS]
    tfit = None
    if torque:
        known = _known_torque(parts, base, actuation, delay, coef, h)
        tfit = _torque_fit(replace(data, W=data.W[len(force_names):]), base, known, torque_names)
        for t in TORQUE_TERMS:
            _collect(values, coef, t, tfit, base)
        _keep_a_rigid_body(values, base, notes)
    else:
        if not per_rotor:
            why = ("a thrust-only log holds no torques: the inertia, d, the flapping moment and angular drag need "
                   "per-rotor speeds (omega_i columns, e.g. the ESCs' rpm) and body rates")
        elif log.rotor_speed is not None and not speeds_fast:
            why = (f"the rotor speeds are logged at {log.rate_of('rotor_speed'):.3g} Hz; the torques need them at "
                   f"{MIN_ROTOR_RATE_HZ:g} Hz or more")
        else:
            why = "the torques need the rotor speeds (omega_i columns) and the body rates (wx, wy, wz)"
        for t in TORQUE_TERMS:
            values.append(Value(t.name, t.label, t.unit, _base_value(base, t.name), math.nan, "base",
                                f"not identifiable: {why}; kept from the base"))
        notes.append(f"not identifiable from this log: the inertia, d, k_flap, angular drag ({why})")
    mfit = motor_fit(train, base) if speeds_fast else None
    _motor_values(values, coef, mfit, base, log)
    if mfit is None:
        notes.append("the motor time constants and omega_max need per-rotor commands and measured speeds (u_i and "
                     "omega_i columns) with command steps; kept from the base")
    notes.append(f"the mass is the base's ({base.mass:g} kg): a specific force tells b / m, not m")
    if actuation == "thrust":
        notes.append(f"a thrust-only log's thrust is taken as computed with the base's b ({np.mean(base.b):.6g} "
                     f"N s^2): the b fitted is that times the scale the logged thrust needs ({coef['b']:.4g})")
    if any(base.rotor_inertias):
        notes.append("the rotor inertia (gyroscopic and reaction torques) is the base's")
    values.extend(imu_bias)
    values.extend(_calibration_values(calibration))
    notes.extend(_fit_notes(ffit, tfit, values))
    ident: dict[str, Any] = {"log": log_name or Path(log.source).name, "base": base_ref or base.name}
    if actuation == "thrust":
        ident["thrust_reference_b"] = float(np.mean(base.b))
    if delay:
        ident["actuation_delay"] = _round(delay)
    text_values = {v.name: v for v in values}
    fitted, text = _fitted_airframe(base, text_values, coef, ident, name, log, split, delay, actuation)
    residuals = {}
    nominal = aerodynamics_off(base)
    from .predict import predict

    for part_name, part in (("training", train), ("validation", val)):
        alpha = derivative(part.time, part.omega_body) if (per_rotor and part.omega_body is not None) else None
        residuals[part_name] = {
            "fitted": residual_figures(part, predict(part, fitted, actuation), alpha),
            "nominal": residual_figures(part, predict(part, nominal, actuation, nominal=True), alpha),
        }
    text = _with_residuals(text, residuals, split)
    return Identification(log, base, fitted, text, actuation, values, delay, delay_step, residuals, split, notes,
                          time.perf_counter() - start)


def _round(x: float) -> float:
    return float(f"{x:.9g}")


def _keep_a_rigid_body(values: list[Value], base: Airframe, notes: list[str]) -> None:
    """Put the base's inertia back (and say why) when the fitted diagonal is no rigid body's:
    a value <= 0, or one moment larger than the other two together."""
    inertia = [v for v in values if v.name.startswith("I_")]
    I = np.array([v.value for v in inertia])
    if np.all(I > 0) and all(I[k] <= I[(k + 1) % 3] + I[(k + 2) % 3] for k in range(3)):
        return
    fitted = ", ".join(f"{v.value:.3g}" for v in inertia)
    for v in inertia:
        v.value, v.se, v.status = _base_value(base, v.name), math.nan, "base"
        v.note = f"not identifiable: the fit gave [{fitted}] kg m^2, no rigid body's inertia; kept from the base"
    notes.append(f"the inertia's fit [{fitted}] kg m^2 is no rigid body's: the log's torques cannot tell it "
                 f"(it needs {TERMS['I_xx'].needs}); kept from the base")


def _bias_value(term: Term, result: Fit) -> Value:
    if term.name in result.names:
        return Value(term.name, term.label, term.unit, result.get(term.name), result.se_of(term.name), "fitted",
                     "the IMU's, not the airframe's: left out of the fitted airframe")
    est, se, why = result.dropped.get(term.name, (math.nan, math.nan, ""))
    return Value(term.name, term.label, term.unit, 0.0, math.nan, "dropped", f"{why} (estimate {est:.3g} +- {se:.3g})")


def _base_value(base: Airframe, name: str) -> float:
    p = base.rotors[0].propulsion
    if name == "b":
        return float(np.mean(base.b))
    if name == "d":
        return float(np.mean(base.d))
    if name in ("k_d", "k_z", "k_h", "k_flap"):
        return float(getattr(p, name))
    if name.startswith("I_"):
        k = "xyz".index(name[2])
        return float(base.inertia[k, k])
    kind, axis = name.rsplit("_", 1)
    k = "xyz".index(axis)
    arr = {"c_lin": base.drag.linear, "c_quad": base.drag.quadratic, "c_ang": base.drag.angular}[kind]
    return float(arr[k])


def _collect(values: list[Value], coef: dict[str, float], term: Term, result: Fit, base: Airframe) -> None:
    name = term.name
    scale = 1.0
    if name == "b":
        scale = float(np.mean(base.b))
    elif name == "d" and d_is_scaled(base):
        scale = float(np.mean(base.d))
    if name in result.names:
        v, se = result.get(name) * scale, result.se_of(name) * scale
        coef[name] = result.get(name)
        note = ""
        if v != 0 and se > POOR * abs(v):
            note = f"poorly determined (+-{100 * se / abs(v):.0f} %): needs {term.needs}"
        values.append(Value(name, term.label, term.unit, v, se, "fitted", note))
    else:
        est, se, why = result.dropped.get(name, (math.nan, math.nan, "not fitted"))
        coef[name] = 0.0
        note = (f"set to 0: {why} in this log (estimate {est * scale:.3g} +- {se * scale:.3g}); telling it needs "
                f"{term.needs}")
        values.append(Value(name, term.label, term.unit, 0.0, math.nan, "dropped", note))


def _known_torque(parts: list[FlightLog], base: Airframe, actuation: str, delay: float, coef: dict[str, float],
                  h: np.ndarray | None) -> np.ndarray:
    """(n, 3) the torque of what is known when the torque terms are fitted: b and the rotor
    aerodynamics of the force fit, the gyroscopic and reaction torques of the base's rotors."""
    row = probe_row(base).copy()
    from ..physics import newton_euler as ne

    n = base.n_rotors
    rotors = row[ne.HEADER :].reshape(n, ne.ROTOR)
    gamma = rotors[:, ne.K_GAMMA : ne.K_GAMMA + 6]
    from ..model.cas import cas_columns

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
        w = wrenches(row, _inputs(part, base, actuation, delay))[0][:, 3:]
        out.append(grid.lowpass(w, h))
    return np.concatenate(out)


def _motor_values(values: list[Value], coef: dict[str, float], mfit: tuple[Fit, str] | None, base: Airframe,
                  log: FlightLog) -> None:
    p = base.rotors[0].propulsion
    labels = [("tau_up", "motor spin-up time constant", "s", p.tau_up),
              ("tau_down", "motor spin-down time constant", "s", p.tau_down),
              ("omega_max", "largest rotor speed omega_max (u = 1)", "rad/s", float(np.mean(base.omega_max)))]
    if mfit is None:
        for name, label, unit, v in labels:
            values.append(Value(name, label, unit, v, math.nan, "base", "not identifiable: needs per-rotor commands "
                                "and measured speeds (u_i and omega_i) with command steps; kept from the base"))
        return
    result, kind = mfit
    for name, label, unit, _ in labels:
        key = name if (name != "omega_max" or kind == "omega") else "omega2_max"
        v, se = result.get(key), result.se_of(key)
        if key == "omega2_max":
            v, se = math.sqrt(max(v, 0.0)), se / (2.0 * math.sqrt(max(v, 1e-300)))
        coef[name] = v
        note = ""
        if v <= 0:
            note = "not identifiable (non-positive estimate): needs command steps; kept from the base"
            coef[name] = _base_motor(base, name)
            values.append(Value(name, label, unit, coef[name], math.nan, "base", note))
            continue
        if se > POOR * abs(v):
            note = f"poorly determined (+-{100 * se / abs(v):.0f} %): needs command steps up and down"
        values.append(Value(name, label, unit, v, se, "fitted", note))


def _base_motor(base: Airframe, name: str) -> float:
    p = base.rotors[0].propulsion
    return {"tau_up": p.tau_up, "tau_down": p.tau_down, "omega_max": float(np.mean(base.omega_max))}[name]


def _fit_notes(ffit: Fit, tfit: Fit | None, values: list[Value]) -> list[str]:
    out = []
    for result in (ffit, tfit):
        if result is None:
            continue
        names = result.names
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                c = result.correlation[i, j]
                if np.isfinite(c) and abs(c) > ALIKE:
                    a, b = TERMS[names[i]], TERMS[names[j]]
                    out.append(f"{a.label} and {b.label} act alike in this log (correlation {c:.2f}): telling them "
                               f"apart needs {a.needs}")
    for v in values:
        if v.note.startswith("poorly"):
            out.append(f"{v.label}: {v.note}")
    return out


# ---------------------------------------------------------------------------------------------
# the fitted airframe's YAML


def _scaled(section: dict, key: str, factor: float, fallback: float) -> None:
    if key in section and isinstance(section[key], (int, float)):
        section[key] = _round(float(section[key]) * factor)
    else:
        section[key] = _round(fallback * factor)


def _fitted_airframe(base: Airframe, values: dict[str, Value], coef: dict[str, float], ident: dict[str, Any],
                     name: str | None, log: FlightLog, split: dict[str, Any], delay: float,
                     actuation: str) -> tuple[Airframe, str]:
    spec = copy.deepcopy(base.spec) if base.spec else {}
    if not spec:
        raise InputError(f"{base.source}: the base airframe has no spec mapping to write the fitted airframe from")
    spec.pop("identified", None)
    spec["name"] = name or f"{base.name}_fitted"
    spec["description"] = f"{base.name} with values identified from the flight log {ident['log']}"
    prop = spec.setdefault("propulsion", {})
    b0 = float(base.rotors[0].propulsion.free_air[0])
    d0 = float(base.rotors[0].propulsion.free_air[1])
    sections = [prop]
    if isinstance(spec.get("propulsion_bottom"), dict):
        sections.append(spec["propulsion_bottom"])
    for r in spec.get("rotors") or []:
        if isinstance(r, dict) and isinstance(r.get("propulsion"), dict):
            sections.append(r["propulsion"])
    for i, sec in enumerate(sections):
        if i == 0 or "b" in sec:
            _scaled(sec, "b", coef["b"], b0)
        if values["d"].status == "fitted":
            if d_is_scaled(base):
                if i == 0 or "d" in sec:
                    _scaled(sec, "d", coef["d"], d0)
            elif i == 0:
                sec["d"] = _round(coef["d"])
        for key in ("k_d", "k_z", "k_h", "k_flap"):
            if values[key].status != "base":
                if i == 0:
                    sec[key] = _round(values[key].value)
                else:
                    sec.pop(key, None)
    if values["tau_up"].status == "fitted" or values["tau_down"].status == "fitted":
        up, down = values["tau_up"].value, values["tau_down"].value
        if base.motor_model == "omega2":
            prop["motor_time_constant"] = _round(0.5 * (up + down))
        else:
            prop["motor_time_constant"] = _round(0.5 * (up + down))
            prop["motor_time_constant_up"] = _round(up)
            prop["motor_time_constant_down"] = _round(down)
    if values["omega_max"].status == "fitted":
        prop["omega_max"] = _round(values["omega_max"].value)
    if all(values[f"I_{a}{a}"].status == "fitted" for a in "xyz"):
        I = np.array(base.inertia, dtype=float)
        for k, a in enumerate("xyz"):
            I[k, k] = values[f"I_{a}{a}"].value
        off = I - np.diag(np.diag(I))
        spec["inertia"] = ([_round(x) for x in np.diag(I)] if not np.any(off)
                           else [[_round(x) for x in row] for row in I])
    given = spec.get("drag")
    drag: dict[str, Any] = dict(given) if isinstance(given, dict) else {}
    drag["linear"] = [_round(values[f"c_lin_{a}"].value) for a in "xyz"]
    for a in "xyz":
        drag[f"c_D{a}"] = _round(values[f"c_quad_{a}"].value)
    if all(values[f"c_ang_{a}"].status != "base" for a in "xyz"):
        drag["angular"] = [_round(values[f"c_ang_{a}"].value) for a in "xyz"]
    spec["drag"] = drag
    spec["identified"] = ident
    header = _header(base, values, log, split, delay, actuation)
    body = yaml.dump(spec, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=110)
    text = header + body
    if coef["b"] <= 0:
        raise InputError(f"{log.source}: the fit gives a thrust coefficient of {coef['b'] * b0:.3g} N s^2 (not > 0): "
                         "the logged specific force does not follow the logged actuation (check the frames and units)")
    try:
        fitted = parse_airframe_text(text, source=f"<fitted {spec['name']}>", default_name=spec["name"])
    except AirframeError as exc:
        raise InputError(f"{log.source}: the fitted values make no valid airframe: {exc.path or ''} {exc.detail}")\
            from None
    return fitted, text


class _Dumper(yaml.SafeDumper):
    """Block mappings, lists of numbers in flow style ([1, 2, 3]), as the shipped airframes are written."""


def _flow_numbers(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _flow_numbers)


def _header(base: Airframe, values: dict[str, Value], log: FlightLog, split: dict[str, Any], delay: float,
            actuation: str) -> str:
    lines = [
        f"# {base.name} fitted to the flight log {Path(log.source).name} by mjrotor identify ({actuation}).",
        f"# Training: {_describe_split(split)}.",
        f"# The actuation is logged {delay * 1e3:.3g} ms late against the IMU (read that much ahead).",
        "# Values (standard errors from a blocked jackknife):",
    ]
    for v in values.values():
        se = "" if math.isnan(v.se) else f" +- {v.se:.3g}"
        status = {"fitted": "fitted", "dropped": "set to 0", "base": "the base's"}[v.status]
        lines.append(f"#   {v.name:<10} {v.value:.6g}{se} {v.unit}  ({status})")
    return "\n".join(lines) + "\n"


def _describe_split(split: dict[str, Any]) -> str:
    if "fraction" in split:
        a, b = split["training_s"]
        c, d = split["validation_s"]
        return f"t = {a:.3g} to {b:.4g} s ({split['fraction']:g} of the log); validation: t = {c:.4g} to {d:.4g} s"
    return f"{split['training']}; validation: {split['validation']}"


def _with_residuals(text: str, residuals: dict[str, dict[str, Any]], split: dict[str, Any]) -> str:
    lines = ["# Residuals (one-step specific force against the raw IMU, m/s^2; fitted / nominal):"]
    for part, figs in residuals.items():
        f, n = figs["fitted"].get("specific_force_rmse_m_s2"), figs["nominal"].get("specific_force_rmse_m_s2")
        if f is None:
            continue
        lines.append(f"#   {part}: horizontal {f['horizontal']:.4g} / {n['horizontal']:.4g}, z {f['z']:.4g} / "
                     f"{n['z']:.4g}")
    head, _, rest = text.partition("# Values")
    return head + "\n".join(lines) + "\n# Values" + rest


def format_identification(data: dict[str, Any]) -> str:
    lines = [f"identified {data['fitted']} from {data['log']} on {data['base']} ({data['actuation']})",
             f"split: {_describe_split(data['split'])}",
             f"actuation delay: {data['delay_s'] * 1e3:.3g} ms (resolution {data['delay_resolution_s'] * 1e3:.3g} ms)"]
    width = max(len(k) for k in data["values"])
    for name, v in data["values"].items():
        se = "" if v["standard_error"] is None else f" +- {v['standard_error']:.3g}"
        lines.append(f"  {name:<{width}}  {v['value']:.6g}{se} {v['unit']}  [{v['status']}]")
    lines.append("residuals (specific force RMSE against the raw IMU, m/s^2: fitted / nominal):")
    for part, figs in data["residuals"].items():
        f, n = figs["fitted"].get("specific_force_rmse_m_s2"), figs["nominal"].get("specific_force_rmse_m_s2")
        if f is not None:
            line = (f"  {part}: horizontal {f['horizontal']:.4g} / {n['horizontal']:.4g}, "
                    f"z {f['z']:.4g} / {n['z']:.4g}")
            a, an = figs["fitted"].get("angular_acceleration_rmse_rad_s2"), figs["nominal"].get(
                "angular_acceleration_rmse_rad_s2")
            if a is not None:
                line += f"; angular acceleration {a:.4g} / {an:.4g} rad/s^2"
            lines.append(line)
    for note in data["notes"]:
        lines.append(f"note: {note}")
    return "\n".join(lines)
