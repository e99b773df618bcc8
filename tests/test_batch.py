"""Batched simulation: B vehicles in one mujoco.batch give the trajectories of B single runs."""

import copy

import numpy as np
import pytest

import mjrotor
from mjrotor.physics.disturbance import Disturbance
from mjrotor.physics.engine import BatchSimulator, Simulator
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.errors import InputError


def varied(name: str, n: int) -> list:
    base = mjrotor.load_airframe(name)
    out = []
    for i in range(n):
        spec = copy.deepcopy(base.spec)
        spec["mass"] = base.mass * (0.9 + 0.05 * i)
        spec["inertia"] = [x * (1.0 + 0.1 * i) for x in np.diag(base.inertia)]
        spec["propulsion"]["omega_max"] = base.omega_max[0] * (1.0 + 0.02 * i)
        out.append(mjrotor.parse_airframe(spec, source=f"<{name} variant {i}>"))
    return out


@pytest.mark.parametrize("name", ["x4", "hex_tilted", "x8"])
def test_batch_equals_single_runs(name):
    afs = varied(name, 4)
    B, N = len(afs), afs[0].n_rotors
    rng = np.random.default_rng(5)
    hover = mjrotor.hover_allocation(afs[0]).omega2
    cmds = hover * rng.uniform(0.8, 1.2, size=(B, 600, N))
    init = VehicleState(rng.normal(size=(B, 3)), np.tile([1.0, 0, 0, 0], (B, 1)), rng.normal(size=(B, 3)),
                        rng.normal(size=(B, 3)), np.tile(hover, (B, 1)))
    gust = Disturbance(force=(0.5, -0.2, 0.1), torque=(0.001, 0.0, -0.002), profile="gust", start=0.1, duration=0.3)
    batch = BatchSimulator(afs).run(cmds, 0.6, init, gust)
    for i, af in enumerate(afs):
        one = VehicleState(init.position[i], init.quaternion[i], init.velocity[i], init.omega_body[i],
                           init.rotor_omega2[i])
        single = Simulator(af).run(HeldCommands(cmds[i], 0.001), 0.6, one, gust)
        mine = batch.vehicle(i)
        assert np.max(np.abs(mine.position - single.position)) < 1e-12
        assert np.max(np.abs(mine.quaternion - single.quaternion)) < 1e-12
        assert np.max(np.abs(mine.omega_body - single.omega_body)) < 1e-12
        assert np.max(np.abs(mine.omega - single.omega)) < 1e-9
        assert np.array_equal(mine.disturbance, single.disturbance)


def test_batched_policy_gets_batched_state():
    af = mjrotor.load_airframe("h6")
    hover = mjrotor.hover_allocation(af).omega2
    seen = []

    class Hold:
        period = 0.002

        def __call__(self, t, state):
            seen.append(state.position.shape)
            return np.tile(hover, (state.position.shape[0], 1))

    init = VehicleState.at_rest(6, rotor_omega2=hover)
    bt = BatchSimulator(af, 3).run(Hold(), 0.1, init)
    assert seen[0] == (3, 3) and len(seen) == 50
    assert np.max(np.abs(bt.position - bt.position[:, :1])) < 1e-9


def test_mixed_rotor_counts_rejected():
    with pytest.raises(InputError, match="share a rotor count"):
        BatchSimulator([mjrotor.load_airframe("x4"), mjrotor.load_airframe("h6")])


def test_closed_loop_batch_equals_single_runs():
    from mjrotor.control import CascadeController, Hold
    from mjrotor.types.commands import GroupedPolicy

    afs = varied("h6", 3)
    B = len(afs)
    rng = np.random.default_rng(0)
    hover = mjrotor.hover_allocation(afs[0]).omega2
    init = VehicleState(np.array([0.0, 0.0, 1.0]) + 0.1 * rng.normal(size=(B, 3)), np.tile([1.0, 0, 0, 0], (B, 1)),
                        np.zeros((B, 3)), 0.2 * rng.normal(size=(B, 3)), np.tile(hover, (B, 1)))
    target = Hold((0.3, -0.2, 1.5))
    policy = GroupedPolicy([CascadeController(af, target) for af in afs], [[i] for i in range(B)], B, 6)
    batch = BatchSimulator(afs).run(policy, 1.0, init)
    for i, af in enumerate(afs):
        one = VehicleState(init.position[i], init.quaternion[i], init.velocity[i], init.omega_body[i],
                           init.rotor_omega2[i])
        single = Simulator(af).run(CascadeController(af, target), 1.0, one)
        mine = batch.vehicle(i)
        assert np.max(np.abs(mine.position - single.position)) < 1e-12
        assert np.max(np.abs(mine.quaternion - single.quaternion)) < 1e-12
        assert np.linalg.norm(mine.position[-1] - [0.3, -0.2, 1.5]) < 0.05  # it flies to the target


def test_analytic_fleet_batch_equals_single():
    from mjrotor.control import CascadeController, Hold
    from mjrotor.physics.analytic import AnalyticModel

    af = mjrotor.load_airframe("x8")
    model = AnalyticModel(af, 0.002, integrator="euler")
    B = 3
    rng = np.random.default_rng(1)
    hover = mjrotor.hover_allocation(af).omega2
    init = VehicleState(np.array([0.0, 0.0, 1.0]) + 0.1 * rng.normal(size=(B, 3)), np.tile([1.0, 0, 0, 0], (B, 1)),
                        np.zeros((B, 3)), 0.2 * rng.normal(size=(B, 3)), np.tile(hover, (B, 1)))
    target = Hold((0.0, 0.0, 1.2))
    # each vehicle its own (one-vehicle) controller: the batch and the single runs get the same
    # commands, so this compares the analytic model's batched arithmetic with its one-vehicle one
    from mjrotor.types.commands import GroupedPolicy

    policy = GroupedPolicy([CascadeController(af, target) for _ in range(B)], [[i] for i in range(B)], B, 8)
    yb = model.run(policy, 1.0, init)
    for i in range(B):
        y1 = model.run(CascadeController(af, target), 1.0, init[i])
        assert np.max(np.abs(yb.vehicle(i).position - y1.position)) < 1e-12
        assert np.max(np.abs(yb.vehicle(i).euler - y1.euler)) < 1e-12
        assert np.max(np.abs(yb.vehicle(i).omega**2 - y1.omega**2) / hover) < 1e-12


