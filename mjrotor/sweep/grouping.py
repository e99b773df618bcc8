"""Which points fly together, and flying a group of them at once.

Every point gets a backend when the grid is expanded (a function of the point alone, so a
resumed or distributed sweep simulates each run exactly as an uninterrupted local one):

* ``batch``: the points of a group share rotor count, motor model, timestep, integrator,
  scenario, parameters and length, and fly as one :class:`mjrotor.physics.engine.BatchSimulator`
  (each vehicle on its own compiled model), assembled as a single flight is
  (:class:`mjrotor.scenarios.assembly.FreeFlight`: each point keeps its own command chain, the
  battery in the loop included, and its own cross-check). A batch gives every vehicle exactly the
  trajectory a batch of one (a single run) gives it, bit for bit, whatever its companions and the
  thread count (tests/test_batch.py: batch against single runs, and 1 against 2 threads, array
  for array), so grouping and chunking are free;
* ``single``: one point at a time, as ``mjrotor run`` flies it (:func:`fly_point`: ``--no-batch``,
  or a group that could not fly together).
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..physics.checks import steps_for
from ..physics.disturbance import NO_DISTURBANCE
from ..physics.engine import BatchSimulator
from ..physics.forcemodel import motor_mode
from ..scenarios.assembly import FlightOptions, FreeFlight
from ..scenarios.flight import FlightResult, fly, plan, world_of
from ..scenarios.in_world import fly_in_world
from ..scenarios.registry import Scenario, ScenarioSetup
from ..types.trajectory import Trajectory
from ..util.errors import MjrotorError, SimulationError
from ..util.jsonable import canonical_json

BACKENDS = ("single", "batch")


def backend_for(
    af: Airframe, scenario: str, closed_loop: bool, duration: float, params: dict
) -> tuple[str, tuple | None]:
    """(backend, batch key) of a point; points with equal keys may share one simulation call."""
    n_steps = steps_for(duration, af.simulation.timestep)
    key = (
        "batch",
        af.n_rotors,
        motor_mode(af),
        af.simulation.ground,
        af.simulation.timestep,
        af.simulation.integrator,
        scenario,
        canonical_json(params),
        n_steps,
        closed_loop,
    )
    return "batch", key


@dataclass
class Flown:
    """The outcome of one point's flight: its result or the error, and its share of sim time."""

    result: FlightResult | None
    error: Exception | None
    sim_time_s: float
    path: str = "single"  # the backend that flew it

    @property
    def trajectory(self) -> Trajectory | None:
        return None if self.result is None else self.result.trajectory

    @property
    def world(self) -> Any:
        """A flight in a scene: its mjrotor.scenarios.in_world.WorldInfo (None: free flight)."""
        return None if self.result is None else self.result.world


@dataclass(frozen=True)
class PointFlight:
    """What a point flies besides its airframe and its built scenario (the run command's options)."""

    scenario: Scenario
    params: dict
    duration: float
    meta: dict
    crosscheck: bool = True
    keep_analytic: bool = False
    estimator: str = "truth"
    seed: int = 0
    scene: str | None = None
    spawn: str | None = None


def fly_point(airframe: Airframe, setup: ScenarioSetup, how: PointFlight, path: str = "single") -> Flown:
    """One point, exactly as ``mjrotor run`` flies it (:func:`mjrotor.scenarios.flight.fly`, or in its
    scene :func:`mjrotor.scenarios.in_world.fly_in_world`): the battery in the loop, the cross-check
    streaming beside it, its sensors and estimator."""
    t0 = time.perf_counter()
    path = "scene" if how.scene is not None else path
    common: dict[str, Any] = dict(duration=how.duration, with_crosscheck=how.crosscheck, params=how.params,
                  keep_analytic=how.keep_analytic and how.crosscheck, estimator=how.estimator, seed=how.seed,
                  meta=how.meta)
    try:
        if how.scene is not None:
            result = fly_in_world(how.scene, [airframe], [how.spawn], how.scenario, setups=[setup], **common)
        else:
            result = fly(airframe, how.scenario, setup=setup, **common)
        return Flown(result, None, time.perf_counter() - t0, path)
    except MjrotorError as exc:
        return Flown(None, exc, time.perf_counter() - t0, path)


