"""Replay a flight log against a model (``mjrotor replay LOG --airframe A``): how well does it predict
the logged flight? The airframe's model and the nominal model beside it.

Figures (each for the model and, under ``nominal``, for the nominal model):

* ``specific_force_rmse_m_s2`` {horizontal, z}: the one-step residual of the predicted body
  specific force (:mod:`.predict`, at each logged state with the logged actuation) against the
  raw IMU, no filtering, no delay fitted (beyond a delay the airframe was identified with);
  horizontal is the RMS of the 2-D (x, y) vector;
* ``angular_acceleration_rmse_rad_s2`` (per-rotor actuation): the predicted angular
  acceleration against the gyro's derivative, RMS of the 3-D vector;
* ``rollout_position_error_m`` {"0.1": {median, p90}, ...}: rollouts restarted from the logged
  state every ``restart_every`` s (:mod:`.rollouts`), the 3-D distance to the logged position
  after each horizon; ``rollout_attitude_error_deg`` likewise where the attitude is predicted
  (per-rotor actuation: 6-DoF rollouts; a thrust-only log flies the translational dynamics with
  the logged attitude).

The nominal model is the base airframe's (the ``identified.base`` of a fitted airframe, else
the airframe itself, or ``nominal=`` given) with its thrust b w^2 and drag torque d w^2 only: no
rotor aerodynamics, no body drag; for a thrust-only log, the logged thrust as it is.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..model.airframe import Airframe, BodyDrag, load_airframe
from ..types.telemetry import ACTUATIONS, FlightLog
from ..util.errors import InputError, MjrotorError
from ..util.rotations import rotation_angle_between
from .checks import require, require_actuation
from .predict import Prediction, derivative, predict
from .rollouts import Rollouts, restart_times, sample_step, six_dof, translational

DEFAULT_HORIZONS = (0.1, 0.5, 1.0)
DEFAULT_RESTART_EVERY = 0.1
SIX_DOF = "6-DoF rollouts from the logged rotor actuation"
TRANSLATIONAL = "translational dynamics with the logged attitude (a thrust-only log: the attitude is not predicted)"


def horizon_key(h: float) -> str:
    """The JSON key of a horizon: ``str(float(h))`` ("0.1", "0.5", "1.0")."""
    return str(float(h))


def aerodynamics_off(airframe: Airframe) -> Airframe:
    """``airframe`` with thrust and drag torque of Gamma_B only: no rotor aerodynamics, no body drag."""
    rotors = tuple(replace(r, propulsion=replace(r.propulsion, k_d=0.0, k_z=0.0, k_h=0.0, k_flap=0.0))
                   for r in airframe.rotors)
    return replace(airframe, rotors=rotors, drag=BodyDrag())


def nominal_base(airframe: Airframe) -> Airframe:
    """The base an identified airframe names (``identified.base``: a shipped name, or a path
    relative to the airframe's own file), else the airframe itself."""
    ident = airframe.identified
    if ident is None or not ident.base:
        return airframe
    base = ident.base
    candidates = [base]
    if not Path(base).is_absolute():
        candidates.insert(0, str(Path(airframe.source).parent / base))
    for c in candidates:
        try:
            return load_airframe(c)
        except MjrotorError:
            continue
    raise InputError(f"{airframe.source}: identified.base: cannot load the base airframe {base!r} (the nominal "
                     "model); give it with --nominal")


@dataclass
class ReplayOptions:
    horizons: Sequence[float] = DEFAULT_HORIZONS
    restart_every: float = DEFAULT_RESTART_EVERY
    timestep: float | None = None  # physics step of the 6-DoF rollouts (default: the airframe's)
    actuation: str | None = None  # rotor_speed | rotor_command | thrust (default: the best the log has)


@dataclass
class ModelReplay:
    """One model's figures on a log, with the series they come from (for the recording)."""

    prediction: Prediction | None
    rollouts: Rollouts
    figures: dict[str, Any] = field(default_factory=dict)


@dataclass
class ReplayResult:
    log: FlightLog
    airframe: Airframe
    nominal_airframe: Airframe
    actuation: str
    dynamics: str
    model: ModelReplay
    nominal: ModelReplay
    horizons: list[float]
    measured_alpha: np.ndarray | None
    notes: list[str]
    seconds: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "log": self.log.source,
            "airframe": self.airframe.name,
            "nominal_airframe": self.nominal_airframe.name,
            "actuation": self.actuation,
            "dynamics": self.dynamics,
            "samples": self.log.n_samples,
            "duration_s": self.log.duration,
            "restarts": int(len(self.model.rollouts.start)),
            "rollouts_per_horizon": {horizon_key(h): int(self.model.rollouts.valid[:, self.model.rollouts.at(h)].sum())
                                     for h in self.horizons},
            **self.model.figures,
            "nominal": dict(self.nominal.figures),
            "notes": list(self.notes),
            "wall_time_s": self.seconds,
        }


