"""RotorPy parameters in: the importer's mapping, its refusal of RotorPy's Crazyflie inertia."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjrotor.interop.rotorpy import from_rotorpy
from mjrotor.model.cas import cas_matrix
from mjrotor.physics.engine import Simulator
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.errors import AirframeError

ARM = 0.043
# RotorPy's rotorpy/vehicles/crazyflie_params.py (MIT licence), the values its README ships
CRAZYFLIE = {
    "mass": 0.03, "Ixx": 1.43e-5, "Iyy": 1.43e-5, "Izz": 2.89e-5, "Ixy": 0.0, "Iyz": 0.0, "Ixz": 0.0,
    "num_rotors": 4,
    "rotor_pos": {
        "r1": ARM * np.array([0.70710678118, 0.70710678118, 0]),
        "r2": ARM * np.array([0.70710678118, -0.70710678118, 0]),
        "r3": ARM * np.array([-0.70710678118, -0.70710678118, 0]),
        "r4": ARM * np.array([-0.70710678118, 0.70710678118, 0]),
    },
    "rotor_directions": np.array([1, -1, 1, -1]),
    "c_Dx": 0.0, "c_Dy": 0.0, "c_Dz": 0.0,
    "k_eta": 2.3e-08, "k_m": 7.8e-10, "k_d": 10.2506e-07, "k_z": 7.553e-07, "k_h": 0.0, "k_flap": 0.0,
    "tau_m": 0.072, "rotor_speed_min": 0, "rotor_speed_max": 2500,
}


def test_crazyflie_inertia_is_refused_in_one_line_naming_the_fields():
    with pytest.raises(AirframeError) as info:
        from_rotorpy(CRAZYFLIE)
    message = str(info.value)
    assert "Ixx + Iyy < Izz" in message and "1.43e-05 + 1.43e-05 < 2.89e-05" in message
    assert "\n" not in message


def test_fix_inertia_says_what_it_changed():
    af = from_rotorpy(CRAZYFLIE, fix_inertia=True)
    assert af.inertia[0, 0] + af.inertia[1, 1] == pytest.approx(af.inertia[2, 2], rel=1e-8)
    assert af.inertia[2, 2] == 2.89e-5
    assert "raised" in af.description and "1.43e-05" in af.description


def test_gamma_is_rotorpy_allocation_times_k_eta():
    af = from_rotorpy(CRAZYFLIE, fix_inertia=True)
    k = CRAZYFLIE["k_m"] / CRAZYFLIE["k_eta"]
    r = np.array(list(CRAZYFLIE["rotor_pos"].values()))
    # RotorPy's f_to_TM (rotorpy/vehicles/multirotor.py): rows Fz, (r x e3)_x, (r x e3)_y, k * rotor_dir
    f_to_tm = np.vstack([np.ones(4), np.cross(r, [0, 0, 1]).T[:2], k * CRAZYFLIE["rotor_directions"]])
    gamma = cas_matrix(af)
    np.testing.assert_allclose(gamma[2:], f_to_tm * CRAZYFLIE["k_eta"], rtol=1e-12, atol=1e-20)
    assert np.all(gamma[:2] == 0)


def test_flies_in_a_constant_wind_with_rotor_drag():
    af = from_rotorpy(CRAZYFLIE, fix_inertia=True)
    w = math.sqrt(af.weight / af.b.sum())
    init = VehicleState.at_rest(4, rotor_omega2=np.full(4, w**2))
    traj = Simulator(af).run(HeldCommands.constant(np.full(4, w**2), 0.5), 0.5, init, wind=(2.0, 0.0, 0.0))
    # the air pulls the vehicle downwind through the rotors' drag: a_x(0) = k_d sum(w) * 2 m/s / m
    ax0 = (traj.velocity[1, 0] - traj.velocity[0, 0]) / (traj.time[1] - traj.time[0])
    assert ax0 == pytest.approx(CRAZYFLIE["k_d"] * 4 * w * 2.0 / CRAZYFLIE["mass"], rel=1e-3)
