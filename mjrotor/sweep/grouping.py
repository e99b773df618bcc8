"""Which points fly together, and flying a group of them at once.

Every point gets a backend when the grid is expanded (a function of the point alone, so a
resumed or distributed sweep simulates each run exactly as an uninterrupted local one):

* ``rollout``: open loop, and nothing applied per step depends on the state (rotor inertia
  J_TP = 0, no body drag): :class:`mjrotor.physics.simulator.Simulator` would make one ``mujoco.rollout`` call
  for it; a group makes one call for all its models (``nthread`` threads). Same C code, same
  states, bit for bit. Key: rotor count, motor lag, number of steps.
* ``batch``: open loop with per-step state-dependent terms (gyroscopic torque, drag), and closed
  loop: :class:`mjrotor.physics.batch.BatchSimulator` (``mujoco.batch``), the points of a group sharing
  rotor count, model layout, timestep, integrator, scenario and parameters (its disturbance is
  shared); closed-loop points each keep their own controller (:class:`mjrotor.physics.batch.GroupedPolicy`).
  A group's results do not depend on which other points share it (tested), so chunking is free.
* ``single``: one point at a time, as :func:`mjrotor.scenarios.flight.fly` flies it (``--no-batch``, or a
  group that could not fly together).
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from ..model.airframe import Airframe
from ..physics.batch import BatchSimulator, GroupedPolicy
from ..physics.commands import HeldCommands
from ..physics.disturbance import NO_DISTURBANCE
from ..physics.simulator import BAD_WARNINGS, CONTROL_SPEC, STATE_SPEC, Simulator, steps_for
from ..physics.state import VehicleState
from ..physics.trajectory import Trajectory
from ..scenarios.registry import ScenarioSetup
from ..util.errors import MjrotorError
from ..util.jsonable import canonical_json

BACKENDS = ("single", "rollout", "batch")


def needs_step_forces(af: Airframe) -> bool:
    """True when a force applied each step depends on the state (Simulator.needs_step_loop)."""
    return bool(np.any(af.rotor_momentum_matrix)) or af.drag.active


def backend_for(
    af: Airframe, scenario: str, closed_loop: bool, duration: float, params: dict
) -> tuple[str, tuple | None]:
    """(backend, batch key) of a point; points with equal keys may share one simulation call."""
    lag = bool(np.any(af.time_constants > 0))
    n_steps = steps_for(duration, af.simulation.timestep)
    if not closed_loop and not needs_step_forces(af):
        return "rollout", ("rollout", af.n_rotors, lag, n_steps)
    key = (
        "batch",
        af.n_rotors,
        lag,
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


def fly_rollout_group(
    airframes: list[Airframe], setups: list[ScenarioSetup], durations: list[float], metas: list[dict], nthread: int = 1
) -> list[Flown]:
    """Fly open-loop points with one ``mujoco.rollout`` call over their models.

    Produces exactly the trajectories :meth:`Simulator.run` would (it makes the same rollout for
    one model). A point whose states look wrong (non-finite, out of bounds) is flown again by
    the Simulator itself, which raises its usual :class:`SimulationError`.
    """
    built: dict[int, Simulator] = {}  # one model per distinct airframe
    for af in airframes:
        if id(af) not in built:
            built[id(af)] = Simulator(af)
    sims = [built[id(af)] for af in airframes]
    n_steps = {steps_for(dur, sim.dt) for dur, sim in zip(durations, sims, strict=True)}
    if len(n_steps) != 1:
        raise ValueError("a rollout group needs one number of steps")
    n = n_steps.pop()
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    inits, firsts, ctrls, dists = [], [], [], []
    for sim, setup in zip(sims, setups, strict=True):
        if not isinstance(setup.commands, HeldCommands):
            raise ValueError("a rollout group flies open-loop commands only")
        sim.set_state(setup.initial)
        init = np.empty(mujoco.mj_stateSize(sim.model, full))
        mujoco.mj_getState(sim.model, sim.data, init, full)
        first = np.empty(sim.nstate)
        mujoco.mj_getState(sim.model, sim.data, first, STATE_SPEC)
        ctrl = np.clip(setup.commands.per_step(n, sim.dt), 0.0, sim.omega2_max)
        disturbance = setup.disturbance or NO_DISTURBANCE
        times = setup.initial.time + np.arange(n) * sim.dt
        dist = disturbance.sample(times) if not disturbance.is_zero else np.zeros((n, 6))
        inits.append(init)
        firsts.append(first)
        ctrls.append(ctrl)
        dists.append(dist)
    controls = np.stack([np.concatenate([c, d], axis=1) for c, d in zip(ctrls, dists, strict=True)])
    datas = [mujoco.MjData(sims[0].model) for _ in range(max(1, nthread))]
    t0 = time.perf_counter()
    out, _ = rollout.rollout([s.model for s in sims], datas, np.stack(inits), controls, control_spec=CONTROL_SPEC)
    share = (time.perf_counter() - t0) / len(sims)
    warned = any(d.warning[w].number > 0 for d in datas for w in BAD_WARNINGS)
    results = []
    for i, sim in enumerate(sims):
        states = np.concatenate([firsts[i][None], out[i][:, : sim.nstate]], axis=0)
        if warned or not _plausible(states, sim):
            results.append(_fly_single(sim, setups[i], durations[i], metas[i]))
            continue
        traj = sim.trajectory_from_states(states, ctrls[i], dists[i], 1, metas[i])
        results.append(Flown(traj, None, share, "rollout"))
    return results


def _plausible(states: np.ndarray, sim: Simulator) -> bool:
    """Finite, inside the bounds, time increasing: else the Simulator's checks decide."""
    if not np.all(np.isfinite(states)) or np.any(np.diff(states[:, 0]) <= 0):
        return False
    b = sim.bounds
    return bool(
        np.abs(states[:, 1:4]).max() <= b.position_m
        and np.linalg.norm(states[:, 8:11], axis=1).max() <= b.speed_m_s
        and np.linalg.norm(states[:, 11:14], axis=1).max() <= b.rate_rad_s
    )


