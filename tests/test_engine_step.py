"""The engine driven tick by tick from outside (MujocoEngine.step): the interface a replayed flight
log and a firmware in the loop step the physics through. Stepping in pieces flies exactly what one
run flies."""

from __future__ import annotations

import numpy as np
import pytest

from mjrotor import BatchSimulator, Simulator, load_airframe
from mjrotor.model.cas import hover_allocation
from mjrotor.physics.wind import Wind
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.errors import InputError


def _uneven(af, n_steps: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    hover = hover_allocation(af).omega2
    return hover * (1.0 + 0.05 * rng.standard_normal((n_steps, af.n_rotors)))


def test_step_in_pieces_equals_one_run_bit_for_bit():
    af = load_airframe("h6")
    n = 300
    cmds = _uneven(af, n)
    initial = VehicleState.at_rest(af.n_rotors)
    wind = Wind(mean=(2.0, -1.0, 0.0))
    whole = Simulator(af).run(cmds, n * 1e-3, initial, wind=wind)
    sim = Simulator(af)
    sim.set_state(initial)
    rows = []
    done = 0
    for k in (1, 2, 7, 90, 200):
        rows.append(sim.step(cmds[done : done + k], k, wind=wind))
        done += k
    states = np.concatenate(rows)
    L = sim.layout
    assert np.array_equal(states[:, L.position], whole.position[1:])
    assert np.array_equal(states[:, L.quaternion], whole.quaternion[1:])
    assert np.array_equal(states[:, L.omega_body], whole.omega_body[1:])


def test_held_step_equals_held_run_in_a_batch():
    af = load_airframe("x4")
    hover = hover_allocation(af).omega2
    cmd = np.stack([hover * 1.02, hover * 0.98, hover])
    initial = VehicleState.at_rest(af.n_rotors).batched(3)
    sim = BatchSimulator(af, 3)
    sim.set_state(initial)
    states = sim.step(cmd, 250)
    assert states.shape == (3, 250, sim.layout.size)
    for b in range(3):
        single = Simulator(af).run(HeldCommands.constant(cmd[b], 0.25), 0.25, VehicleState.at_rest(af.n_rotors))
        assert np.array_equal(states[b, :, sim.layout.position], single.position[1:])


def test_step_refuses_bad_input():
    af = load_airframe("x4")
    sim = Simulator(af)
    with pytest.raises(InputError, match="set_state"):
        sim.step(np.zeros(4))
    sim.set_state(VehicleState.at_rest(4))
    with pytest.raises(InputError, match="commands must be"):
        sim.step(np.zeros(3))
    with pytest.raises(InputError, match="finite"):
        sim.step(np.full(4, np.nan))
    with pytest.raises(InputError, match="n_steps"):
        sim.step(np.zeros(4), 0)
