"""One run of the run command: fly, cross-check, record, report.

:func:`execute` is what ``mjrotor run`` does once its arguments are checked (:mod:`.run` parses
them), and what ``scripts/bench_run.py`` times. It returns the run's report
(:func:`mjrotor.performance.figures.report`). Every step lives below the command line: the flight
is :func:`mjrotor.scenarios.flight.fly`, the cross-check :mod:`mjrotor.physics.crosscheck`, the
file :mod:`mjrotor.recording`; what is here is the command's own part (its options, the output
folder and file name, seeding, progress bars, timings).
"""

from __future__ import annotations

import contextlib
import importlib
import json
import os
import random
import shlex
import shutil
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..control.metrics import null_reason
from ..model.airframe import Airframe, load_airframe
from ..model.paper import DEFAULT_MODEL, check_wind, has_aerodynamics, with_model
from ..performance.figures import airframe_figures, flown_duration, format_summary, report
from ..physics.wind import combine as combine_winds
from ..physics.wind import describe as describe_wind
from ..physics.wind import parse_wind_argument
from ..scenarios.flight import FlightPlan, FlightResult, fly, plan, recording_bytes
from ..scenarios.registry import get_scenario
from ..util.atomic import clean_stale_temporaries
from ..util.errors import InputError
from ..util.jsonable import jsonable, nonfinite
from ..util.libwarnings import quiet_rerun_logs
from ..util.outdir import writable_folder
from ..util.progress import progress_bar as _bar
from ..util.yamlio import excerpt

DEFAULT_OUT = "runs"


@dataclass
class RunOptions:
    """A checked request for one run (the command's flags)."""

    airframe: str  # shipped name or YAML path
    scenario: str
    duration: float | None = None  # s; None: the scenario's default
    timestep: float | None = None  # s; None: the airframe's
    integrator: str | None = None  # None: the airframe's
    out: Path = Path(DEFAULT_OUT)
    name: str | None = None  # recording file stem; None: <airframe>_<scenario>
    crosscheck: bool = True
    record: bool = True
    seed: int = 0
    wind: tuple[str, ...] = ()  # --wind arguments (see mjrotor.physics.wind.parse_wind_argument)
    params: dict[str, Any] = field(default_factory=dict)
    estimator: str = "truth"  # truth | ekf | complementary (mjrotor.estimation)
    sensors: str | None = None  # a sensor set (mjrotor.sensors.presets); None: the airframe's own
    camera: bool = False  # fit the default onboard camera (an airframe without a 'camera:' section)
    scene: str | None = None  # --scene: a shipped scene name or an MJCF path (None: free flight)
    spawn: str | None = None  # --spawn: x,y,z[,yaw_deg] or a site (None: the scene's site 'spawn', else the origin)
    vehicles: int | str = 1  # --vehicles: a formation of N in one world, or a vehicles file (mjrotor.world.vehicles)
    command: str = ""  # the command line, for the run document
    record_every: int | None = None  # keep every k-th step; None: every step up to FULL_RATE_STEPS (see plan)
    crosscheck_seconds: float | None = None  # None: the whole flight up to CROSSCHECK_SECONDS, that much beyond
    model: str = DEFAULT_MODEL  # full (aerodynamics on) | paper (the paper's idealised model): mjrotor.model.paper
    allow_infeasible: bool = False  # fly an airframe that cannot hover (mjrotor.model.feasibility), saying so
    log: Path | None = None  # --log: also write the flight as a flight log (mjrotor.logs.fromflight)


