"""Fly a scenario: build it, run MuJoCo, cross-check against the analytic model, compute metrics.

This is the one function the command line, the recorder and the sweeps call::

    result = fly(load_airframe("h6"), "climb_max")
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

from ..control.battery import BatteryState
from ..estimation import ESTIMATORS
from ..estimation.errors import estimation_errors
from ..model.airframe import Airframe
from ..model.paper import with_model
from ..physics.checks import steps_for
from ..physics.contacts import ContactEvent
from ..physics.crosscheck import CrossCheck
from ..physics.engine import Simulator
from ..physics.wind import Wind
from ..sensors.camera import check_frame_memory, frame_bytes, frame_rate
from ..sensors.suite import stream_bytes
from ..types.commands import HeldCommands
from ..types.trajectory import Trajectory
from ..util.errors import InputError
from .assembly import FlightOptions, FreeFlight
from .everystep import EveryStepMetrics
from .registry import Scenario, ScenarioSetup, get_scenario

GROUND_Z = 0.0  # m: the world's ground plane, for the scenarios that fly on the ground


@dataclass
class FlightResult:
    airframe: Airframe
    scenario: Scenario
    params: dict
    setup: ScenarioSetup
    trajectory: Trajectory
    crosscheck: CrossCheck | None
    metrics: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    sim_wall_time_s: float = 0.0
    analytic: Trajectory | None = None  # the analytic model at the trajectory's samples (with the cross-check)
    crosscheck_wall_time_s: float = 0.0
    wind: Wind | None = None
    battery: BatteryState | None = None  # the pack at the end, when the battery was in the loop
    events: list[ContactEvent] = field(default_factory=list)  # touch-down, lift-off, collisions, crash
    ended_at: float | None = None  # s: the time a crash ended the flight (None: it flew its duration)
    world: Any = None  # a flight in a world (a scene, many vehicles): scenarios.in_world.WorldInfo
    estimator: str = "truth"  # what the controller flew on (mjrotor.estimation)

    @property
    def crash(self) -> ContactEvent | None:
        return next((e for e in self.events if e.kind == "crash"), None)


def world_of(airframe: Airframe, scenario: Scenario) -> float | None:
    """The ground height of the world ``scenario`` flies in: the ground (z = 0, contacts) for a
    scenario on the ground when the airframe's ``simulation.ground`` is true, else None (free
    flight: the scenarios that start and stay in the air, the paper's analyses)."""
    return GROUND_Z if scenario.on_ground and airframe.simulation.ground else None


FULL_RATE_STEPS = 100_000  # a flight up to this many steps keeps every step; a longer one every k-th (see plan)
RUN_MEMORY_LIMIT = 2 * 1024**3  # bytes the kept samples of one run may take (MJROTOR_MAX_RUN_MEMORY overrides)


def sample_bytes(n_rotors: int, analytic: bool = False) -> int:
    """Memory one kept sample of a run takes, an upper estimate: the trajectory's arrays
    (35 + 2N columns), the engine's state rows and commands while flying (about 20 + 2N) and
    the copies made when they are joined; with the analytic model's samples (the recording's
    cross-check) about twice that."""
    return 3 * 8 * (55 + 4 * n_rotors) * (2 if analytic else 1)


def recording_bytes(n_rotors: int) -> int:
    """Disk one kept sample takes in a ``.rrd`` recording, an upper estimate (measured: 519 B for six
    rotors without the cross-check, ``mjrotor run h6 --duration 8`` less ``--duration 2``)."""
    return 8 * (60 + 6 * n_rotors)


@dataclass(frozen=True)
class FlightPlan:
    """What a flight will take, worked out before anything is flown."""

    n_steps: int
    record_every: int
    kept_samples: int
    memory_bytes: int  # the kept samples' estimate (sample_bytes)

    @property
    def thinned(self) -> bool:
        return self.record_every > 1


