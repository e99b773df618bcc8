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

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..types.telemetry import FlightLog
from ..util.errors import InputError
from . import grid
from .checks import require
from .fitted import Value, describe_split, fitted_airframe, round_value, with_residuals
from .lsq import Fit
from .predict import derivative, predict
from .regressors import BIAS_TERMS, CALIBRATION_TERMS, FORCE_TERMS, TERMS, TORQUE_TERMS, Term, d_is_scaled, unit_row
from .replay import aerodynamics_off, choose_actuation, residual_figures
from .stages import (
    ALIKE,
    calibrate_z,
    force_fit,
    grid_log,
    gridded,
    known_torque,
    motor_fit,
    search_delay,
    torque_fit,
    z_corrected,
)

DEFAULT_SPLIT = 0.7
DEFAULT_CUTOFF_HZ = 5.0
DELAY_STEPS = 5  # the delay search spans +-5 log steps (refined to a quarter step)
POOR = 0.3  # a value whose standard error exceeds this fraction of it is poorly determined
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
    parts = [z_corrected(p, calibration) for p in grid_log(train, step)]
    per_rotor = actuation != "thrust"
    speeds_fast = log.rotor_speed is not None and log.rate_of("rotor_speed") >= MIN_ROTOR_RATE_HZ
    torque = per_rotor and speeds_fast and log.omega_body is not None
    force_names = [t.name for t in FORCE_TERMS]
    torque_names = [t.name for t in TORQUE_TERMS if not t.name.startswith("I_")]
    rows = np.array([unit_row(base, n) for n in force_names + (torque_names if torque else [])])
    span = options.max_delay if options.max_delay is not None else DELAY_STEPS * step
    delay, delay_step = search_delay(parts, base, actuation, rows[: len(force_names)], force_names, h, step, span,
                                      progress)
    data = gridded(parts, base, actuation, rows, delay, h, torque)
    ffit = force_fit(data, base, force_names, True)
    values: list[Value] = []
    notes: list[str] = []
    coef: dict[str, float] = {}
    for t in FORCE_TERMS:
        _collect(values, coef, t, ffit, base)
    imu_bias = [_bias_value(t, ffit) for t in BIAS_TERMS]
    tfit = None
    if torque:
        known = known_torque(parts, base, actuation, delay, coef, h)
        tfit = torque_fit(replace(data, W=data.W[len(force_names):]), base, known, torque_names)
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
        ident["actuation_delay"] = round_value(delay)
    text_values = {v.name: v for v in values}
    fitted, text = fitted_airframe(base, text_values, coef, ident, name, log, split, delay, actuation)
    residuals = {}
    nominal = aerodynamics_off(base)
    for part_name, part in (("training", train), ("validation", val)):
        alpha = derivative(part.time, part.omega_body) if (per_rotor and part.omega_body is not None) else None
        residuals[part_name] = {
            "fitted": residual_figures(part, predict(part, fitted, actuation), alpha),
            "nominal": residual_figures(part, predict(part, nominal, actuation, nominal=True), alpha),
        }
    text = with_residuals(text, residuals, split)
    return Identification(log, base, fitted, text, actuation, values, delay, delay_step, residuals, split, notes,
                          time.perf_counter() - start)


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


def format_identification(data: dict[str, Any]) -> str:
    lines = [f"identified {data['fitted']} from {data['log']} on {data['base']} ({data['actuation']})",
             f"split: {describe_split(data['split'])}",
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
