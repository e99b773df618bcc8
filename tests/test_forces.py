"""The force model of the MuJoCo engines: closed forms, integration order, and the independent
analytic model with every term on."""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np
import pytest
from conftest import SHIPPED

from mjrotor.control.position_cascade import CascadeController
from mjrotor.control.reference import FigureEight
from mjrotor.model.airframe import load_airframe, parse_airframe
from mjrotor.physics.crosscheck import StreamingCrossCheck
from mjrotor.physics.engine import BatchSimulator, Simulator
from mjrotor.physics.wind import Dryden, Gust, Ramp, Step, Wind
from mjrotor.scenarios.registry import hover_start
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.constants import GRAVITY
from mjrotor.util.rotations import quat_to_matrix, rotation_angle_between

AERO = {"k_d": 2.0e-5, "k_z": 1.5e-5, "k_h": 2.0e-3, "k_flap": 1.0e-6}


def with_everything(name: str, **extra) -> dict:
    """A shipped airframe's spec with every term of the force model switched on."""
    spec = copy.deepcopy(load_airframe(name).spec)
    prop = spec["propulsion"]
    prop.update(AERO)
    prop.setdefault("rotor_inertia", 5e-6)
    prop["motor_time_constant_up"] = 0.025
    prop["motor_time_constant_down"] = 0.04
    prop["omega_min"] = 150.0
    prop.update(extra)
    spec["drag"] = {"linear": [0.05, 0.05, 0.08], "angular": [1e-4, 1e-4, 2e-4],
                    "c_Dx": 0.02, "c_Dy": 0.02, "c_Dz": 0.04}
    return spec


def uneven_start(af, rates=(3.0, -2.0, 1.0), velocity=(2.0, -1.0, 0.5), height=1.0):
    w = math.sqrt(af.weight / af.b.sum())
    state = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, height), velocity=velocity, omega_body=rates,
                                 rotor_omega2=np.full(af.n_rotors, w**2))
    return state, w


def uneven_commands(af, w):
    factors = 1.0 + 0.05 * np.sin(np.arange(af.n_rotors) * 1.7)
    return (w * factors) ** 2


def test_motor_spin_up_reaches_one_minus_1_over_e_at_tau_up():
    af = parse_airframe(with_everything("h6", **{k: 0.0 for k in AERO}, omega_min=0.0), source="<test>")
    sim = Simulator(af)
    wc = 1500.0
    for tau, w0 in ((0.025, 0.0), (0.04, 1900.0)):  # spin-up from rest, then spin-down from 1900
        n = int(round(tau / sim.dt))
        init = VehicleState.at_rest(af.n_rotors, rotor_omega2=np.full(af.n_rotors, w0**2))
        traj = sim.run(HeldCommands.constant(np.full(af.n_rotors, wc**2), 1.0), n * sim.dt, init)
        expected = wc + (w0 - wc) * math.exp(-n * sim.dt / tau)
        assert abs(traj.omega[-1, 0] - expected) / abs(wc - w0) < 1e-6


def test_yaw_step_from_hover_gives_drag_and_reaction_torque():
    af = parse_airframe(with_everything("h6", **{k: 0.0 for k in AERO}), source="<test>")
    sim = Simulator(af)
    init, w = uneven_start(af, rates=(0, 0, 0), velocity=(0, 0, 0))
    cmd = np.where(af.spins > 0, (1.2 * w) ** 2, (0.8 * w) ** 2)
    d = mujoco.MjData(sim.model)
    sim.set_state(init)
    mujoco.mj_resetData(sim.model, d)
    d.qpos[:3] = init.position
    d.qpos[3] = 1.0
    d.act[:] = w
    d.ctrl[:] = cmd
    mujoco.mj_forward(sim.model, d)
    props = af.rotors[0].propulsion
    wdot = np.where(np.sqrt(cmd) >= w, (np.sqrt(cmd) - w) / props.tau_up, (np.sqrt(cmd) - w) / props.tau_down)
    expected = float(np.sum(af.spins * (af.d * w**2 + af.rotor_inertias * wdot))) / af.inertia[2, 2]
    assert abs(d.qacc[5] - expected) <= 1e-9 * max(1.0, abs(expected))
    assert abs(np.sum(af.spins * af.rotor_inertias * wdot)) > 10 * abs(np.sum(af.spins * af.d * w**2))


def final_pose(af, dt, duration=1.0):
    sim = Simulator(af, timestep=dt)
    init, w = uneven_start(af, velocity=(0, 0, 0))
    traj = sim.run(HeldCommands.constant(uneven_commands(af, w), duration), duration, init, record_every=None)
    return traj.position[-1], traj.quaternion[-1]


def test_rk4_keeps_its_order_with_state_dependent_terms():
    af = load_airframe("h6")  # gyroscopic torque and motor reaction on
    ref_p, ref_q = final_pose(af, 0.00005)
    errors = []
    for dt in (0.002, 0.001, 0.0005):
        p, q = final_pose(af, dt)
        errors.append((np.linalg.norm(p - ref_p), float(rotation_angle_between(q, ref_q))))
    assert errors[1][0] < 1e-7 and errors[1][1] < 1e-7  # RK4 at 1 ms after 1 s
    assert errors[0][0] / errors[1][0] > 12 and errors[1][0] / errors[2][0] > 12


