"""Fly a scenario: build it, run MuJoCo, cross-check against the analytic model, compute metrics.

This is the one function the command line, the recorder and the sweeps call::

    result = fly(load_airframe("h6"), "climb_max")
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from ..control.battery import BatteryInLoop, BatteryState
from ..estimation import ESTIMATORS, EstimatedPolicy, make_estimator
from ..estimation.errors import estimation_errors
from ..model.airframe import Airframe
from ..physics.commands import HeldCommands
from ..physics.crosscheck import CrossCheck, StreamingCrossCheck
from ..physics.engine import Simulator
from ..physics.trajectory import Trajectory
from ..physics.wind import Wind
from ..sensors import SensorSuite
from ..util.errors import InputError
from .registry import Scenario, ScenarioSetup, get_scenario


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
    estimator: str = "truth"  # what the controller flew on (mjrotor.estimation)


class _Timed:
    """An engine observer that times another (the cross-check's share of a run's wall time)."""

    def __init__(self, observer: StreamingCrossCheck) -> None:
        self.observer, self.seconds = observer, 0.0

    def on_chunk(self, chunk) -> None:
        t0 = time.perf_counter()
        self.observer.on_chunk(chunk)
        self.seconds += time.perf_counter() - t0


def fly(
    airframe: Airframe,
    scenario: str | Scenario,
    *,
    duration: float | None = None,
    params: dict | None = None,
    integrator: str | None = None,
    timestep: float | None = None,
    with_crosscheck: bool = True,
    simulator: Simulator | None = None,
    progress=None,
    wind: Wind | None = None,
    record_every: int = 1,
    crosscheck_seconds: float | None = None,
    keep_analytic: bool = False,
    battery: bool = True,
    on_start: Callable[[], None] | None = None,
    estimator: str = "truth",
    seed: int = 0,
) -> FlightResult:
    """Build ``scenario`` for ``airframe``, fly it in MuJoCo and compute its metrics.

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
    ``trajectory.streams``, the estimation errors in the metrics."""
    start = time.perf_counter()
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    p = sc.params(params)
    dur = sc.duration if duration is None else duration
    sim = simulator or Simulator(airframe, integrator=integrator, timestep=timestep)
    setup = sc.build(airframe, p, dur)
    if estimator not in ESTIMATORS:
        raise InputError(f"unknown estimator {estimator!r}; expected one of {', '.join(ESTIMATORS)}")
    if estimator != "truth" and isinstance(setup.commands, HeldCommands):
        raise InputError(f"--estimator {estimator}: {sc.name} is open loop; an estimator needs a closed-loop scenario")
    if estimator != "truth" and airframe.sensors is None:
        raise InputError(f"{airframe.source}: --estimator {estimator} needs sensors: add a 'sensors:' section "
                         "or choose a sensor set (--sensors mocap|gps)")
    if on_start is not None:
        on_start()
    air = wind if wind is not None else setup.wind
    commands = setup.commands
    observers: list = []
    suite = onboard = None
    if airframe.sensors is not None and airframe.sensors.kinds():
        suite = SensorSuite(airframe, sim.model, sim.dt, seed=seed)
        observers.append(suite)
        if estimator != "truth" and not isinstance(commands, HeldCommands):
            onboard = EstimatedPolicy(commands, suite, make_estimator(estimator, airframe, setup.initial))
            commands = onboard
    pack = None
    if battery and not isinstance(commands, HeldCommands) and airframe.battery is not None and airframe.power:
        commands = BatteryInLoop(commands, airframe)
        pack = commands.state
    check = None
    if with_crosscheck:
        check = StreamingCrossCheck(
            sim, setup.initial, record_every=record_every if keep_analytic else None, max_seconds=crosscheck_seconds
        )
        timed = _Timed(check)
        observers.append(timed)
    t0 = time.perf_counter()
    traj = sim.run(
        commands, dur, setup.initial, setup.disturbance, record_every=record_every,
        meta={"scenario": sc.name, "params": p}, progress=progress, wind=air, observers=observers,
    )
    sim_time = time.perf_counter() - t0
    cc_time = timed.seconds if check is not None else 0.0
    cc = check.result() if check is not None else None
    analytic = check.analytic_trajectory() if check is not None and keep_analytic else None
    if suite is not None:
        traj.streams.update(suite.streams())
    if onboard is not None:
        traj.streams.update(onboard.streams())
    metrics = sc.metrics(airframe, traj, setup, p) if sc.metrics else {}
    if onboard is not None:
        metrics.update(estimation_errors(traj))
    return FlightResult(
        airframe, sc, p, setup, traj, cc, metrics, time.perf_counter() - start, sim_time - cc_time, analytic, cc_time,
        air, pack, estimator,
    )
