"""Run the points of one task in this process: airframe, analyses, flight, metrics, cross-check.

:func:`run_task` is what every executor calls (in a worker process, a Ray task, or inline).
Each point becomes one result row (a flat dict: ``run_id``, inputs, ``analysis.*``,
``metric.*``, ``crosscheck.*``, status, error, timings). A failing run never stops the task:
its row says ``failed`` with the message. With ``record`` set, the run's ``.rrd`` bytes come
back with the rows (the driver writes them), so remote workers need no shared disk.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..model.airframe import Airframe, parse_airframe
from ..model.paper import check_wind, with_model
from ..performance.design import analyze
from ..physics.wind import parse_wind_argument
from ..scenarios.registry import Scenario, ScenarioSetup, get_scenario
from ..sensors.presets import with_sensors
from ..types.trajectory import Trajectory
from ..util.errors import MjrotorError, SimulationError
from ..util.jsonable import canonical_json
from ..util.rotations import euler_to_quat, quat_to_euler
from .environment import fingerprint
from .grouping import Flown, PointFlight, fly_batch_group, fly_point
from .points import RunPoint

RECORD_MODES = ("none", "failed", "all")
STATUS_OK, STATUS_FAILED = "ok", "failed"


@dataclass(frozen=True)
class Task:
    """Points run together (one result part): a batch group's chunk or a few single points."""

    points: tuple[RunPoint, ...]
    backend: str = "single"
    record: str = "none"
    nthread: int = 1
    fingerprint: str | None = None  # the driver's; a worker with another refuses to run


@dataclass
class TaskResult:
    rows: list[dict]
    recordings: dict[str, bytes] = field(default_factory=dict)  # run_id -> .rrd bytes


class EnvironmentMismatch(MjrotorError):
    """A worker's mjrotor/MuJoCo/propeller database differs from the driver's."""


# ---------------------------------------------------------------------------------------------


@dataclass
class _Prepared:
    point: RunPoint
    row: dict
    started: float
    airframe: Airframe | None = None
    scenario: Scenario | None = None
    setup: ScenarioSetup | None = None
    errors: list[str] = field(default_factory=list)
    prepare_s: float = 0.0  # its own set-up time (a batch's points are prepared one after another)


def run_task(task: Task) -> TaskResult:
    """Run every point of ``task``; one row per point, in the task's order."""
    if task.fingerprint is not None and task.fingerprint != fingerprint():
        raise EnvironmentMismatch(
            f"this worker's environment ({fingerprint()}) differs from the driver's ({task.fingerprint}): "
            "install the same mjrotor, MuJoCo and propeller database on every node"
        )
    cache: dict[str, tuple[Airframe, dict]] = {}  # points of a task often share an airframe
    preps = [_prepare(p, cache) for p in task.points]
    ready = [p for p in preps if p.setup is not None]
    flown: dict[int, Flown] = {}
    if task.backend == "batch" and len(ready) > 0:
        try:
            results = fly_batch_group(
                [p.airframe for p in ready],  # type: ignore[misc]
                [p.setup for p in ready],  # type: ignore[misc]
                [_how(p, task.record) for p in ready],
                task.nthread,
            )
            flown = {id(p): f for p, f in zip(ready, results, strict=True)}
        except Exception as exc:  # noqa: BLE001 - a group that cannot fly together flies one by one
            note = f"the {task.backend} group could not fly together ({_message(exc)}); flown one by one"
            for p in ready:
                p.row["sim_note"] = note
            flown = {}
    out = TaskResult([])
    for p in preps:
        if p.setup is not None and id(p) not in flown:
            assert p.airframe is not None
            flown[id(p)] = fly_point(p.airframe, p.setup, _how(p, task.record))
        row, rrd = _finish(p, flown.get(id(p)), task.record)
        out.rows.append(row)
        if rrd is not None:
            out.recordings[p.point.run_id] = rrd
    return out