def ordinal(n: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``4th``, ``11th``, ``12th``, ``13th``, ``21st``, ``36th``, ``102nd``."""
    suffix = "th" if n % 100 in (11, 12, 13) else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def check_writable_dir(out: Path) -> Path:
    """Create ``out`` if needed and prove a file can be written there; InputError if not."""
    return writable_folder(out)


def check_disk(folder: Path, need: int, fp: FlightPlan) -> None:
    """InputError, with the numbers, when the recording would not fit on the disk of ``folder``."""
    free = shutil.disk_usage(folder).free
    if need > free:
        raise InputError(
            f"--out {folder}: the recording of {fp.kept_samples:,} samples needs about {need / 1024**2:,.0f} MiB, "
            f"the disk has {free / 1024**2:,.0f} MiB free; free some space, keep fewer samples (--record-every) "
            "or give --no-record"
        )


MAX_NAME_BYTES = 200  # a recording's file stem: NAME_MAX is 255 bytes; ".NAME.rrd.mjrotor-XXXXXXXX.part" adds 27


def default_name(options: RunOptions, airframe: Airframe, scenario: str) -> str:
    """``<airframe>_<scenario>``, then what makes this run's recording another flight's: the scene,
    the vehicles (``x4`` or a vehicles file's name), the estimator, the camera, the paper's model
    (``h6_mission_room_4vehicles_ekf_camera_paper``), so that those runs do not overwrite each other."""
    parts = [airframe.name, scenario]
    if options.scene is not None:
        parts.append(Path(options.scene).stem if options.scene.lower().endswith(".xml") else options.scene)
    if isinstance(options.vehicles, str):
        parts.append(Path(options.vehicles).stem)
    elif options.vehicles != 1:
        parts.append(f"{options.vehicles}vehicles")
    if options.estimator != "truth":
        parts.append(options.estimator)
    if options.camera:
        parts.append("camera")
    if options.model != DEFAULT_MODEL:
        parts.append(options.model)
    return "_".join(parts)


def recording_name(options: RunOptions, airframe: Airframe, scenario: str) -> str:
    """File stem of the recording: ``--name`` (an ``.rrd`` suffix dropped) or :func:`default_name`."""
    name = options.name if options.name is not None else default_name(options, airframe, scenario)
    if name.endswith(".rrd"):
        name = name[:-4]
    if not name or name in (".", "..") or "/" in name or os.sep in name or "\0" in name:
        raise InputError(f"--name {excerpt(repr(options.name))}: give a file name without a folder (use --out for "
                         "the folder)")
    size = len(os.fsencode(name))
    if size > MAX_NAME_BYTES:
        raise InputError(
            f"--name {excerpt(repr(options.name))}: {size} bytes, at most {MAX_NAME_BYTES} (a file name: the file "
            "system allows 255 bytes, with room for the .rrd suffix and the temporary file's)"
        )
    return name


def seed_everything(seed: int) -> None:
    """Seed the random generators a scenario might use (Python's and numpy's global ones)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)


TRUE_WORDS, FALSE_WORDS = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


def coerce_param(scenario: str, key: str, default: Any, text: str) -> Any:
    """A ``--param`` text as the type of the parameter's default: bool words, numbers (converted by
    :meth:`~mjrotor.scenarios.Scenario.params`), strings kept as typed; JSON for anything else."""
    if isinstance(default, bool):
        word = text.strip().lower()
        if word in TRUE_WORDS or word in FALSE_WORDS:
            return word in TRUE_WORDS
        raise InputError(f"scenario {scenario!r} parameter {key!r}: expected true or false, got {text!r}")
    if isinstance(default, (int, float, str)):
        return text
    try:
        return json.loads(text)
    except ValueError:
        return text


def scenario_params(options: RunOptions) -> dict[str, Any]:
    """``--param`` values, plus ``--seed`` for scenarios that take a seed parameter."""
    sc = get_scenario(options.scenario)
    params = {
        key: coerce_param(sc.name, key, sc.defaults.get(key), value) if isinstance(value, str) else value
        for key, value in options.params.items()
    }
    if "seed" in sc.defaults and "seed" not in params:
        params["seed"] = options.seed
    sc.params(params)  # unknown keys and bad numbers fail here, before any work
    return params


def open_command(path: Path) -> str:
    p = shlex.quote(str(path))
    return f"rerun {p}   (no display: rerun {p} --web-viewer, or --serve-web)"


def battery_report(result: FlightResult) -> dict[str, Any] | None:
    """The pack at the end of a flight with the battery in the loop (None without it)."""
    pack = result.battery
    if pack is None or not pack.log:
        return None
    bat = result.airframe.battery
    assert bat is not None
    return {
        "used_fraction": float(np.ravel(pack.charge)[0] / bat.capacity),
        "voltage_v": pack.log[-1][3],
        "speed_scale": float(np.ravel(pack.scale)[0]),
        "ended": pack.ended,
        "end_time_s": pack.end_time,
    }


def run_info(options: RunOptions, airframe: Airframe, result: FlightResult) -> dict[str, Any]:
    """The run parameters stored in the recording (and the seed of its id)."""
    meta = result.trajectory.meta
    return {
        "airframe": airframe.name,
        "airframe_source": airframe.source,
        "scenario": result.scenario.name,
        "scenario_description": result.scenario.description,
        "params": result.params,
        "duration_s": flown_duration(result.trajectory),
        "timestep_s": meta.get("timestep"),
        "integrator": meta.get("integrator"),
        "steps": meta.get("n_steps"),
        "seed": options.seed,
        "wind": describe_wind(result.wind),
        "crosscheck": options.crosscheck,
        "model": airframe.model,  # full (aerodynamics) or paper (mjrotor.model.paper)
        "infeasible": list(airframe.infeasible),
        "versions": _versions(),
    }


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {"mjrotor": __version__}  # the declared version, installed or not
    for pkg in ("mujoco", "rerun-sdk", "numpy"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "?"
    return out


CROSSCHECK_SECONDS = 120.0  # a longer flight is cross-checked over its first 120 s (unless asked otherwise)
LONG_RUN_STEPS = 50_000  # flights of more steps than this show a progress bar on stderr


@contextlib.contextmanager
def progress_bar(label: str, airframe: Airframe, options: RunOptions) -> Iterator[Callable[[int, int], None] | None]:
    """A tqdm bar on stderr for a long flight (``None`` for a short one: no bar, no cost)."""
    dt = options.timestep or airframe.simulation.timestep
    duration = options.duration or get_scenario(options.scenario).duration
    if duration / dt < LONG_RUN_STEPS:
        yield None
        return
    with _bar(label, unit="step", unit_scale=True) as report:
        yield report


def _for_the_log(options: RunOptions, airframe: Airframe, period: float) -> Airframe:
    """The airframe flown for ``--log`` (an IMU added when it has none: mjrotor.logs.fromflight),
    once the log's folder is known to be writable."""
    from ..logs.fromflight import with_log_imu

    if options.scene is not None or options.vehicles != 1 or options.spawn is not None:
        raise InputError("--log writes one vehicle's free flight; it does not take --scene, --spawn or --vehicles")
    if options.log.suffix.lower() != ".csv":  # type: ignore[union-attr]
        raise InputError(f"--log {options.log}: expected a file name ending in .csv (the neutral flight-log CSV)")
    writable_folder(options.log.parent)  # type: ignore[union-attr]
    return with_log_imu(airframe, period)


def import_in_background(name: str) -> None:
    """Import module ``name`` on a thread: Rerun's SDK takes a good part of a second to import, and a
    run that records imports it while it flies (from the moment MuJoCo steps: the compiled stepping
    leaves the interpreter to the import, where the flight's set-up before it would share it).
    The recorder's own import then finds it loaded, or waits for it."""
    if name == "rerun":
        quiet_rerun_logs()  # Rerun reads RUST_LOG at its import, which this thread makes the first
    if name not in sys.modules:
        threading.Thread(target=importlib.import_module, args=(name,), daemon=True,
                         name=f"mjrotor-import-{name}").start()


def execute(options: RunOptions, log: Callable[[str], None] = _stderr) -> dict[str, Any]:
    """Fly, cross-check and record one run; return its report (see :func:`mjrotor.performance.figures.report`).

    Raises :class:`~mjrotor.util.errors.AirframeError` / :class:`~mjrotor.util.errors.InputError` for bad
    input (before any simulation where it can be told), and
    :class:`~mjrotor.util.errors.SimulationError` when the flight diverges.
    """
    start = time.perf_counter()
    airframe = with_model(load_airframe(options.airframe, allow_infeasible=options.allow_infeasible), options.model)
    if options.sensors is not None or options.estimator != "truth":
        from ..sensors.presets import with_sensors

        airframe = with_sensors(airframe, options.sensors)
    if options.camera:
        from ..sensors.presets import with_camera

        airframe = with_camera(airframe)
    listed = None  # a vehicles file: every vehicle's airframe and spawn
    if isinstance(options.vehicles, str):
        from ..world.vehicles import load_vehicles

        if options.spawn is not None:
            raise InputError("--spawn and a vehicles file: give each vehicle's spawn in the file")
        if options.sensors is not None or options.estimator != "truth" or options.camera:
            raise InputError("--vehicles FILE.yaml with --sensors, --estimator or --camera: give each airframe "
                             "its sensors in its own file (a vehicle without an airframe flies the command's)")
        listed = load_vehicles(options.vehicles, airframe, options.scene)
        airframe = with_model(listed.airframes[0], options.model)  # the summary's flight lines describe the first
    if options.camera and not options.record:
        raise InputError("--camera renders its frames into the recording, and --no-record keeps none: drop one of them")
    params = scenario_params(options)
    out_path = None
    if options.record:
        name = recording_name(options, airframe, options.scenario)
        out_path = check_writable_dir(options.out) / f"{name}.rrd"
        stale = clean_stale_temporaries(out_path.parent)
        if stale:
            log(f"mjrotor: removed {len(stale)} temporary file(s) that killed runs left in {out_path.parent}")
    flight_s = options.duration or get_scenario(options.scenario).duration
    dt = options.timestep or airframe.simulation.timestep
    fp = plan(get_scenario(options.scenario), airframe.n_rotors, flight_s, dt, options.record_every,
              analytic=options.crosscheck and options.record)
    if out_path is not None:
        check_disk(out_path.parent, fp.kept_samples * recording_bytes(airframe.n_rotors), fp)
    if options.log is not None:
        airframe = _for_the_log(options, airframe, dt * fp.record_every)
    seed_everything(options.seed)
    wind = combine_winds([parse_wind_argument(w, seed=options.seed) for w in options.wind])
    try:
        check_wind([airframe, *(listed.airframes if listed is not None else [])], wind)
    except InputError as exc:
        raise InputError(f"--wind: {str(exc).removeprefix('a wind is given, but ')}") from None
    if airframe.infeasible:
        log(f"mjrotor: warning: {airframe.name} cannot hold a hover ({'; '.join(airframe.infeasible)}); flown anyway "
            "(--allow-infeasible)")
    timings: dict[str, float] = {"setup": time.perf_counter() - start}
    cc_seconds = options.crosscheck_seconds
    if cc_seconds is None and flight_s > CROSSCHECK_SECONDS:
        cc_seconds = CROSSCHECK_SECONDS

    in_world = options.scene is not None or options.vehicles != 1 or options.spawn is not None

    def flying(what: str) -> None:  # everything checked and built: MuJoCo steps next
        log(f"mjrotor: flying {what}, scenario {options.scenario} ...")
        if options.record:
            import_in_background("rerun")

    with progress_bar("flying", airframe, options) as bar:
        common = dict(
            duration=options.duration,
            params=params,
            integrator=options.integrator,
            timestep=options.timestep,
            with_crosscheck=options.crosscheck,
            keep_analytic=options.crosscheck and options.record,
            progress=bar,
            wind=wind,
            record_every=options.record_every,
            crosscheck_seconds=cc_seconds,
            estimator=options.estimator,
            seed=options.seed,
            model=options.model,
        )
        if in_world:
            from ..scenarios.in_world import fly_in_world, formation
            from ..world.scene import default_spawn, parse_spawn

            spawns: list[Any]
            if listed is not None:
                scene, airframes, spawns = listed.scene, listed.airframes, list(listed.spawns)
                names = ", ".join(dict.fromkeys(a.name for a in airframes))
                who = f"{len(airframes)} vehicles ({names}) from {listed.source}"
            else:
                assert isinstance(options.vehicles, int)
                n = options.vehicles
                spawn = parse_spawn(options.spawn) if options.spawn is not None else default_spawn(options.scene)
                scene, airframes, spawns = options.scene, [airframe] * n, formation(n, spawn, airframe)
                who = f"{n} x {airframe.name}" if n > 1 else airframe.name
            where = f" in scene {scene}" if scene else ""
            result = fly_in_world(
                scene, airframes, spawns, options.scenario,
                on_start=lambda: flying(f"{who}{where}"),
                **common,  # type: ignore[arg-type]
            )
        else:
            result = fly(
                airframe,
                options.scenario,
                on_start=lambda: flying(airframe.name),
                **common,  # type: ignore[arg-type]
            )
    traj = result.trajectory
    timings["simulation"] = result.sim_wall_time_s
    analytic = result.analytic
    crosscheck = None
    if result.crosscheck is not None:
        crosscheck = result.crosscheck.as_dict()
        timings["crosscheck"] = result.crosscheck_wall_time_s

    if options.log is not None:
        from ..logs.fromflight import write_flight_log

        pack = result.battery.log if result.battery is not None else None
        written = write_flight_log(options.log, airframe, traj, pack, [f"command: {options.command}"])
        log(f"mjrotor: wrote the flight log {options.log} ({written.n_samples:,} rows; docs/real-flights.md)")
    figures = airframe_figures(airframe)
    notes: list[str] = []
    every = int(traj.meta.get("record_every", 1))
    if every > 1:
        notes.append(f"kept every {ordinal(every)} of {traj.meta['n_steps']:,} steps ({traj.n_samples:,} samples; "
                     "the metrics are over every step)")
    if crosscheck is not None and cc_seconds is not None and crosscheck["seconds"] < flown_duration(traj):
        notes.append(f"cross-checked over the first {crosscheck['seconds']:g} s (--crosscheck-seconds)")
    if options.crosscheck and crosscheck is None and result.world is not None:
        notes.append("no cross-check: the vehicles of this world are of different airframes (the analytic "
                     "model flies one airframe's batch)")

    run_battery = battery_report(result)
    gust = tracking = None
    if result.scenario.closed_loop and result.world is None:
        from ..scenarios.closed_loop import gust_response, tracking_note

        gust = gust_response(airframe, model=options.model)
        tracking = tracking_note(result.metrics, airframe.model, has_aerodynamics(airframe))

    def make_report(recording: str | None) -> dict[str, Any]:
        timings["total"] = time.perf_counter() - start
        data = report(
            airframe=airframe,
            figures=figures,
            scenario=result.scenario.name,
            params=result.params,
            traj=traj,
            crosscheck=crosscheck,
            metrics=result.metrics,
            recording=recording,
            timings=dict(timings),
            run={"seed": options.seed, "wind": describe_wind(result.wind), "battery": run_battery,
                 "estimator": options.estimator},
        )
        data["notes"] = [*data["notes"], *notes]
        data["gust_response"] = gust
        data["tracking_note"] = tracking
        if "camera.time" in traj.streams and airframe.camera is not None:
            cam = airframe.camera
            data["camera"] = {"frames": int(len(traj.streams["camera.time"])), "width": cam.width,
                              "height": cam.height, "rate_hz": cam.rate, "depth": bool(cam.depth),
                              "in_recording": recording is not None}
        reasons = {path: null_reason(path, value) for path, value in nonfinite(
            {"metrics": result.metrics, "crosscheck": crosscheck, "battery": run_battery})}
        if reasons:  # strict JSON: a non-finite figure is null, and says why here
            data["null_reasons"] = reasons
        if result.world is not None:
            w = result.world
            data["events"] = jsonable([{**e.as_dict(), "contact_point_m": [float(x) for x in p]}
                                       for e, p in zip(w.events, w.collision_points, strict=True)])
            data["world"] = jsonable(result.world.describe())
        elif result.events or result.scenario.on_ground:  # a flight on the ground: touch-down, lift-off, crash
            data["events"] = jsonable([e.as_dict() for e in result.events])
        return data

    if out_path is not None:
        from ..recording import record_flight, recording_id_for  # rerun is imported only when recording

        t0 = time.perf_counter()
        info = run_info(options, airframe, result)
        rid = recording_id_for({**info, "name": out_path.name})
        info["command"] = options.command
        in_file = make_report(str(out_path))
        record_flight(
            out_path,
            result,
            analytic=analytic,
            run_info=info,
            summary_text=format_summary(in_file, timings=False),
            recording_id=rid,
        )
        timings["recording"] = time.perf_counter() - t0
    return make_report(None if out_path is None else str(out_path))
