"""Fly a scenario: build it, run MuJoCo, cross-check against the analytic model, compute metrics.

This is the one function the command line, the recorder and the sweeps call::

    result = fly(load_airframe("h6"), "climb_max")
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from ..model.airframe import Airframe
from ..physics.crosscheck import CrossCheck, crosscheck
from ..physics.simulator import Simulator
from ..physics.trajectory import Trajectory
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
    on_start: Callable[[], None] | None = None,
) -> FlightResult:
    """Fly ``scenario`` on ``airframe``. ``on_start()`` is called once the scenario is built and
    its parameters have been checked, just before MuJoCo steps (the command line says "flying"
    there, so that a bad parameter is reported before anything is announced)."""
    start = time.perf_counter()
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    p = sc.params(params)
    dur = sc.duration if duration is None else duration
    sim = simulator or Simulator(airframe, integrator=integrator, timestep=timestep)
    setup = sc.build(airframe, p, dur)
    if on_start is not None:
        on_start()
    t0 = time.perf_counter()
    traj = sim.run(setup.commands, dur, setup.initial, setup.disturbance, meta={"scenario": sc.name, "params": p},
                   progress=progress)
    sim_time = time.perf_counter() - t0
    cc = crosscheck(airframe, traj) if with_crosscheck else None
    metrics = sc.metrics(airframe, traj, setup, p) if sc.metrics else {}
    return FlightResult(airframe, sc, p, setup, traj, cc, metrics, time.perf_counter() - start, sim_time)
