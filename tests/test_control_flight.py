"""Closed-loop flight of every shipped airframe with one controller (gains derived, not tuned)."""

import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SHIPPED

import mjrotor
from mjrotor.control import CascadeController, Hold
from mjrotor.control.allocator import TPSI
from mjrotor.model.mjcf import MOTOR_OFF
from mjrotor.physics.engine import BatchSimulator, Simulator
from mjrotor.scenarios import default_scenario_name, hover_start
from mjrotor.scenarios.flight import fly
from mjrotor.util.errors import ControlError

STEP_SETTLING_S = 1.5  # stated: a 1 m step settles into +-2 % within 1.5 s (measured 0.93-1.11 s)
FIGURE8_RMSE_M = 0.01  # stated: 1 m figure-eight, 5 s per lap (max 1.8 m/s): RMSE under 1 cm (measured 4 mm)


@pytest.fixture(scope="module", params=SHIPPED)
def airframe(request):
    return mjrotor.load_airframe(request.param)


@pytest.mark.parametrize("profile", ["gust", "pulse"])  # 1 - cos with a 1 N peak, or 1 N held for 0.5 s
def test_hover_hold_under_gust(airframe, profile):
    r = fly(airframe, "hover_hold", duration=1.6, params={"gust_profile": profile}, with_crosscheck=False)
    assert r.metrics["max_position_error_m"] < 0.05
    assert r.metrics["max_position_error_m"] > 1e-3  # the gust really pushed


def test_step_settles_without_overshoot(airframe):
    r = fly(airframe, "step_xyz", duration=2.2, with_crosscheck=False)
    m = r.metrics
    for axis in "xyz":
        assert m[f"overshoot_pct_{axis}"] < 10.0
        assert m[f"settling_time_s_{axis}"] <= STEP_SETTLING_S  # nan (never settled) fails too
        assert 0.2 < m[f"rise_time_s_{axis}"] < 1.0


def test_figure8_tracking(airframe):
    r = fly(airframe, "figure8", with_crosscheck=False)
    assert r.metrics["rmse_position_m"] < FIGURE8_RMSE_M
    assert r.metrics["max_speed_m_s"] > 1.5  # it really flew the figure


@pytest.mark.parametrize("name", ["h6", "o8", "x8"])
def test_survives_single_motor_failure(name):
    af = mjrotor.load_airframe(name)
    r = fly(af, "motor_failure", duration=2.0, params={"fail_time": 0.5}, with_crosscheck=False)
    m = r.metrics
    assert m["failed_rotor"] == af.n_rotors
    assert m["max_position_error_m"] < 0.5
    assert m["final_position_error_m"] < 0.05 and m["final_speed_m_s"] < 0.05
    # the controller was told (its allocation rebuilt without the rotor) after the detection delay
    assert r.setup.info["controller"].allocator.failed == (af.n_rotors - 1,)
    assert r.setup.commands.detect_time == pytest.approx(0.55)
    # the failure happened in the plant: the rotor's motor is off from the failure on, and the rotor
    # free-wheels against its own drag: J w_dot = -d w^2, so w(t) = w_f / (1 + (d/J) w_f (t - t_f))
    tr = r.trajectory
    after = tr.time >= 0.5 - 1e-9
    assert np.all(tr.omega_cmd[after, -1] == MOTOR_OFF)
    i0 = int(np.argmax(after))
    w_f, t_f = tr.omega[i0, -1], tr.time[i0]
    k = af.d[-1] / af.rotor_inertias[-1]
    expected = w_f / (1.0 + k * w_f * (tr.time[after] - t_f))
    np.testing.assert_allclose(tr.omega[after, -1], expected, rtol=1e-6)


@pytest.mark.parametrize("name", ["h6", "o8", "x8"])
def test_survives_any_single_rotor_failure_with_slow_detection(name):
    af = mjrotor.load_airframe(name)
    for rotor in range(1, af.n_rotors + 1):
        params = {"fail_time": 0.3, "rotor": rotor, "detect_delay": 0.15}  # 150 ms flying on a dead rotor
        # 2.2 s after the failure: with the drag on, h6 is back within 5 cm 0.5 s later than without it
        # (at 2.0 s: 5.8 cm with the drag, under 5 cm without; at 2.5 s: 3.5 cm)
        m = fly(af, "motor_failure", duration=2.5, params=params, with_crosscheck=False).metrics
        assert m["max_position_error_m"] < 0.5, (rotor, m)
        assert m["final_position_error_m"] < 0.05, (rotor, m)


