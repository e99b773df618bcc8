"""Which points fly together, and flying a group of them at once.

Every point gets a backend when the grid is expanded (a function of the point alone, so a
resumed or distributed sweep simulates each run exactly as an uninterrupted local one):

* ``batch``: the points of a group share rotor count, motor model, timestep, integrator,
  scenario, parameters and length, and fly as one :class:`mjrotor.physics.engine.BatchSimulator`
  (``mujoco.batch``, each vehicle on its own compiled model); closed-loop points each keep their
  own controller (:class:`mjrotor.types.commands.GroupedPolicy`). A batch gives every vehicle
  exactly the trajectory a batch of one (a single run) gives it, bit for bit, whatever its
  companions and the thread count (tests/test_batch.py: batch against single runs, and 1 against
  2 threads, array for array), so grouping and chunking are free;
* ``single``: one point at a time, as :func:`mjrotor.scenarios.flight.fly` flies it (``--no-batch``, or a
  group that could not fly together).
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
from ..physics.engine import BatchSimulator, Simulator
from ..physics.forcemodel import motor_mode
from ..scenarios.registry import ScenarioSetup
from ..types.commands import GroupedPolicy, HeldCommands
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.errors import MjrotorError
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
    """The outcome of one point's flight: a trajectory or the error, and its share of sim time."""

    trajectory: Trajectory | None
    error: Exception | None
    sim_time_s: float
    path: str = "single"  # the backend that flew it
    world: Any = None  # a flight in a scene: its mjrotor.scenarios.in_world.SetupFlight


def _fly_single(airframe: Airframe, setup: ScenarioSetup, duration: float, meta: dict, path: str = "single") -> Flown:
    """One point by :meth:`Simulator.run`."""
    t0 = time.perf_counter()
    try:
        traj = Simulator(airframe).run(setup.commands, duration, setup.initial, setup.disturbance, meta=meta,
                                       wind=setup.wind)
        return Flown(traj, None, time.perf_counter() - t0, path)
    except MjrotorError as exc:
        return Flown(None, exc, time.perf_counter() - t0, path)


def fly_batch_group(
    airframes: list[Airframe], setups: list[ScenarioSetup], durations: list[float], metas: list[dict], nthread: int = 1
) -> list[Flown]:
    """Fly points through :class:`mjrotor.physics.engine.BatchSimulator`.

    Points are sub-grouped by disturbance, wind and start time (a batch shares them). If the batch
    raises (one vehicle diverged), every point is flown again alone, so each gets its own result
    or error; a vehicle's result does not depend on its batch companions.
    """
    out: list[Flown | None] = [None] * len(airframes)
    for members in _subgroups(airframes, setups, durations).values():
        try:
            flown = _batch(airframes, setups, durations, metas, members, nthread)
        except MjrotorError:
            flown = [_fly_single(airframes[i], setups[i], durations[i], metas[i]) for i in members]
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


def _batch(airframes, setups, durations, metas, members: list[int], nthread: int) -> list[Flown]:
    afs = [airframes[i] for i in members]
    sts = [setups[i] for i in members]
    sim = BatchSimulator(afs, nthread=nthread)
    n = steps_for(durations[members[0]], sim.dt)
    held = [isinstance(s.commands, HeldCommands) for s in sts]
    commands: np.ndarray | GroupedPolicy
    if all(held):
        commands = np.stack([s.commands.per_step(n, sim.dt) for s in sts])
    elif not any(held):  # closed loop: each point's own controller drives its own vehicle
        commands = GroupedPolicy([s.commands for s in sts], [[j] for j in range(len(sts))], len(sts),
                                 afs[0].n_rotors)
    else:
        raise ValueError("a batch group flies either open-loop commands or policies, not both")
    initial = VehicleState(
        np.stack([s.initial.position for s in sts]),
        np.stack([s.initial.quaternion for s in sts]),
        np.stack([s.initial.velocity for s in sts]),
        np.stack([s.initial.omega_body for s in sts]),
        np.stack([s.initial.rotor_omega2 for s in sts]),
        float(sts[0].initial.time),
    )
    t0 = time.perf_counter()
    bt = sim.run(commands, durations[members[0]], initial, sts[0].disturbance, meta=metas[members[0]],
                 wind=sts[0].wind)
    share = (time.perf_counter() - t0) / len(members)
    flown = []
    for j, i in enumerate(members):
        traj = bt.vehicle(j)
        traj.meta.pop("vehicle", None)
        traj.meta.pop("n_vehicles", None)
        traj.meta.update(metas[i])
        traj.meta["airframe"] = airframes[i].name
        flown.append(Flown(traj, None, share, "batch"))
    return flown
