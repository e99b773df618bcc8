"""The environments' fused step (mjrotor.envs.kernel) against the package's own paths: the
compiled inner loops (mjrotor.control.inner) against steps 5-8 written out in numpy here (the
allocation bit for bit, the rest to rounding), and the kernel's flight against the analytic
model's batch integrator under the same commands, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import mjrotor
from mjrotor.control import CascadeController, inner
from mjrotor.envs.fleet import Fleet
from mjrotor.model.cas import cas_matrix, hover_allocation
from mjrotor.physics import newton_euler as ne
from mjrotor.physics.analytic import parameter_row
from mjrotor.types.state import VehicleState

SHIPPED = ["x4", "h6", "o8", "y6", "x8", "quad_plus", "hex_plus", "octa_plus", "hex_tilted"]


def numpy_rate_commands(c: CascadeController, state: VehicleState, thrust: np.ndarray, rates: np.ndarray,
                        u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps 5-8 written out in numpy, independently of control.inner: the torque T = I alpha +
    w x (I w + h), and for the demand ``u`` the compiled path reached, the allocator's numpy batch
    path, the motor-lag lead and the least-norm yaw-reaction feedforward (np.linalg.solve).
    Returns (torque (B, 3), Omega_des of the active rotors, rotor commands (B, N))."""
    w, oa = np.asarray(state.omega_body, float), np.asarray(state.rotor_omega2, float)
    h = np.sqrt(np.maximum(oa, 0.0)) @ c._gyro.T
    inertia = np.asarray(c.airframe.inertia, float)
    torque = (np.asarray(c.gains.rate) * (rates - w)) @ inertia.T + np.cross(w, w @ inertia.T + h)
    act, top = c._act, c._top
    des = c.allocator.allocate(u).omega2[:, act]
    a = oa[:, act]
    out = np.zeros_like(oa)
    if not c._omega:
        out[:, act] = np.clip(a + c._k * (des - a), 0.0, top)
        return torque, des, out
    wa = np.sqrt(np.maximum(a, 0.0))
    wd = np.sqrt(np.where(des > 1e-12 * top, des, 0.0))
    wc = wa + np.where(wd >= wa, c._k, c._k_down) * (wd - wa)
    if c._react:
        for b in range(len(wc)):
            r0 = c._rj * np.where(wc[b] >= wa[b], c._r_up, c._r_down)
            A = np.vstack([r0, c._thrust_rows * (2.0 * wc[b])])  # yaw torque, Fz, Tphi, Ttheta per rad/s
            error = c._rd @ (des[b] - wa[b] ** 2) - r0 @ (wc[b] - wa[b])
            M = A @ A.T
            M += 1e-12 * np.trace(M) * np.eye(4)
            delta = A.T @ np.linalg.solve(M, np.array([error, 0.0, 0.0, 0.0]))
            room = np.where(delta > 0, (np.sqrt(top) - wc[b]) / np.where(delta > 0, delta, 1.0),
                            np.where(delta < 0, -wc[b] / np.where(delta < 0, delta, 1.0), np.inf))
            wc[b] = wc[b] + max(min(1.0, room.min()), 0.0) * delta
    out[:, act] = np.minimum(np.maximum(wc, 0.0) ** 2, top)
    return torque, des, out