def failed_result(task: Task, message: str) -> TaskResult:
    """Rows saying ``failed`` for every point of a task that could not run at all."""
    rows = []
    for p in task.points:
        rows.append(
            {
                "run_id": p.run_id,
                **p.inputs,
                "status": STATUS_FAILED,
                "error": message,
                "sim_path": None,
                "recording": None,
                "time_sim_s": 0.0,
                "time_crosscheck_s": 0.0,
                "time_record_s": 0.0,
                "time_total_s": 0.0,
            }
        )
    return TaskResult(rows)


def _meta(p: _Prepared) -> dict:
    return {"scenario": p.point.scenario, "params": p.point.params}


def _prepare(point: RunPoint, cache: dict[str, tuple[Airframe, dict]]) -> _Prepared:
    """Airframe, analyses and scenario setup of a point (errors are noted, not raised)."""
    prep = _Prepared(point, {"run_id": point.run_id, **point.inputs}, time.perf_counter())
    key = canonical_json(point.airframe_spec)
    if key not in cache:
        try:
            af = with_model(parse_airframe(point.airframe_spec, source=point.airframe_source,
                                           allow_infeasible=point.allow_infeasible), point.model)
        except MjrotorError as exc:
            prep.errors.append(str(exc))
            prep.prepare_s = time.perf_counter() - prep.started
            return prep
        errors: list[str] = []
        cache[key] = (af, {"columns": analysis_columns(af, errors), "errors": errors})
    prep.airframe, analysis = cache[key]
    if point.estimator not in (None, "truth"):
        prep.airframe = with_sensors(prep.airframe, None)  # its own sensors, else the mocap set
    prep.row.update(analysis["columns"])
    prep.errors.extend(analysis["errors"])
    try:
        sc = perturbed(get_scenario(point.scenario), point.perturb, point.seed)
        prep.scenario = sc
        prep.setup = sc.build(prep.airframe, sc.params(point.params), point.duration)
        if point.wind is not None:
            prep.setup.wind = parse_wind_argument(point.wind, seed=point.seed)
            check_wind([prep.airframe], prep.setup.wind)
    except Exception as exc:  # noqa: BLE001 - recorded as the run's error
        prep.errors.append(_message(exc))
    prep.prepare_s = time.perf_counter() - prep.started
    return prep


def _how(p: _Prepared, record: str) -> PointFlight:
    """What ``mjrotor run`` would fly for this point: its scenario, scene and estimator, the
    cross-check as the point asks (kept for the recording when one may be written)."""
    assert p.scenario is not None
    return PointFlight(p.scenario, p.scenario.params(p.point.params), p.point.duration, _meta(p),
                       crosscheck=p.point.crosscheck, keep_analytic=record != "none",
                       estimator=p.point.estimator or "truth", seed=p.point.seed, scene=p.point.scene,
                       spawn=p.point.spawn)


def world_columns(world: Any) -> dict:
    """A flight in a scene (its :class:`~mjrotor.scenarios.in_world.WorldInfo`) as ``world.*`` columns:
    its collisions, its crash, when it ended."""
    crash = next((e for e in world.events if e.kind == "crash"), None)
    hits = [e for e in world.events if e.kind == "collision"]
    first = hits[0] if hits else None
    return {
        "world.scene": world.world.scene_name,
        "world.collisions": len(hits),
        "world.first_collision_s": first.time_s if first else None,
        "world.first_collision_with": first.bodies[1] if first else None,
        "world.first_collision_speed_m_s": first.speed_m_s if first else None,
        "world.crashed": crash is not None,
        "world.crash_time_s": crash.time_s if crash else None,
        "world.crash_cause": crash.cause if crash else None,
        "world.ended_at_s": world.ended_at,
        "world.first_contact_s": world.first_contact_s,
        "world.start_lift_m": world.lifts[0] if world.lifts else 0.0,  # a low free-flight start lifted clear
    }