def aggressive(af):
    """2 s of open-loop flight: uneven commands switching every 0.25 s from a tumbling start, through
    wind with a step, a ramp, a gust and turbulence (the vehicle flips over and falls)."""
    init, w = uneven_start(af)
    rng = np.random.default_rng(7)
    rows = (w * rng.uniform(0.97, 1.03, size=(8, af.n_rotors))) ** 2
    wind = Wind(
        mean=[2.0, -1.0, 0.2],
        steps=[Step(0.5, np.array([0.0, 1.5, 0.0]))],
        ramps=[Ramp(0.2, 1.0, np.array([1.0, 0.0, 0.0]))],
        gusts=[Gust(1.0, 0.6, np.array([0.0, 0.0, 1.5]))],
        turbulence=Dryden("light", altitude=5.0, seed=3),
    )
    return init, HeldCommands(rows, 0.25), wind


def aggressive_flight(af, timestep):
    """2 s of aggressive closed-loop flight (a fast figure-eight: ~4 m/s, ~40 deg of tilt, 6 rad/s)
    through gusty, turbulent wind near the ground, with the analytic model flown beside it on the
    commands MuJoCo got; returns the trajectory and the cross-check."""
    wind = Wind(
        mean=[2.0, -1.0, 0.2],
        steps=[Step(0.5, np.array([0.0, 1.5, 0.0]))],
        ramps=[Ramp(0.2, 1.0, np.array([1.0, 0.0, 0.0]))],
        gusts=[Gust(1.0, 0.6, np.array([0.0, 0.0, 1.5]))],
        turbulence=Dryden("light", altitude=5.0, seed=3),
    )
    reference = FigureEight((0.0, 0.0, 0.4), size=1.5, period=2.5, laps=1.0, ramp=0.5)
    init = hover_start(af, 0.4)
    sim = Simulator(af, ground=0.0, timestep=timestep)
    check = StreamingCrossCheck(sim, init)
    traj = sim.run(CascadeController(af, reference), 2.0, init, wind=wind, observers=[check])
    return traj, check.result()


@pytest.mark.parametrize("name", SHIPPED)
def test_mujoco_and_analytic_agree_with_every_term_on(name):
    # The two integrate different attitude representations (quaternion, Euler angles), so they
    # agree to their RK4 truncation errors: ~1e-8 m at 1 ms on this flight, 16x less per halving
    # of the step (tested below); at 0.25 ms they agree to better than 1e-9 m and 1e-9 rad.
    af = parse_airframe(with_everything(name), source="<test>")
    traj, result = aggressive_flight(af, 0.00025)
    speed = np.linalg.norm(traj.velocity, axis=1).max()
    tilt = np.degrees(np.arccos(np.clip(quat_to_matrix(traj.quaternion)[:, 2, 2], -1, 1))).max()
    assert speed > 2.5 and tilt > 20  # it really was aggressive
    assert result.max_position_error_m < 1e-9, result
    assert result.max_attitude_error_rad < 1e-9, result


def test_the_models_disagree_only_by_truncation_error():
    af = parse_airframe(with_everything("h6"), source="<test>")
    coarse, fine = (aggressive_flight(af, dt)[1].max_position_error_m for dt in (0.001, 0.0005))
    assert coarse / fine > 12  # fourth order: a bug in a term would not shrink with the step


def test_rotor_drag_decays_level_flight_exponentially():
    spec = with_everything("h6", k_d=3e-5, k_z=0.0, k_h=0.0, k_flap=0.0, rotor_inertia=0.0)
    spec.pop("drag")
    af = parse_airframe(spec, source="<test>")
    w = math.sqrt(af.weight / af.b.sum())
    v0 = 4.0
    init = VehicleState.at_rest(af.n_rotors, velocity=(v0, 0.0, 0.0), rotor_omega2=np.full(af.n_rotors, w**2))
    traj = Simulator(af).run(HeldCommands.constant(np.full(af.n_rotors, w**2), 2.0), 2.0, init)
    expected = v0 * np.exp(-3e-5 * af.n_rotors * w * traj.time / af.mass)
    np.testing.assert_allclose(traj.velocity[:, 0], expected, rtol=1e-6)
    assert np.abs(traj.velocity[:, 2]).max() < 1e-9 and np.abs(traj.euler).max() < 1e-9


def test_ground_effect_hover_command_at_one_radius_is_15_16():
    af = parse_airframe(with_everything("h6", **{k: 0.0 for k in AERO}, radius=0.0635), source="<test>")
    sim = Simulator(af, ground=0.0)
    w2 = af.weight / af.b.sum()
    d = mujoco.MjData(sim.model)
    d.qpos[:3] = [0.0, 0.0, 0.0635]  # rotor plane at the COG height: hubs one radius up
    d.qpos[3] = 1.0
    d.act[:] = math.sqrt(0.9375 * w2)
    d.ctrl[:] = 0.9375 * w2
    mujoco.mj_forward(sim.model, d)
    assert abs(d.qacc[2]) < 1e-6 * GRAVITY
    d.act[:] = math.sqrt(w2)  # out of ground effect the same speed lifts more
    mujoco.mj_forward(sim.model, d)
    assert d.qacc[2] == pytest.approx(GRAVITY / 15.0, rel=1e-9)


