"""The closed loop flown compiled (mjrotor.control.loop) flies what the same policy flies called
from Python once per tick, bit for bit; the engine's compiled stepping steps what MuJoCo's own
rollout steps."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from mjrotor import BatchSimulator, Simulator, load_airframe
from mjrotor.control.battery import BatteryInLoop
from mjrotor.model.cas import hover_allocation
from mjrotor.physics.wind import Gust, Wind
from mjrotor.scenarios import get_scenario
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState


class _FromPython:
    """``policy`` called from Python at each tick: no ``compiled_loop``, so the engine's Python path."""

    def __init__(self, policy) -> None:
        self.policy, self.period, self.calls = policy, policy.period, 0

    def __call__(self, t, state):
        self.calls += 1
        return self.policy(t, state)


def _same(a, b) -> None:
    for name in ("time", "position", "quaternion", "velocity", "omega_body", "omega", "omega_cmd"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize(("airframe", "scenario", "duration", "battery"), [
    ("x4", "hover_hold", 1.2, True),  # the gust, the battery's updates every 0.1 s
    ("h6", "motor_failure", 2.3, False),  # the switch-off at 2 s, the allocation rebuilt 50 ms later
    ("x4", "takeoff_land", 10.0, False),  # spin-up, lift-off, the land detection, the rotors stopped
])
def test_compiled_loop_flies_what_the_python_path_flies(airframe, scenario, duration, battery):
    af = load_airframe(airframe)
    sc = get_scenario(scenario)
    flights = []
    for wrap in (lambda p: p, _FromPython):
        setup = sc.build(af, sc.params(), duration)
        policy = BatteryInLoop(setup.commands, af) if battery else setup.commands
        sim = Simulator(af, ground=0.0) if sc.on_ground else Simulator(af)
        flown = wrap(policy)
        flights.append((sim.run(flown, duration, setup.initial, setup.disturbance), policy))
        assert (flown.calls > 0) if isinstance(flown, _FromPython) else policy.compiled_loop(sim) is not None
    (compiled, p1), (python, p2) = flights
    _same(compiled, python)
    if battery:
        assert p1.state.log == p2.state.log
    if scenario == "takeoff_land":
        assert p1.landed_at == p2.landed_at and p1.landed_at is not None


def test_compiled_loop_of_a_batch_flies_what_its_vehicles_fly_alone():
    af = load_airframe("h6")
    sc = get_scenario("hover_hold")
    setup = sc.build(af, sc.params(), 0.6)
    starts = [VehicleState.at_rest(af.n_rotors, position=(x, 0.0, 1.0)) for x in (0.0, 0.2, -0.3)]
    stacked = VehicleState(*(np.stack([getattr(s, f) for s in starts]) for f in
                             ("position", "quaternion", "velocity", "omega_body", "rotor_omega2")))
    batch = BatchSimulator(af, 3).run(setup.commands, 0.6, stacked, setup.disturbance)
    for b, start in enumerate(starts):
        alone = Simulator(af).run(_FromPython(sc.build(af, sc.params(), 0.6).commands), 0.6, start,
                                  setup.disturbance)
        assert np.array_equal(batch.position[b], alone.position)
        assert np.array_equal(batch.omega_cmd[b], alone.omega_cmd)


def test_engine_steps_what_mujoco_rollout_steps():
    af = load_airframe("h6")
    sim = Simulator(af)
    hover = hover_allocation(af).omega2
    n = 400
    initial = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, 1.0), rotor_omega2=hover)
    flown = sim.run(HeldCommands.constant(hover * 1.01, n * sim.dt), n * sim.dt, initial)
    m = sim.model
    d = mujoco.MjData(m)
    sim.set_state(initial)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start = np.empty(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, _data_of(sim, d), start, full)
    states, _ = rollout.rollout(m, d, start[None], np.broadcast_to(hover * 1.01, (1, n, af.n_rotors)).copy())
    assert np.array_equal(states[0, :, 1:4], flown.position[1:])
    assert np.array_equal(states[0, :, 4:8], flown.quaternion[1:])


def _data_of(sim, d):
    """An MjData holding the engine's state after set_state."""
    L = sim.layout
    row = sim._state[0]
    d.time = row[L.time]
    d.qpos[:] = row[1 : 1 + sim.model.nq]
    d.qvel[:] = row[1 + sim.model.nq : 1 + sim.model.nq + sim.model.nv]
    d.act[:] = row[1 + sim.model.nq + sim.model.nv :]
    return d


def test_step_in_pieces_equals_one_run_under_a_gust():
    af = load_airframe("x4")
    hover = hover_allocation(af).omega2
    n = 240
    cmds = np.broadcast_to(hover, (n, af.n_rotors)).copy()
    wind = Wind(mean=(1.0, 0.0, 0.0), gusts=(Gust(0.05, 0.1, np.array([0.0, 3.0, 0.0])),))
    initial = VehicleState.at_rest(af.n_rotors, rotor_omega2=hover)
    whole = Simulator(af).run(cmds, n * 1e-3, initial, wind=wind)
    sim = Simulator(af)
    sim.set_state(initial)
    rows, done = [], 0
    for k in (3, 1, 50, 86, 100):
        rows.append(sim.step(cmds[done : done + k], k, wind=wind))
        done += k
    states = np.concatenate(rows)
    assert np.array_equal(states[:, sim.layout.position], whole.position[1:])
    assert np.array_equal(states[:, sim.layout.velocity], whole.velocity[1:])