def choose_actuation(log: FlightLog, asked: str | None) -> str:
    require_actuation(log, "replay")
    if asked is None:
        return str(log.actuation)
    if asked not in ACTUATIONS:
        raise InputError(f"--actuation {asked!r}: expected one of {', '.join(ACTUATIONS)}")
    if getattr(log, asked) is None:
        raise InputError(f"{log.source}: --actuation {asked}: the log has no {asked} (it has "
                         f"{', '.join(a for a in ACTUATIONS if getattr(log, a) is not None)})")
    return asked


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def residual_figures(log: FlightLog, pred: Prediction, measured_alpha: np.ndarray | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if log.accel is not None:
        e = pred.specific_force - log.accel
        out["specific_force_rmse_m_s2"] = {"horizontal": _rms(np.linalg.norm(e[:, :2], axis=1)), "z": _rms(e[:, 2])}
    if pred.angular_acceleration is not None and measured_alpha is not None:
        out["angular_acceleration_rmse_rad_s2"] = _rms(np.linalg.norm(pred.angular_acceleration - measured_alpha,
                                                                      axis=1))
    return out


def rollout_figures(log: FlightLog, rollouts: Rollouts, horizons: Sequence[float]) -> dict[str, Any]:
    from .resample import interpolate, interpolate_quaternions

    assert log.position is not None
    pos: dict[str, Any] = {}
    att: dict[str, Any] = {}
    for h in horizons:
        k = rollouts.at(h)
        ok = rollouts.valid[:, k]
        at = rollouts.start[ok] + h
        logged = interpolate(log.time, log.position, at)
        err = np.linalg.norm(rollouts.position[ok, k] - logged, axis=1)
        pos[horizon_key(h)] = _stats(err)
        if rollouts.quaternion is not None and log.quaternion is not None:
            q_log = interpolate_quaternions(log.time, log.quaternion, at)
            ang = np.degrees(rotation_angle_between(rollouts.quaternion[ok, k], q_log))
            att[horizon_key(h)] = _stats(ang)
    out: dict[str, Any] = {"rollout_position_error_m": pos}
    if att:
        out["rollout_attitude_error_deg"] = att
    return out


def _stats(err: np.ndarray) -> dict[str, float]:
    if err.size == 0:
        return {"median": math.nan, "p90": math.nan}
    return {"median": float(np.median(err)), "p90": float(np.percentile(err, 90))}


def replay(log: FlightLog, airframe: Airframe, options: ReplayOptions | None = None, *,
           nominal: Airframe | None = None, progress: Callable[[int, int], None] | None = None) -> ReplayResult:
    """Replay ``log`` against ``airframe`` and the nominal model (see the module's docstring)."""
    options = options or ReplayOptions()
    start = time.perf_counter()
    actuation = choose_actuation(log, options.actuation)
    require(log, {"position": "the restarts' state and the rollout errors", "quaternion": "the attitude",
                  "velocity": "the restarts' state"}, "replay")
    per_rotor = actuation != "thrust"
    if per_rotor:
        require(log, {"omega_body": "the restarts' body rates"}, "replay")
        if log.n_rotors != airframe.n_rotors:
            raise InputError(f"{log.source}: the log has {log.n_rotors} rotors (omega_i / u_i columns), the airframe "
                             f"{airframe.name} {airframe.n_rotors}")
    horizons = sorted({float(h) for h in options.horizons})
    if not horizons or horizons[0] <= 0 or not all(math.isfinite(h) for h in horizons):
        raise InputError(f"--horizons: expected positive seconds, got {', '.join(map(str, options.horizons))}")
    every = float(options.restart_every)
    if not (math.isfinite(every) and every > 0):
        raise InputError(f"--restart-every: expected positive seconds, got {options.restart_every!r}")
    if log.duration <= horizons[0]:
        raise InputError(f"{log.source}: the log is {log.duration:.3g} s long, shorter than the shortest horizon "
                         f"{horizons[0]:g} s")
    base = nominal if nominal is not None else nominal_base(airframe)
    nominal_af = aerodynamics_off(base)
    notes: list[str] = []
    starts = restart_times(log, every, horizons[-1])
    measured_alpha = derivative(log.time, log.omega_body) if (per_rotor and log.omega_body is not None) else None
    if per_rotor:
        dt = float(options.timestep or replay_timestep(log, airframe, horizons))
        step = sample_step(horizons, dt)

        def fly(af: Airframe, part: int) -> Rollouts:
            report = None if progress is None else (lambda d, t: progress(part * t + d, 2 * t))
            return six_dof(log, af, actuation, starts, horizons[-1], step, dt, report)

        model_roll, nominal_roll = fly(airframe, 0), fly(nominal_af, 1)
        dynamics = SIX_DOF
        if actuation == "rotor_command":
            notes.append("the logged commands drive each model's own motor model (w_c = u w_max)")
    else:
        step = _thrust_step(log, horizons)
        model_roll = translational(log, airframe, starts, horizons[-1], step)
        nominal_roll = translational(log, nominal_af, starts, horizons[-1], step, nominal=True)
        dynamics = TRANSLATIONAL
        notes.append("thrust only: translational dynamics with the logged attitude (the attitude is not predicted; "
                     "no angular acceleration)")
    pred = predict(log, airframe, actuation) if (log.accel is not None or per_rotor) else None
    pred_nom = predict(log, nominal_af, actuation, nominal=True) if pred is not None else None
    if log.accel is None:
        notes.append("the log has no IMU (ax, ay, az): no specific-force residual")
    model = ModelReplay(pred, model_roll)
    nom = ModelReplay(pred_nom, nominal_roll)
    for m in (model, nom):
        if m.prediction is not None:
            m.figures.update(residual_figures(log, m.prediction, measured_alpha))
        m.figures.update(rollout_figures(log, m.rollouts, horizons))
    delay = airframe.identified.actuation_delay if airframe.identified is not None else 0.0
    if delay:
        notes.append(f"the actuation is read {delay * 1e3:.3g} ms ahead (the airframe's identified actuation delay)")
    return ReplayResult(log, airframe, nominal_af, actuation, dynamics, model, nom, horizons, measured_alpha, notes,
                        time.perf_counter() - start)


MAX_REPLAY_STEP = 0.005  # s: the 6-DoF rollouts of a slow log need no finer physics step than this


def replay_timestep(log: FlightLog, airframe: Airframe, horizons: Sequence[float]) -> float:
    """The physics step of the 6-DoF rollouts: the airframe's, or coarser for a log sampled more
    slowly (half its step, at most MAX_REPLAY_STEP: RK4 across samples between which the
    actuation moves linearly; on a 100 Hz log 5 ms and 1 ms give the same errors to 1e-5 m),
    one that divides every horizon."""
    own = float(airframe.simulation.timestep)
    limit = max(own, min(MAX_REPLAY_STEP, 0.5 * float(np.median(np.diff(log.time)))))
    for step in sorted({own, 0.001, 0.002, 0.0025, MAX_REPLAY_STEP}, reverse=True):
        if own <= step <= limit + 1e-12 and all(abs(round(h / step) * step - h) < 1e-9 for h in horizons):
            return step
    return own


def _thrust_step(log: FlightLog, horizons: list[float]) -> float:
    """The translational rollouts' RK4 step: the log's median step rounded so that it divides
    every horizon (at most 10 ms)."""
    median = float(np.median(np.diff(log.time)))
    target = min(median, 0.01)
    for step in (0.01, 0.005, 0.004, 0.002, 0.001):
        if step <= target + 1e-12 and all(abs(round(h / step) * step - h) < 1e-9 for h in horizons):
            return step
    return sample_step(horizons, 0.001, finest=target)


def format_replay(result: dict[str, Any]) -> str:
    """The summary of a replay (its ``as_dict``) for people."""
    lines = [f"replay of {result['log']} ({result['samples']:,} samples, {result['duration_s']:.1f} s) against "
             f"{result['airframe']}; nominal: {result['nominal_airframe']} (thrust b w^2 and drag torque d w^2 only)",
             f"actuation: {result['actuation']}; {result['dynamics']}; {result['restarts']} restarts"]
    width = 44
    lines.append(f"{'':<{width}}{'model':>12}{'nominal':>12}")

    def row(label: str, a: Any, b: Any, fmt: str = "{:.4g}") -> None:
        fa = "-" if a is None or (isinstance(a, float) and math.isnan(a)) else fmt.format(a)
        fb = "-" if b is None or (isinstance(b, float) and math.isnan(b)) else fmt.format(b)
        lines.append(f"{label:<{width}}{fa:>12}{fb:>12}")

    nom = result["nominal"]
    sf, sfn = result.get("specific_force_rmse_m_s2"), nom.get("specific_force_rmse_m_s2")
    if sf is not None:
        row("specific force RMSE, horizontal (m/s^2)", sf["horizontal"], sfn["horizontal"])
        row("specific force RMSE, z (m/s^2)", sf["z"], sfn["z"])
    if "angular_acceleration_rmse_rad_s2" in result:
        row("angular acceleration RMSE (rad/s^2)", result["angular_acceleration_rmse_rad_s2"],
            nom.get("angular_acceleration_rmse_rad_s2"))
    for key, label, unit in (("rollout_position_error_m", "position error", "m"),
                             ("rollout_attitude_error_deg", "attitude error", "deg")):
        if key not in result:
            continue
        for h, v in result[key].items():
            vn = nom[key][h]
            row(f"rollout {label} after {h} s, median ({unit})", v["median"], vn["median"])
            row(f"rollout {label} after {h} s, p90 ({unit})", v["p90"], vn["p90"])
    for note in result.get("notes", []):
        lines.append(f"note: {note}")
    return "\n".join(lines)