def welch(x: np.ndarray, fs: float, seg: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD per rad/s (Hann window, half overlap) and its angular frequencies."""
    win = np.hanning(seg)
    psd = np.zeros(seg // 2 + 1)
    starts = range(0, len(x) - seg + 1, seg // 2)
    for start in starts:
        part = x[start : start + seg]
        psd += np.abs(np.fft.rfft(win * (part - part.mean()))) ** 2
    psd *= 2.0 / (len(starts) * (win**2).sum() * fs * 2 * np.pi)
    return 2 * np.pi * np.fft.rfftfreq(seg, 1 / fs), psd


def test_dryden_spectrum_matches_the_specification():
    turb = Dryden("moderate", altitude=20.0, seed=11)
    fs = turb.sample_rate
    t = np.arange(int(4 * 3600 * fs)) / fs  # four hours
    c = turb.components(t)
    for axis in range(3):
        omega, psd = welch(c[:, axis], fs, 2**15)
        corner = turb.airspeed / turb.lengths[axis]
        # a decade from twice the corner frequency, in five bands: below it a 4-hour record holds too
        # few periodogram bins per band for a 10 % test (the estimate's spread, not the model's bias)
        edges = 2 * corner * np.logspace(0, 1, 6)
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            band = (omega >= lo) & (omega < hi)
            ratio = psd[band].mean() / turb.psd(axis, omega[band]).mean()
            assert abs(ratio - 1) < 0.10, (axis, lo, ratio)
    np.testing.assert_allclose(c.std(axis=0), turb.sigma, rtol=0.1)
    again = Dryden("moderate", altitude=20.0, seed=11).components(t[:5000])
    np.testing.assert_array_equal(again, c[:5000])
    other = Dryden("moderate", altitude=20.0, seed=12).components(t[:5000])
    assert not np.array_equal(other, c[:5000])


def test_a_batch_equals_single_runs_with_every_term_on():
    afs = [parse_airframe(with_everything("x4", rotor_inertia=j), source=f"<{j}>") for j in (2e-6, 6e-6)]
    inits = [uneven_start(a) for a in afs]
    commands = np.stack(
        [np.broadcast_to(uneven_commands(a, w), (500, a.n_rotors)) for a, (_, w) in zip(afs, inits, strict=True)]
    )
    init = VehicleState(*(np.stack([getattr(s, f) for s, _ in inits]) for f in
                          ("position", "quaternion", "velocity", "omega_body", "rotor_omega2")))
    wind = Wind.constant([1.0, 2.0, 0.0])
    batch = BatchSimulator(afs, ground=0.0).run(commands, 0.5, init, wind=wind)
    for i, a in enumerate(afs):
        one = Simulator(a, ground=0.0).run(commands[i], 0.5, inits[i][0], wind=wind)
        np.testing.assert_array_equal(batch.vehicle(i).position, one.position)
        np.testing.assert_array_equal(batch.vehicle(i).omega, one.omega)


def test_closed_loop_hover_in_steady_wind_trims_against_the_rotor_drag():
    """Hover in a steady 4 m/s wind: the vehicle leans into it until thrust and rotor drag balance
    weight, tan(theta) = D_h / (m g - D_v) with D the rotor drag force (E-frame) at the trim."""
    from mjrotor.scenarios.flight import fly

    spec = with_everything("h6", k_d=4e-5, k_z=0.0, k_h=0.0, k_flap=0.0)
    spec.pop("drag")
    af = parse_airframe(spec, source="<test>")
    r = fly(af, "hover_hold", duration=6.0, wind=Wind.constant([4.0, 0.0, 0.0]), with_crosscheck=False)
    tr = r.trajectory
    assert np.linalg.norm(tr.velocity[-1]) < 1e-4 and np.abs(tr.omega_body[-1]).max() < 1e-4  # settled
    R = quat_to_matrix(tr.quaternion[-1])
    v_air = R.T @ (tr.velocity[-1] - tr.wind[-1])
    drag_body = np.zeros(3)
    for i, w in enumerate(tr.omega[-1]):
        v = v_air + np.cross(tr.omega_body[-1], af.positions[i])
        v_perp = v - (v @ af.axes[i]) * af.axes[i]
        drag_body -= w * 4e-5 * v_perp
    drag = R @ drag_body
    tilt = np.arccos(np.clip(R[2, 2], -1.0, 1.0))
    expected = np.hypot(drag[0], drag[1]) / (af.weight - drag[2])
    # the exact balance (the small-angle form D_h / (m g) is 2.4 % off here: the rotor drag of the tilted
    # vehicle has a vertical part)
    assert np.tan(tilt) == pytest.approx(expected, rel=0.01)
    assert np.degrees(tilt) > 5.0  # the wind really pushed
    assert R[0, 2] < 0  # the thrust leans into the wind (it blows towards +x)