def test_closed_loop_batch_without_step_forces_steps_whole_ticks():
    """J_TP = 0: the batch steps each control tick in one mujoco.batch call; same states."""
    from mjrotor.control import CascadeController, Hold

    spec = copy.deepcopy(mjrotor.load_airframe("o8").spec)
    spec["propulsion"]["rotor_inertia"] = 0.0
    af = mjrotor.parse_airframe(spec)
    hover = mjrotor.hover_allocation(af).omega2
    init = VehicleState.at_rest(8, position=(0.2, 0.0, 0.8), omega_body=(0.3, 0.0, -0.2), rotor_omega2=hover)
    target = Hold((0.0, 0.0, 1.0))
    sim = BatchSimulator(af, 2)
    batch = sim.run(CascadeController(af, target), 1.0, init, record_every=2)
    single = Simulator(af).run(CascadeController(af, target), 1.0, init)
    mine = batch.vehicle(1)
    assert np.array_equal(mine.time, single.time[::2])
    assert np.max(np.abs(mine.position - single.position[::2])) < 1e-12
    assert np.max(np.abs(mine.quaternion - single.quaternion[::2])) < 1e-12


TRAJECTORY_ARRAYS = ("time", "position", "quaternion", "euler", "velocity", "velocity_body", "omega_body",
                     "omega_cmd", "omega", "force_body", "torque_body", "disturbance", "wind")


def test_batch_is_bit_identical_across_thread_counts():
    """mujoco.batch splits a batch's vehicles among its threads (``BatchSimulator(nthread=...)``, what
    a sweep's batch group is flown with: mjrotor/sweep/grouping.py says a vehicle's trajectory does
    not depend on the thread count, so grouping and chunking are free): 4 different vehicles, open
    loop under a gust and closed loop, flown on 1 and on 2 threads, give equal arrays, bit for bit."""
    from mjrotor.control import CascadeController, Hold
    from mjrotor.types.commands import GroupedPolicy

    afs = varied("hex_tilted", 4)
    B, N = len(afs), afs[0].n_rotors
    rng = np.random.default_rng(17)
    hover = mjrotor.hover_allocation(afs[0]).omega2
    cmds = hover * rng.uniform(0.8, 1.2, size=(B, 400, N))
    init = VehicleState(np.array([0.0, 0.0, 1.0]) + 0.1 * rng.normal(size=(B, 3)), np.tile([1.0, 0, 0, 0], (B, 1)),
                        rng.normal(size=(B, 3)), 0.2 * rng.normal(size=(B, 3)), np.tile(hover, (B, 1)))
    gust = Disturbance(force=(0.5, -0.2, 0.1), torque=(0.001, 0.0, -0.002), profile="gust", start=0.1, duration=0.2)
    target = Hold((0.3, -0.2, 1.5))

    def flown(nthread: int) -> list:
        out = []
        for closed_loop in (False, True):
            sim = BatchSimulator(afs, nthread=nthread)
            assert sim._batch is not None  # mujoco.batch flies it (not MjData by MjData from Python)
            commands = (GroupedPolicy([CascadeController(af, target) for af in afs], [[i] for i in range(B)], B, N)
                        if closed_loop else cmds)
            out.append(sim.run(commands, 0.4, init, gust))
        return out

    one, two = flown(1), flown(2)
    for a, b in zip(one, two, strict=True):
        for i in range(B):
            for name in TRAJECTORY_ARRAYS:
                x, y = getattr(a.vehicle(i), name), getattr(b.vehicle(i), name)
                assert x.shape == y.shape and np.array_equal(x, y), (i, name)
        assert np.abs(a.vehicle(0).position - a.vehicle(1).position).max() > 1e-3  # the vehicles differ


def test_analytic_batch_is_bit_identical_across_numba_thread_counts():
    """The analytic model flies a batch on numba's threads (``prange`` over the vehicles): 4 vehicles
    under random commands give equal arrays on 1 and on 2 threads."""
    import numba

    from mjrotor.physics.analytic import AnalyticModel

    af = mjrotor.load_airframe("x8")
    model = AnalyticModel(af, 0.002, integrator="rk4")
    B = 4
    rng = np.random.default_rng(3)
    hover = mjrotor.hover_allocation(af).omega2
    cmds = hover * rng.uniform(0.8, 1.2, size=(B, 300, af.n_rotors))
    init = VehicleState(np.array([0.0, 0.0, 1.0]) + 0.1 * rng.normal(size=(B, 3)), np.tile([1.0, 0, 0, 0], (B, 1)),
                        np.zeros((B, 3)), 0.2 * rng.normal(size=(B, 3)), np.tile(hover, (B, 1)))
    before = numba.get_num_threads()
    runs = []
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            runs.append(model.run(cmds, 0.6, init))
    finally:
        numba.set_num_threads(before)
    for i in range(B):
        for name in ("time", "position", "euler", "velocity", "omega_body", "omega"):
            assert np.array_equal(getattr(runs[0].vehicle(i), name), getattr(runs[1].vehicle(i), name)), (i, name)