def _finish(p: _Prepared, flown: Flown | None, record: str) -> tuple[dict, bytes | None]:
    started = time.perf_counter()
    row = p.row
    row["sim_path"] = flown.path if flown is not None else None
    result = flown.result if flown is not None else None
    if flown is not None and flown.error is not None:
        p.errors.append(_message(flown.error))
    if result is not None:
        row.update(flatten(result.metrics, "metric."))
        if result.world is not None:
            row.update(world_columns(result.world))
        if result.crosscheck is not None:
            row.update(flatten(result.crosscheck.as_dict(), "crosscheck."))
    failed = bool(p.errors)
    row["status"] = STATUS_FAILED if failed else STATUS_OK
    row["error"] = "; ".join(p.errors) if failed else None
    rrd = None
    t_rec = 0.0
    if record == "all" or (record == "failed" and failed):
        t0 = time.perf_counter()
        rrd, note = _record(p, result, flown)
        t_rec = time.perf_counter() - t0
        row["recording"] = f"recordings/{p.point.run_id}.rrd" if rrd is not None else None
        if note:
            row["recording_note"] = note
    else:
        row["recording"] = None
    time_cc = result.crosscheck_wall_time_s if result is not None else 0.0
    row["time_sim_s"] = (flown.sim_time_s - time_cc) if flown is not None else 0.0
    row["time_crosscheck_s"] = time_cc
    row["time_record_s"] = t_rec
    # its own set-up, flight (a batch's share) and evaluation; not the wait for batch companions
    row["time_total_s"] = p.prepare_s + (flown.sim_time_s if flown is not None else 0.0) + (
        time.perf_counter() - started)
    return row, rrd


def _message(exc: BaseException) -> str:
    if isinstance(exc, MjrotorError):
        return str(exc)
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


# ---------------------------------------------------------------------------------------------
# columns