def _fly_single(sim: Simulator, setup: ScenarioSetup, duration: float, meta: dict, path: str = "rollout") -> Flown:
    """One point by :meth:`Simulator.run` (for a rollout point: the same single rollout)."""
    t0 = time.perf_counter()
    try:
        traj = sim.run(setup.commands, duration, setup.initial, setup.disturbance, meta=meta)
        return Flown(traj, None, time.perf_counter() - t0, path)
    except MjrotorError as exc:
        return Flown(None, exc, time.perf_counter() - t0, path)


def fly_batch_group(
    airframes: list[Airframe], setups: list[ScenarioSetup], durations: list[float], metas: list[dict], nthread: int = 1
) -> list[Flown]:
    """Fly open-loop points through :class:`mjrotor.physics.batch.BatchSimulator`.

    Points are sub-grouped by disturbance and start time (a batch shares them). If the batch
    raises (one vehicle diverged), every point is flown again in a batch of one, so each gets
    its own result or error; a vehicle's result does not depend on its batch companions.
    """
    out: list[Flown | None] = [None] * len(airframes)
    for members in _subgroups(airframes, setups, durations).values():
        try:
            flown = _batch(airframes, setups, durations, metas, members, nthread)
        except MjrotorError:
            flown = []
            for i in members:
                try:
                    flown.extend(_batch(airframes, setups, durations, metas, [i], nthread))
                except MjrotorError:  # the Simulator's own checks say when and how it diverged
                    flown.append(_fly_single(Simulator(airframes[i]), setups[i], durations[i], metas[i], "single"))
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
        key = (hashlib.sha256(sig).hexdigest(), float(setup.initial.time), n)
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
    bt = sim.run(commands, durations[members[0]], initial, sts[0].disturbance, meta=metas[members[0]])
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
