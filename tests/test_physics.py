"""Physics: MuJoCo against closed forms and against the analytic Newton-Euler model.

The closed forms are the paper's idealised model's (no rotor aerodynamics, body drag or ground
effect): those tests fly ``model="paper"``; the aerodynamic terms' own closed forms are in
tests/test_forces.py and tests/test_aero_default.py."""

import copy

import numpy as np
import pytest
from conftest import FLAT, SHIPPED

import mjrotor
from mjrotor.model.paper import with_model
from mjrotor.physics.analytic import AnalyticModel
from mjrotor.physics.checks import Bounds
from mjrotor.physics.crosscheck import CrossCheck, analytic_replay, crosscheck
from mjrotor.physics.engine import BatchSimulator, Simulator
from mjrotor.physics.forcemodel import Effects
from mjrotor.scenarios.flight import fly
from mjrotor.scenarios.open_loop import climb_prediction, torque_command
from mjrotor.scenarios.registry import hover_start
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.types.trajectory import Trajectory
from mjrotor.util.constants import GRAVITY
from mjrotor.util.errors import SimulationError


def airframe_with(name: str, **propulsion) -> mjrotor.Airframe:
    """A shipped airframe with propulsion fields changed, under the paper's idealised model."""
    spec = copy.deepcopy(mjrotor.load_airframe(name).spec)
    spec["propulsion"].update(propulsion)
    return paper(mjrotor.parse_airframe(spec, source=f"<{name} modified>"))


def paper(af: mjrotor.Airframe | str) -> mjrotor.Airframe:
    """The airframe under the paper's idealised model (the closed forms below are that model's)."""
    return with_model(mjrotor.load_airframe(af) if isinstance(af, str) else af, "paper")


@pytest.mark.parametrize("name", FLAT)
def test_hover_holds_1e9_for_10s(name):
    af = mjrotor.load_airframe(name)
    r = fly(af, "hover", duration=10.0, with_crosscheck=False)
    drift = np.abs(r.trajectory.position - r.trajectory.position[0]).max()
    assert r.trajectory.time[-1] == pytest.approx(10.0, abs=1e-9)
    assert drift < 1e-9


def test_climb_max_without_lag_closed_form():
    af = airframe_with("h6", motor_time_constant=0.0)
    r = fly(af, "climb_max", duration=1.0, with_crosscheck=False)
    t = r.trajectory.time - r.trajectory.time[0]
    dz = r.trajectory.position[:, 2] - r.trajectory.position[0, 2]
    f_max = float(np.sum(af.b * af.omega_max**2))
    expected = 0.5 * (f_max / af.mass - GRAVITY) * t**2
    assert np.max(np.abs(dz[1:] - expected[1:]) / expected[1:]) < 1e-9
    assert np.allclose(r.trajectory.position[:, :2], 0.0, atol=1e-12)


@pytest.mark.parametrize("motor_model", ["omega", "omega2"])
def test_climb_max_with_lag_exact_solution(motor_model):
    af = airframe_with("h6", motor_model=motor_model)
    assert af.time_constants[0] == 0.02
    r = fly(af, "climb_max", duration=1.0, with_crosscheck=False)
    t = r.trajectory.time - r.trajectory.time[0]
    dz = r.trajectory.position[:, 2] - r.trajectory.position[0, 2]
    expected = climb_prediction(af, t)
    rel = np.abs(dz[10:] - expected[10:]) / expected[10:]
    assert rel.max() < 1e-6
    # the lag matters: the no-lag formula is off by far more than that
    no_lag = 0.5 * (float(np.sum(af.b * af.omega_max**2)) / af.mass - GRAVITY) * t[-1] ** 2
    assert abs(dz[-1] - no_lag) / no_lag > 1e-2


def test_the_two_motor_models_climb_differently():
    lag_w = climb_prediction(airframe_with("h6", motor_model="omega"), np.array([0.1]))[0]
    lag_w2 = climb_prediction(airframe_with("h6", motor_model="omega2"), np.array([0.1]))[0]
    assert abs(lag_w - lag_w2) / lag_w2 > 1e-3


@pytest.mark.parametrize("name", ["x4", "h6", "x8"])
def test_spin_up_yaw_acceleration(name):
    af = paper(name)
    r = fly(af, "spin_up", duration=2.0, with_crosscheck=False)
    tr = r.trajectory
    tau = float((mjrotor.cas_matrix(af) @ r.setup.info["step_omega2"])[5])
    alpha = tau / af.inertia[2, 2]
    t = tr.time - tr.time[0]
    assert abs(tau) > 1e-3
    assert np.max(np.abs(tr.omega_body[1:, 2] - alpha * t[1:]) / (alpha * t[1:])) < 1e-9
    assert np.max(np.abs(tr.omega_body[:, :2])) < 1e-12