def random_states(af, B: int, rng) -> VehicleState:
    hover = np.sqrt(hover_allocation(af, cas_matrix(af)).omega2.clip(0))
    w = hover * rng.uniform(0.2, 1.3, size=(B, af.n_rotors))  # some rotors past w_max: saturation
    q = rng.normal(size=(B, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return VehicleState(rng.normal(size=(B, 3)), q, rng.normal(size=(B, 3)), rng.normal(scale=3.0, size=(B, 3)), w * w)


@pytest.mark.parametrize("name", SHIPPED)
def test_compiled_inner_loops_equal_steps_5_to_8_in_numpy(name):
    """Rotor commands of control.inner against steps 5-8 in numpy, over hover, saturating and
    rotor-failure cases: the allocation bit for bit (the allocator's own numpy path), the torque
    and the lead and feedforward to rounding."""
    af = mjrotor.load_airframe(name)
    c = CascadeController(af, period=0.01)
    rng = np.random.default_rng(7)
    B = 400
    state = random_states(af, B, rng)
    thrust = af.weight * rng.uniform(0.0, 2.5, size=B)
    rates = rng.normal(scale=4.0, size=(B, 3))
    rates[:10] = 0.0  # steady hover demands

    def check(c: CascadeController) -> np.ndarray:
        got = c.rate_commands(state, thrust, rates)
        u = np.array(c.last_u)
        torque, des, want = numpy_rate_commands(c, state, thrust, rates, u)
        assert np.array_equal(u[:, :3], np.stack([0 * thrust, 0 * thrust, thrust], axis=1))
        np.testing.assert_allclose(u[:, 3:], torque, rtol=1e-12, atol=1e-15)
        assert np.array_equal(c.last_omega2_des, des)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * af.omega_max.max() ** 2)
        return got

    got = check(c)
    des = c.last_omega2_des  # the allocation: on the box's faces where the desaturation was flown
    assert ((des == c._top) | (des == 0.0)).any(axis=1).sum() > B // 10
    # one vehicle (the serial path) equals the batch
    assert np.array_equal(c.rate_commands(VehicleState(*(x[:1] for x in (
        state.position, state.quaternion, state.velocity, state.omega_body, state.rotor_omega2))), thrust[:1],
        rates[:1]), got[:1])
    if name == "h6":  # a failed rotor: the allocation the controller rebuilds, compiled again
        c.fail_rotor(0)
        assert (check(c)[:, 0] == 0.0).all()


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
@pytest.mark.parametrize("name", ["x4", "hex_tilted"])
def test_fused_step_flies_as_the_batch_integrator(name, integrator):
    """Fleet.step (one compiled call: actions, the inner loops, physics, score) leaves every world
    where the controller's rotor commands and newton_euler's block integrator leave it, bit for bit."""
    B = 5  # two chunks of unequal size on two threads
    rng = np.random.default_rng(3)
    for action in ("rotors", "ctbr"):
        fused = Fleet(B, name, action=action, integrator=integrator)
        ref = Fleet(B, name, action=action, integrator=integrator)
        for f in (fused, ref):
            f.seed(5)
            f.reset_worlds(np.arange(B))
        for _ in range(8):
            a = fused.check_action(rng.uniform(-0.6, 0.8, size=(B, fused.action_size)))
            fused.step(a)
            cmd = np.ascontiguousarray(np.clip(ref.rotor_commands(a), 0.0, ref.omega2_max))
            y = ref.y
            ne.advance_rows(y, cmd, ref.wind, ref.prm, ref.dt, ref.rates.substeps, ref.rk4)
            ref.worlds.y[:], ref.worlds.cmd[:] = ne.to_blocks(y), ne.to_blocks(cmd)
            ref.steps[:] += 1
            assert np.array_equal(fused.y, y)
            assert np.array_equal(fused.steps, ref.steps)
            want_p, _ = ref.task.reference(ref.task_state, ref.steps / ref.rates.action_hz)
            assert np.array_equal(fused.obs[:, 0:3], (want_p - y[:, 0:3]).astype(np.float32))
            assert np.allclose(fused.position_error, np.linalg.norm(want_p - y[:, 0:3], axis=1), rtol=1e-15,
                               atol=0.0)


def test_each_big_compiled_body_is_compiled_once():
    """The serial (one world) and parallel steps, the fused and the batch paths call one
    compilation of each big body: a second signature (a literal or an unsigned chunk index, an
    array of another layout) would compile it again, and on a cold cache (CI) each costs tens of
    seconds. Vacuous where the callers came from numba's cache (no signatures recorded then)."""
    from mjrotor.envs import kernel
    for B in (1, 3):
        for action in ("rotors", "ctbr", "cta"):
            f = Fleet(B, "x4", action=action)
            f.seed(0)
            f.reset_worlds(np.arange(B))
            f.step(f.check_action(np.zeros((B, f.action_size))))
            f.observe()
    for fn in (kernel.step_chunk, kernel.observe_world, kernel.reset_world, ne.advance_block, ne.wrench,
               ne.derivative_quaternion, inner.rate_command):
        assert len(fn.signatures) <= 1, (fn.__name__, fn.signatures)


def test_semi_implicit_euler_turn_by_its_series_equals_the_sine():
    """The Euler step turns q by exp(h omega / 2) with sin and cos from their series (vectorised)
    up to a half-angle of SMALL_ANGLE and from math.sin beyond: both equal the closed form to
    rounding, on either side of the switch."""
    af = mjrotor.load_airframe("x4")
    h = 0.002
    half = np.array([1e-4, 0.2, 0.49, 0.51, 1.3])  # half-angles h |omega| / 2 of the turn, rad
    B = half.size
    y = np.zeros((B, ne.QUAT_STATE + af.n_rotors))
    y[:, 2], y[:, 3:7] = 1.0, [0.9, 0.1, -0.3, 0.2]
    y[:, 12] = 2.0 * half / h  # about a principal axis, rotors stopped: the rates stay (no torque)
    out = y.copy()
    ne.advance_rows(out, np.zeros((B, af.n_rotors)), np.zeros((B, 3)), np.tile(parameter_row(af), (B, 1)), h, 1,
                    False)
    w = out[:, 10:13]  # the new rates turn the attitude (semi-implicit)
    a = 0.5 * h * np.linalg.norm(w, axis=1)
    assert np.allclose(a, half, rtol=1e-12, atol=0) and a[2] < ne.SMALL_ANGLE < a[3]
    q = y[:, 3:7] / np.linalg.norm(y[:, 3:7], axis=1, keepdims=True)
    e = (np.sin(a) / np.linalg.norm(w, axis=1))[:, None] * w
    c = np.cos(a)
    want = np.stack([q[:, 0] * c - (q[:, 1:] * e).sum(1),
                     q[:, 0] * e[:, 0] + q[:, 1] * c + q[:, 2] * e[:, 2] - q[:, 3] * e[:, 1],
                     q[:, 0] * e[:, 1] - q[:, 1] * e[:, 2] + q[:, 2] * c + q[:, 3] * e[:, 0],
                     q[:, 0] * e[:, 2] + q[:, 1] * e[:, 1] - q[:, 2] * e[:, 0] + q[:, 3] * c], axis=1)
    assert np.abs(out[:, 3:7] - want).max() < 4e-16