def test_x4_motor_failure_says_yaw_is_lost_without_traceback():
    with pytest.raises(ControlError, match="cannot set yaw torque Tpsi"):
        fly(mjrotor.load_airframe("x4"), "motor_failure")
    out = subprocess.run(
        [sys.executable, "-m", "mjrotor.run", "x4", "--scenario", "motor_failure", "--no-record"],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert "x4 with rotor 4 failed cannot be controlled" in out.stderr and "yaw torque Tpsi" in out.stderr


def test_yaw_yields_while_roll_pitch_track_in_flight():
    """A yaw step beyond the yaw authority during a lateral step: the allocator saturates and gives
    up yaw torque, while thrust, roll and pitch torques are delivered as demanded."""
    af = mjrotor.load_airframe("x4")
    r = fly(af, "step_yaw", duration=1.5, params={"yaw_deg": 170.0}, with_crosscheck=False)
    ctrl = r.setup.info["controller"]
    ctrl.reference = r.setup.info["reference"]
    gamma = ctrl.allocator.gamma_active
    saturated_yaw = 0
    sim = Simulator(af)
    log = []

    class Probe:
        period = ctrl.period

        def __call__(self, t, state):
            out = ctrl(t, state)
            log.append((np.array(ctrl.last_u), gamma @ np.array(ctrl.last_omega2_des)))
            return out

    sim.run(Probe(), 1.5, hover_start(af))
    for demand, achieved in log:
        if abs(achieved[TPSI]) < abs(demand[TPSI]) * 0.99:
            saturated_yaw += 1
            np.testing.assert_allclose(achieved[2:5], demand[2:5], rtol=1e-9, atol=1e-12)
    assert saturated_yaw > 50  # yaw was beyond authority for a good part of the turn
    assert r.metrics["max_position_error_m"] < 0.01  # and the position held meanwhile
    assert r.metrics["overshoot_pct"] < 10.0


def test_closed_loop_run_cross_checks():
    af = mjrotor.load_airframe("h6")
    r = fly(af, "hover_hold", duration=1.2)
    assert r.crosscheck.max_position_error_m < 1e-8


def test_batched_controller_equals_single_vehicle_calls():
    af = mjrotor.load_airframe("o8")
    ctrl = CascadeController(af, Hold((0.3, -0.2, 1.1), yaw=0.4))
    rng = np.random.default_rng(3)
    B = 16
    base = hover_start(af)
    states = [
        mjrotor.types.state.VehicleState(
            base.position + rng.normal(scale=0.3, size=3),
            (lambda q: q / np.linalg.norm(q))(base.quaternion + rng.normal(scale=0.2, size=4)),
            rng.normal(scale=0.5, size=3), rng.normal(scale=1.0, size=3),
            base.rotor_omega2 * rng.uniform(0.5, 1.5, size=af.n_rotors),
        )
        for _ in range(B)
    ]
    batch = mjrotor.types.state.VehicleState(*(np.stack([getattr(s, f) for s in states]) for f in
                                         ("position", "quaternion", "velocity", "omega_body", "rotor_omega2")))
    ref = ctrl.reference.evaluate(0.0)
    out = ctrl.command(batch, ref)
    one = np.array([ctrl.command(s, ref) for s in states])
    assert out.shape == (B, af.n_rotors)
    np.testing.assert_allclose(out, one, rtol=1e-12, atol=1e-9)
    assert not np.array_equal(out[0], out[1])


def test_mission_is_the_default_and_flies():
    assert default_scenario_name() == "mission"
    r = fly(mjrotor.load_airframe("x4"), "mission", with_crosscheck=False)
    assert r.metrics["rmse_position_m"] < 0.01
    assert r.trajectory.position[:, 2].max() > 1.4  # took off to 1.5 m
    assert abs(r.trajectory.position[-1, 2] - 0.3) < 0.01  # and came down to the landing height


def test_control_rate_is_separate_from_physics():
    af = mjrotor.load_airframe("h6")
    r = fly(af, "hover_hold", duration=1.6, params={"rate": 250.0}, with_crosscheck=False)
    assert r.setup.commands.period == pytest.approx(0.004)
    cmd = r.trajectory.omega_cmd
    changes = np.flatnonzero(np.any(np.diff(cmd, axis=0) != 0, axis=1)) + 1
    assert np.all(changes % 4 == 0)  # commands change only on control ticks (every 4 physics steps)
    # the gains follow the rate: tau_v >= 4 periods, so 250 Hz has a lower bandwidth and holds less tightly
    assert r.setup.info["controller"].gains.bandwidth < 0.6 * CascadeController(af).gains.bandwidth
    fast = fly(af, "hover_hold", duration=1.6, with_crosscheck=False)
    assert fast.metrics["max_position_error_m"] < r.metrics["max_position_error_m"] < 0.1
    with pytest.raises(mjrotor.InputError, match="whole number of physics steps"):
        fly(af, "hover_hold", duration=0.1, params={"rate": 300.0})


def test_tilt_metric_matches_euler_for_a_pure_roll():
    from mjrotor.control.metrics import tilt_deg

    af = mjrotor.load_airframe("x4")
    r = fly(af, "step_xyz", duration=1.0, params={"dx": 1.0, "dy": 0.0, "dz": 0.0}, with_crosscheck=False)
    tilt = tilt_deg(r.trajectory)
    pitch = np.degrees(np.abs(r.trajectory.euler[:, 1]))
    np.testing.assert_allclose(tilt, pitch, atol=1e-6)
    assert math.isclose(r.metrics["max_tilt_deg"], tilt.max())


def test_batched_closed_loop_equals_single_runs():
    from mjrotor.types.state import VehicleState

    af = mjrotor.load_airframe("h6")
    B = 4
    init = hover_start(af)
    fields = ("position", "quaternion", "velocity", "omega_body", "rotor_omega2")
    batch = VehicleState(*(np.repeat(getattr(init, f)[None], B, axis=0) for f in fields))
    batch.position[:, 0] += np.linspace(-0.5, 0.5, B)  # the far ones saturate at first
    traj = BatchSimulator(af, B).run(CascadeController(af, Hold((0.0, 0.0, 1.0))), 1.0, batch)
    for i in range(B):
        one = VehicleState(*(getattr(batch, f)[i].copy() for f in fields))
        single = Simulator(af).run(CascadeController(af, Hold((0.0, 0.0, 1.0))), 1.0, one)
        np.testing.assert_allclose(traj.vehicle(i).position, single.position, rtol=0, atol=1e-12)