def test_gyroscopic_pitch_acceleration_eq10():
    af = paper("x4")
    sim = Simulator(af)
    J = af.rotor_inertias[0]
    assert J > 0
    p = 2.0  # roll rate, rad/s
    omega2 = torque_command(af, 2, 0.5)  # uneven speeds: net rotor angular momentum about z
    state = VehicleState.at_rest(af.n_rotors, omega_body=(p, 0.0, 0.0), rotor_omega2=omega2)
    qacc = sim.accelerations(state)
    w = np.sqrt(omega2)
    # eq. (10): o_B = -sum_k J_TP (omega^B x e3) s_k w_k, s_k = -P_k (spin about +z)
    s = -af.spins
    gyro = -np.cross([p, 0.0, 0.0], [0.0, 0.0, 1.0]) * J * np.sum(s * w)
    u = mjrotor.cas_matrix(af) @ omega2
    expected = (u[4] + gyro[1]) / af.inertia[1, 1]
    assert abs(gyro[1]) > 1e-4
    assert qacc[4] == pytest.approx(expected, rel=1e-12)
    # and without rotor inertia, no pitch acceleration at all
    assert Simulator(af, gyroscopic=False).accelerations(state)[4] == pytest.approx(u[4] / af.inertia[1, 1], abs=1e-12)


def aggressive_inputs(af: mjrotor.Airframe) -> tuple[HeldCommands, VehicleState]:
    rng = np.random.default_rng(42)
    hover = mjrotor.hover_allocation(af).omega2
    # uneven commands: +-12 % around hover, changing every 50 ms, capped at w_max; tumbles the
    # vehicle by tens of degrees while staying clear of the Euler singularity at |theta| = 90 deg
    rows = np.clip(hover * rng.uniform(0.88, 1.12, size=(40, af.n_rotors)), 0, af.omega_max**2)
    init = VehicleState.at_rest(af.n_rotors, omega_body=(0.5, -0.4, 0.5), velocity=(0.3, -0.2, 0.1),
                                rotor_omega2=hover * 0.9)
    return HeldCommands(rows, 0.05), init


def aggressive_run(af: mjrotor.Airframe, integrator: str = "rk4", timestep: float = 0.001, gyroscopic: bool = True):
    commands, init = aggressive_inputs(af)
    sim = Simulator(af, integrator=integrator, timestep=timestep, gyroscopic=gyroscopic)
    return sim.run(commands, 2.0, init)


@pytest.mark.parametrize("name", SHIPPED)
def test_crosscheck_aggressive_manoeuvre(name):
    af = mjrotor.load_airframe(name)
    tr = aggressive_run(af)
    assert tr.meta["gyroscopic"] and af.time_constants.min() > 0
    roll, pitch = np.degrees(np.abs(tr.euler[:, :2]).max(axis=0))
    assert max(roll, pitch) > 20 and pitch < 75  # it really turns, short of the Euler singularity
    cc = crosscheck(af, tr)
    assert cc.max_position_error_m < 1e-6
    assert cc.max_attitude_error_rad < 1e-6
    # a wrong model is caught: the analytic model without the gyroscopic term disagrees
    wrong = CrossCheck.compare(tr, analytic_replay(af, tr, effects=Effects(gyroscopic=False)))
    assert wrong.max_attitude_error_rad > 100 * max(cc.max_attitude_error_rad, 1e-12)


def test_euler_is_first_order():
    af = mjrotor.load_airframe("h6")
    reference = aggressive_run(af, "rk4", 0.00025, gyroscopic=False)
    errors = []
    for dt in (0.001, 0.0005):
        tr = aggressive_run(af, "euler", dt, gyroscopic=False)
        ref_idx = np.searchsorted(reference.time, tr.time[-1] - 1e-12)
        errors.append(np.linalg.norm(tr.position[-1] - reference.position[ref_idx]))
    ratio = errors[0] / errors[1]
    assert errors[1] > 1e-6  # first order: clearly worse than RK4
    assert 1.8 < ratio < 2.2


def test_trajectory_npz_roundtrip(tmp_path):
    af = mjrotor.load_airframe("x4")
    tr = fly(af, "step_roll", duration=0.3, with_crosscheck=False).trajectory
    path = tr.save(tmp_path / "t.npz")
    back = Trajectory.load(path)
    assert back.equals(tr) and back.meta["airframe"] == "x4"