def _memory_limit() -> int:

    from ..util.envlimit import env_limit

    limit = env_limit("MJROTOR_MAX_RUN_MEMORY", RUN_MEMORY_LIMIT)  # a whole number of bytes >= 1, else one line
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    limit = min(limit, int(line.split()[1]) * 1024 * 8 // 10)
    except (OSError, ValueError, IndexError):
        pass
    return limit


def _gib(n: float) -> str:
    return f"{n / 1024**3:.3g} GiB" if n >= 1024**3 else f"{n / 1024**2:.3g} MiB"


def plan(sc: Scenario, n_rotors: int, duration: float, dt: float, record_every: int | None = None,
         analytic: bool = False) -> FlightPlan:
    """The steps of a flight, the samples it keeps and their memory; InputError (with the numbers)
    for a flight beyond the limits, before anything is built or flown.

    ``record_every`` None picks it: every step up to :data:`FULL_RATE_STEPS` steps, beyond that the
    fewest samples that keep at most that many (``ceil(n_steps / FULL_RATE_STEPS)``), for a scenario
    whose metrics are exact from a thinned flight (``Scenario.every_step``); one that needs every
    step keeps every step."""
    n_steps = steps_for(duration, dt)
    if record_every is None:
        thin = sc.every_step is not None and n_steps > FULL_RATE_STEPS
        every = -(-n_steps // FULL_RATE_STEPS) if thin else 1
    else:
        every = record_every
        if not (isinstance(every, int) and not isinstance(every, bool) and every >= 1):
            raise InputError(f"record_every must be a whole number >= 1, got {record_every!r}")
        if every > 1 and sc.every_step is None:
            raise InputError(f"scenario {sc.name!r} computes its metrics from every step: record_every must be 1, "
                             f"got {every}")
    kept = n_steps // every + 2
    memory = kept * sample_bytes(n_rotors, analytic)
    limit = _memory_limit()
    if memory > limit:
        raise InputError(
            f"a flight of {duration:g} s at a timestep of {dt:g} s is {n_steps:,} steps; keeping {kept:,} samples "
            f"(every {every} step{'s' if every > 1 else ''}) takes about {_gib(memory)}, more than the "
            f"{_gib(limit)} a run may use (MJROTOR_MAX_RUN_MEMORY); "
            + ("shorten the duration" if sc.every_step is None else "keep fewer samples (--record-every)")
        )
    return FlightPlan(n_steps, every, kept, memory)


ESTIMATE_ROW_BYTES = 14 * 8  # time, position, velocity, quaternion, body rates per control tick


def check_onboard_memory(airframes: Sequence[Airframe], fp: FlightPlan, duration: float, estimator: str,
                         control_rate: float) -> None:
    """InputError, with the numbers, when the flight's kept samples and its vehicles' sensor
    records, estimates and camera frames would not fit in the memory a run may use."""
    onboard = 0
    for a in airframes:
        onboard += stream_bytes(a, duration) + int(duration * frame_rate(a) + 1) * frame_bytes(a)
        if estimator != "truth":
            onboard += int(duration * control_rate + 1) * ESTIMATE_ROW_BYTES
    limit = _memory_limit()
    if onboard and fp.memory_bytes + onboard > limit:
        raise InputError(
            f"a flight of {duration:g} s keeps {_gib(fp.memory_bytes)} of samples and {_gib(onboard)} of sensor "
            f"records, estimates and camera frames, more than the {_gib(limit)} a run may use "
            "(MJROTOR_MAX_RUN_MEMORY); shorten the duration or lower the sensors' and the camera's rates"
        )


def check_estimator(estimator: str, sc: Scenario, setup: ScenarioSetup, airframes: Sequence[Airframe]) -> None:
    """InputError when ``estimator`` cannot fly this scenario with these airframes."""
    if estimator not in ESTIMATORS:
        raise InputError(f"unknown estimator {estimator!r}; expected one of {', '.join(ESTIMATORS)}")
    if estimator == "truth":
        return
    if isinstance(setup.commands, HeldCommands):
        raise InputError(f"--estimator {estimator}: {sc.name} is open loop; an estimator needs a closed-loop scenario")
    for a in airframes:
        if a.sensors is None or not a.sensors.kinds():
            raise InputError(f"{a.source}: --estimator {estimator} needs sensors: add a 'sensors:' section "
                             "or choose a sensor set (--sensors mocap|gps)")


def fly(
    airframe: Airframe,
    scenario: str | Scenario,
    *,
    duration: float | None = None,
    with_crosscheck: bool = True,
    params: dict | None = None,
    setup: ScenarioSetup | None = None,
    simulator: Simulator | None = None,
    integrator: str | None = None,
    timestep: float | None = None,
    record_every: int | None = None,
    model: str | None = None,
    **options: Any,
) -> FlightResult:
    """Build ``scenario`` for ``airframe`` (or fly ``setup``, one built already: a sweep point's),
    fly it in MuJoCo and compute its metrics.

    ``model`` ``"paper"`` flies the paper's idealised model (no rotor aerodynamics, body drag or
    ground effect), ``"full"`` (or None, the default) the airframe's own aerodynamics
    (:mod:`mjrotor.model.paper`); a ``wind`` that would not act on the airframe is refused.

    With ``with_crosscheck`` the analytic model flies beside it on the same inputs (a streaming
    observer: nothing extra is kept) over the first ``crosscheck_seconds`` (all of it by default);
    ``keep_analytic`` keeps its states at the trajectory's samples (for the recording). ``wind``
    overrides the scenario's own. A closed-loop flight of an airframe with ``battery`` and ``power``
    flies with the battery in the loop (its voltage sag caps w_max; ``battery=False`` turns it off);
    open-loop commands are flown as given. ``on_start()`` is called once the scenario is built and
    its parameters have been checked, just before MuJoCo steps (the command line says "flying"
    there, so that a bad parameter is reported before anything is announced).

    An airframe with a ``sensors:`` section flies with its sensors sampled (``seed`` seeds their
    noise); ``estimator`` (``ekf``, ``complementary``; default ``truth``) flies a closed-loop
    controller on that estimator's estimate. The samples and the estimate land in
    ``trajectory.streams``, the estimation errors in the metrics. The options are
    :class:`~mjrotor.scenarios.assembly.FlightOptions`' (``progress`` too); the flight is assembled
    by :mod:`mjrotor.scenarios.assembly`, as a sweep's points are."""
    start = time.perf_counter()
    if model is not None:
        airframe = with_model(airframe, model)
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    p = sc.params(params)
    dur = sc.duration if duration is None else duration
    opts = flight_options(with_crosscheck, options)
    setup = setup if setup is not None else sc.build(airframe, p, dur)  # its inputs checked before anything compiles
    sim = simulator or Simulator(airframe, integrator=integrator, timestep=timestep, ground=world_of(airframe, sc))
    fp = plan(sc, airframe.n_rotors, dur, sim.dt, record_every, analytic=opts.crosscheck and opts.keep_analytic)
    opts.record_every = fp.record_every
    if setup.info.get("needs_ground") and not sim.contacts:
        why = (f"the airframe {airframe.name!r} sets simulation.ground: false" if not airframe.simulation.ground
               else "the simulator given has no ground with contacts: Simulator(airframe, ground=0.0)")
        raise InputError(f"scenario {sc.name!r} starts on the ground: it needs a world with the ground ({why})")
    check_estimator(opts.estimator, sc, setup, [airframe])
    check_frame_memory(airframe, dur)
    check_onboard_memory([airframe], fp, dur, opts.estimator, 1.0 / getattr(setup.commands, "period", sim.dt))
    exact = None
    if fp.thinned and sc.metrics is not None:
        assert sc.every_step is not None
        metric_fn = sc.metrics
        exact = EveryStepMetrics(sc.every_step(airframe, setup, p), lambda t: metric_fn(airframe, t, setup, p))
    flown = FreeFlight(sim, [airframe], [setup], sc, p, dur, opts, every_step=exact).fly()
    traj = flown.trajectory
    traj.streams.update(flown.streams[0])
    if airframe.camera is not None:
        traj.meta["camera_render_s"] = flown.camera_render_s
    setup.info["contact_events"] = flown.events
    if exact is not None:
        metrics = exact.result(traj)
    else:
        metrics = sc.metrics(airframe, traj, setup, p) if sc.metrics else {}
    if flown.estimated[0]:
        metrics.update(estimation_errors(traj))
    return FlightResult(
        airframe, sc, p, setup, traj, flown.crosscheck, metrics, time.perf_counter() - start, flown.sim_s,
        flown.analytic, flown.crosscheck_s, opts.wind if opts.wind is not None else setup.wind, flown.packs[0],
        flown.events, flown.ended_at, estimator=opts.estimator,
    )


def flight_options(crosscheck: bool, options: dict[str, Any]) -> FlightOptions:
    """:class:`FlightOptions` of keyword arguments (an unknown one is a TypeError, as a call's)."""
    known = {f.name for f in fields(FlightOptions)} - {"crosscheck", "record_every"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise TypeError(f"fly() got an unexpected keyword argument {unknown[0]!r}")
    return FlightOptions(crosscheck=crosscheck, **options)