def flatten(values: dict, prefix: str) -> dict:
    """A flat mapping of scalar columns: nested dicts dotted, lists of numbers as name[i]."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, (list, tuple)):
            if all(_is_number(v) for v in value):
                out.update({f"{name}[{i}]": float(v) for i, v in enumerate(value)})
            else:
                out[name] = "; ".join(str(v) for v in value)
        else:
            out[name] = _scalar(value)
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _scalar(v: Any) -> Any:
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if _is_number(v):
        return float(v)
    return str(v)


def analysis_columns(af: Airframe, errors: list[str]) -> dict:
    """The design analyses of :mod:`mjrotor.performance.design` as ``analysis.*`` columns."""
    try:
        a = analyze(af).to_dict()
    except Exception as exc:  # noqa: BLE001
        errors.append(f"analysis: {_message(exc)}")
        return {}
    hover = a.get("hover") or {}
    acc = a.get("max_angular_acceleration_rad_s2") or [math.nan] * 3
    cur = a.get("battery_current_a") or [None, None]
    volt = a.get("battery_voltage_v") or [None, None]
    cols = {
        "mass_kg": a.get("mass_kg"),
        "coax_model": a.get("coax_model"),
        "hover_feasible": hover.get("feasible"),
        "hover_omega_max_rad_s": _max(hover.get("omega_rad_s")),
        "hover_throttle_max": _max(hover.get("throttle")),
        "hover_shaft_power_w": hover.get("shaft_power_total_w"),
        "electrical_power_w": a.get("electrical_power_w"),
        "grams_per_watt": a.get("grams_per_watt"),
        "grams_per_shaft_watt": a.get("grams_per_shaft_watt"),
        "autonomy_s": a.get("autonomy_s"),
        "autonomy_min": a.get("autonomy_min"),
        "autonomy_end": a.get("autonomy_end"),
        "battery_current_start_a": cur[0],
        "battery_current_end_a": cur[1],
        "battery_voltage_start_v": volt[0],
        "battery_voltage_end_v": volt[1],
        "thrust_to_weight": a.get("thrust_to_weight"),
        "payload_kg": a.get("payload_kg"),
        "max_vertical_acceleration_m_s2": a.get("max_vertical_acceleration_m_s2"),
        "max_roll_acceleration_rad_s2": acc[0],
        "max_pitch_acceleration_rad_s2": acc[1],
        "max_yaw_acceleration_rad_s2": acc[2],
        **{f"hover_{axis}_margin_nm": m for axis, m in zip(("roll", "pitch", "yaw"),
                                                            a.get("hover_margins_nm") or [None] * 3, strict=True)},
        "infeasible": "; ".join(af.infeasible) or None,  # why it cannot hover (flown with allow_infeasible)
        "notes": "; ".join(a.get("notes") or []) or None,
    }
    return {f"analysis.{k}": _scalar(v) for k, v in cols.items()}


def _max(values: Any) -> float | None:
    return None if not values else float(np.max(values))


# ---------------------------------------------------------------------------------------------
# seeds: initial-state perturbation


def perturbed(sc: Scenario, perturb: dict, seed: int) -> Scenario:
    """The scenario with its initial state perturbed by noise drawn from ``seed`` (or as is)."""
    if not perturb or not any(perturb.values()):
        return sc
    build = sc.build

    def build_perturbed(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
        setup = build(af, p, duration)
        setup.initial = perturb_state(setup.initial, perturb, seed)
        return setup

    return dataclasses.replace(sc, build=build_perturbed)


def perturb_state(state: Any, perturb: dict, seed: int) -> Any:
    """Normal noise with the given standard deviations on position, Euler angles, velocity and
    body rates; always 12 draws in that order, so one deviation does not change the others."""
    n = np.random.default_rng(seed).standard_normal(12)
    s = state.copy()
    s.position = s.position + perturb.get("position_m", 0.0) * n[0:3]
    euler = quat_to_euler(s.quaternion) + np.radians(perturb.get("euler_deg", 0.0)) * n[3:6]
    s.quaternion = euler_to_quat(euler)
    s.velocity = s.velocity + perturb.get("velocity_m_s", 0.0) * n[6:9]
    s.omega_body = s.omega_body + perturb.get("omega_body_rad_s", 0.0) * n[9:12]
    return s


# ---------------------------------------------------------------------------------------------
# recordings


def _record(p: _Prepared, result: Any, flown: Flown | None) -> tuple[bytes | None, str | None]:
    """The run's .rrd as bytes (or None and why not). A diverged run is flown again up to its
    last good state, so its recording shows the way there."""
    from ..recording import write_recording  # rerun is imported only when recording
    from ..recording.events import Event

    if p.airframe is None or p.setup is None:
        return None, "no flight: the run failed before it started"
    events = []
    traj = result.trajectory if result is not None else None
    reference = result.analytic if result is not None else None
    if traj is None:
        err = flown.error if flown is not None else None
        if not isinstance(err, SimulationError) or err.time is None:
            return None, "no trajectory to record"
        traj = _partial(p, err.time)
        if traj is None:
            return None, "diverged in its first step: nothing to record"
        events.append(Event(float(traj.time[-1]), f"run failed: {err}", "ERROR"))
    info = {"run_id": p.point.run_id, **p.point.inputs, "params": p.point.params}
    world = None
    if result is not None and result.world is not None:  # a flight in a scene: its geoms and collisions
        from ..recording.world import WorldRecording

        w = result.world
        world = WorldRecording(w.geometry, (), list(w.events), list(w.collision_points))  # its collisions: log lines
        if reference is not None and reference.n_samples != traj.n_samples:
            reference = None  # compared up to the first contact only: not drawn beside the whole flight
    with tempfile.TemporaryDirectory(prefix="mjrotor-rrd-") as tmp:
        path = Path(tmp) / f"{p.point.run_id}.rrd"
        try:
            write_recording(path, p.airframe, traj, analytic=reference, run_info=info, events=events, world=world)
        except Exception as exc:  # noqa: BLE001
            return None, f"recording failed: {_message(exc)}"
        return path.read_bytes(), None


def _partial(p: _Prepared, t_fail: float) -> Trajectory | None:
    """The point flown again (as it flew: :func:`fly_point`) up to the step before ``t_fail``."""
    assert p.airframe is not None and p.scenario is not None
    setup = p.scenario.build(p.airframe, p.scenario.params(p.point.params), p.point.duration)
    if p.point.wind is not None:
        setup.wind = parse_wind_argument(p.point.wind, seed=p.point.seed)
    dt = p.airframe.simulation.timestep
    n = int(math.floor((t_fail - setup.initial.time) / dt + 1e-9)) - 1
    if n < 1:
        return None
    how = replace(_how(p, "none"), duration=n * dt, crosscheck=False)
    flown = fly_point(p.airframe, setup, how)
    return flown.trajectory
