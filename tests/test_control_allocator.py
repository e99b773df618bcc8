"""Saturating allocator: pseudo-inverse when unsaturated, batch = per vehicle, yaw yields first,
rebuilt after a rotor failure, and X4 says which control it loses."""

import numpy as np
import pytest
from conftest import SHIPPED

import mjrotor
from mjrotor.control import CascadeController, inner
from mjrotor.control.allocator import Allocator
from mjrotor.model.cas import cas_matrix, independent_rows
from mjrotor.util.errors import ControlError


def _demands(af, n, scale, seed=0):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 6)) * np.array([0.3, 0.3, 2.0, 0.05, 0.05, 0.01]) * scale
    u[:, 2] += af.weight
    return u


@pytest.mark.parametrize("name", SHIPPED)
def test_unsaturated_is_the_pseudo_inverse(name):
    af = mjrotor.load_airframe(name)
    alloc = Allocator.for_airframe(af)
    gamma = cas_matrix(af)
    rows = list(independent_rows(gamma))
    u = _demands(af, 50, 0.2)
    res = alloc.allocate(u)
    assert not res.saturated.any()
    expected = u[:, rows] @ np.linalg.pinv(gamma[rows]).T
    np.testing.assert_allclose(res.omega2, expected, rtol=1e-12, atol=1e-12 * af.omega_max.max() ** 2)
    np.testing.assert_allclose(res.achieved[:, rows], u[:, rows], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", ["x4", "h6", "x8", "hex_tilted"])
def test_batch_equals_single_and_the_compiled_path(name):
    af = mjrotor.load_airframe(name)
    alloc = CascadeController(af).allocator
    u = _demands(af, 300, 6.0, seed=1)  # most of these saturate
    batch = alloc.allocate(u)
    assert 0.3 < batch.saturated.mean() < 1.0
    single = np.array([alloc.allocate(x).omega2 for x in u])
    ctl = CascadeController(af).ctl  # the controller's packed allocator (control.inner.constants)
    compiled = np.zeros((len(u), af.n_rotors))
    for b, x in enumerate(u):
        om = np.empty(inner.work_size(af.n_rotors))
        inner.allocate(ctl, x, om, 0)
        compiled[b, list(alloc.active)] = om[: len(alloc.active)]
    assert np.array_equal(batch.omega2, single)
    assert np.array_equal(batch.omega2, compiled)
    top = af.omega_max**2
    assert np.all(batch.omega2 >= 0) and np.all(batch.omega2 <= top)


@pytest.mark.parametrize("name", ["x4", "h6", "o8", "y6"])
def test_yaw_yields_first_roll_pitch_thrust_kept(name):
    af = mjrotor.load_airframe(name)
    alloc = Allocator.for_airframe(af)
    auth = mjrotor.control_authority(af)
    u = np.array([0.0, 0.0, 1.2 * af.weight, 0.15 * auth.max_roll_torque_nm, -0.1 * auth.max_pitch_torque_nm,
                  2.0 * auth.max_yaw_torque_nm])  # yaw beyond authority
    res = alloc.allocate(u)
    assert res.saturated
    np.testing.assert_allclose(res.achieved[2:5], u[2:5], rtol=1e-9)  # thrust, roll, pitch exact
    assert 0 < res.achieved[5] < 0.5 * u[5]  # yaw gave way, in the asked direction
    assert res.omega2.min() >= 0 and res.omega2.max() <= af.omega_max.max() ** 2 * (1 + 1e-12)


def test_roll_pitch_beyond_authority_thrust_yields_before_attitude():
    af = mjrotor.load_airframe("x4")
    alloc = Allocator.for_airframe(af)
    auth = mjrotor.control_authority(af)
    # near full thrust plus a large roll torque: thrust comes down so the roll torque is met
    u = np.array([0.0, 0.0, 0.95 * auth.max_thrust_n, 0.4 * auth.max_roll_torque_nm, 0.0, 0.0])
    res = alloc.allocate(u)
    assert res.saturated
    assert res.achieved[3] == pytest.approx(u[3], rel=1e-9)
    assert res.achieved[2] < u[2]


@pytest.mark.parametrize("name", ["h6", "hex_plus", "o8", "octa_plus", "x8", "y6"])
def test_failure_rebuilds_and_keeps_control(name):
    af = mjrotor.load_airframe(name)
    alloc = Allocator.for_airframe(af)
    alloc.fail(af.n_rotors - 1)
    assert alloc.lost == () and alloc.rank == 4
    res = alloc.allocate(np.array([0.0, 0.0, af.weight, 0.0, 0.0, 0.0]))
    assert res.omega2[-1] == 0.0
    assert res.achieved[2] == pytest.approx(af.weight, rel=1e-9)


@pytest.mark.parametrize("name", ["x4", "quad_plus"])
def test_quad_with_a_failed_rotor_says_yaw_is_lost(name):
    af = mjrotor.load_airframe(name)
    alloc = Allocator.for_airframe(af)
    with pytest.raises(ControlError) as info:
        alloc.fail(3)
    msg = str(info.value)
    assert "rotor 4 failed cannot be controlled" in msg
    assert "yaw torque Tpsi" in msg and "rank 3" in msg
    assert "Tphi" in msg.split("left:")[1]  # roll and pitch remain; it says so


def test_a_narrower_box_is_respected_per_vehicle():
    af = mjrotor.load_airframe("o8")
    alloc = Allocator.for_airframe(af)
    u = _demands(af, 64, 3.0, seed=4)
    u[:, 2] = af.weight  # 1 g of thrust each
    top = af.omega_max**2
    upper = np.outer(np.linspace(0.15, 1.0, 64), top)  # each vehicle its own ceiling
    lower = 0.05 * upper
    res = alloc.allocate(u, lower=lower, upper=upper)
    assert np.all(res.omega2 >= lower - 1e-9) and np.all(res.omega2 <= upper + 1e-9)
    assert res.saturated[:8].all()  # ceilings below 0.24 w_max^2 cannot give 1 g (T/W 4.1)
    np.testing.assert_allclose(res.achieved, res.omega2 @ cas_matrix(af).T, rtol=1e-12, atol=1e-12)