def fly_batch_group(airframes: list[Airframe], setups: list[ScenarioSetup], hows: list[PointFlight],
                    nthread: int = 1) -> list[Flown]:
    """Fly points through one :class:`mjrotor.physics.engine.BatchSimulator`, as the single path
    flies each (:func:`mjrotor.scenarios.assembly.FreeFlight`, one command chain per point).

    Points are sub-grouped by disturbance, wind and start time (a batch shares them). If the batch
    raises (one vehicle diverged), every point is flown again alone, so each gets its own result
    or error; a vehicle's result does not depend on its batch companions.
    """
    out: list[Flown | None] = [None] * len(airframes)
    for members in _subgroups(airframes, setups, [h.duration for h in hows]).values():
        try:
            flown = _batch(airframes, setups, hows, members, nthread)
        except MjrotorError:
            flown = [fly_point(airframes[i], setups[i], hows[i]) for i in members]
        for i, f in zip(members, flown, strict=True):
            out[i] = f
    assert all(f is not None for f in out)
    return out  # type: ignore[return-value]


def _subgroups(airframes: list[Airframe], setups: list[ScenarioSetup], durations: list[float]) -> dict[Any, list[int]]:
    groups: dict[Any, list[int]] = {}
    for i, (af, setup, dur) in enumerate(zip(airframes, setups, durations, strict=True)):
        dt = af.simulation.timestep
        n = steps_for(dur, dt)
        dist = setup.disturbance or NO_DISTURBANCE
        sig = b"" if dist.is_zero else dist.sample(setup.initial.time + np.arange(n) * dt).tobytes()
        air = b"" if setup.wind is None else setup.wind.stage_samples(setup.initial.time, dt, n).tobytes()
        key = (hashlib.sha256(sig).hexdigest(), hashlib.sha256(air).hexdigest(), float(setup.initial.time), n)
        groups.setdefault(key, []).append(i)
    return groups


def _batch(airframes, setups, hows, members: list[int], nthread: int) -> list[Flown]:
    afs = [airframes[i] for i in members]
    sts = [setups[i] for i in members]
    how = hows[members[0]]
    sc, dur = how.scenario, how.duration
    sim = BatchSimulator(afs, nthread=nthread, ground=world_of(afs[0], sc))
    fp = plan(sc, afs[0].n_rotors, dur, sim.dt, None)
    if fp.thinned or any(h.estimator != "truth" or h.keep_analytic for h in (hows[i] for i in members)):
        raise SimulationError("flown one by one")  # thinned flights, estimators and recordings fly singly
    opts = FlightOptions(crosscheck=how.crosscheck, meta=how.meta)
    t0 = time.perf_counter()
    flown = FreeFlight(sim, afs, sts, sc, how.params, dur, opts).fly()
    share = (time.perf_counter() - t0) / len(members)
    out = []
    for j, i in enumerate(members):
        traj = flown.trajectory.vehicle(j)
        traj.meta.pop("vehicle", None)
        traj.meta.pop("n_vehicles", None)
        traj.meta.update(hows[i].meta)
        traj.meta["airframe"] = airframes[i].name
        traj.streams.update(flown.streams[j])
        setup = setups[i]
        events = [e for e in flown.events if e.vehicle == j]
        setup.info["contact_events"] = events
        metrics = sc.metrics(airframes[i], traj, setup, how.params) if sc.metrics else {}
        cc = flown.check.result(j) if flown.check is not None else None
        result = FlightResult(airframes[i], sc, how.params, setup, traj, cc, metrics, share, share, None,
                              flown.crosscheck_s / len(members), setup.wind, flown.packs[j], events, flown.ended_at)
        out.append(Flown(result, None, share, "batch"))
    return out