def test_divergence_leaving_bounds():
    af = mjrotor.load_airframe("x4")
    sim = Simulator(af, bounds=Bounds(position_m=5.0))
    with pytest.raises(SimulationError) as info:
        sim.run(HeldCommands.constant(af.omega_max**2, 3.0), 3.0, hover_start(af))
    msg = str(info.value)
    assert "left the bounding box" in msg and "t = " in msg and "position" in msg
    assert 0.4 < info.value.time < 1.0
    assert info.value.state["position"][2] <= 5.0


def test_divergence_bad_velocity():
    af = mjrotor.load_airframe("x4")
    init = VehicleState.at_rest(af.n_rotors, omega_body=(1e11, 0, 0))
    with pytest.raises(SimulationError, match="diverged"):
        Simulator(af).run(HeldCommands.constant(np.zeros(4), 0.1), 0.1, init)


def test_non_finite_policy_command():
    af = mjrotor.load_airframe("x4")

    class Bad:
        period = 0.002

        def __call__(self, t, state):
            return np.full(4, np.nan)

    with pytest.raises(SimulationError, match="non-finite rotor command"):
        Simulator(af).run(Bad(), 0.1)


def test_analytic_singularity_is_a_clear_error():
    af = mjrotor.load_airframe("x4")
    model = AnalyticModel(af)
    init = VehicleState.at_rest(af.n_rotors, euler=(0.0, np.radians(89.99), 0.0))
    with pytest.raises(SimulationError, match="Euler-angle singularity"):
        model.simulate(init, np.zeros((5, 4)))


def test_analytic_batch_equals_single():
    af = mjrotor.load_airframe("y6")
    model = AnalyticModel(af)
    rng = np.random.default_rng(3)
    hover = mjrotor.hover_allocation(af).omega2
    cmds = hover * rng.uniform(0.8, 1.2, size=(3, 50, 6))
    init = VehicleState(np.zeros((3, 3)), np.tile([1.0, 0, 0, 0], (3, 1)), rng.normal(size=(3, 3)),
                        rng.normal(size=(3, 3)), np.tile(hover, (3, 1)))
    batch = model.simulate(init, cmds)
    for b in range(3):
        one = VehicleState(init.position[b], init.quaternion[b], init.velocity[b], init.omega_body[b],
                           init.rotor_omega2[b])
        single = model.simulate(one, cmds[b])[0]
        assert np.allclose(batch[b], single, rtol=1e-13, atol=1e-13)


def test_closed_loop_whole_ticks_equal_step_by_step():
    """Nothing applied per step (J_TP = 0): a control tick is one mj_step(nstep=k); same states."""
    from mjrotor.control import CascadeController, Hold

    af = airframe_with("x4", rotor_inertia=0.0)
    sim = Simulator(af)
    init = hover_start(af)
    ticks = sim.run(CascadeController(af, Hold((0.5, 0.0, 1.2))), 1.0, init, record_every=2)
    steps = sim.run(CascadeController(af, Hold((0.5, 0.0, 1.2))), 1.0, init, record_every=1)
    assert ticks.n_samples == 501
    assert np.array_equal(ticks.time, steps.time[::2])
    assert np.array_equal(ticks.position, steps.position[::2])
    assert np.array_equal(ticks.omega_cmd, steps.omega_cmd[::2])


@pytest.mark.parametrize("name", ["h6", "hex_tilted"])
@pytest.mark.parametrize("gust", [False, True])
def test_body_drag_with_gyroscopic_torque(name, gust):
    """Drag, gyroscopic torque and (optionally) a disturbance together: MuJoCo = analytic = batch."""
    from mjrotor.physics.disturbance import Disturbance

    spec = copy.deepcopy(mjrotor.load_airframe(name).spec)
    spec["drag"] = {"linear": [0.3, 0.3, 0.5], "angular": [0.001, 0.001, 0.002]}
    af = mjrotor.parse_airframe(spec)
    commands, init = aggressive_inputs(af)
    dist = Disturbance(force=(0.5, -0.3, 0.2), torque=(0.002, 0, 0), profile="gust", start=0.2, duration=0.5) \
        if gust else None
    tr = Simulator(af).run(commands, 1.0, init, dist)
    assert tr.meta["gyroscopic"] and np.linalg.norm(tr.velocity, axis=1).max() > 0.3
    cc = crosscheck(af, tr)
    assert cc.max_position_error_m < 1e-8 and cc.max_attitude_error_rad < 1e-8
    no_drag = CrossCheck.compare(tr, analytic_replay(af, tr, effects=Effects(body_drag=False)))
    assert no_drag.max_position_error_m > 1e-4  # the drag really acts, and the check sees it
    bt = BatchSimulator(af, 1).run(commands, 1.0, init, dist).vehicle(0)
    assert np.max(np.abs(bt.position - tr.position)) < 1e-12
