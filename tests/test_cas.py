"""CAS matrix Gamma_B (eq. 16) against MuJoCo, PX4's layouts, rank and hover."""

import re

import mujoco
import numpy as np
import pytest
from conftest import DATA, FLAT, SHIPPED

import mjrotor
from mjrotor.model.cas import cas_matrix, hover_allocation, independent_rows, matrix_rank, summarize
from mjrotor.model.layouts import LAYOUTS


def _quat_to_R(q):
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    return R.reshape(3, 3)


def actuator_columns(model, data):
    """Body-frame generalised force of each actuator at unit command (mj_forward)."""
    cols = []
    R = _quat_to_R(data.qpos[3:7])
    for i in range(model.nu):
        data.ctrl[:] = 0
        data.act[:] = 0
        if model.actuator_dyntype[i] == mujoco.mjtDyn.mjDYN_NONE:
            data.ctrl[i] = 1.0
        else:
            data.act[model.actuator_actadr[i]] = 1.0
        mujoco.mj_forward(model, data)
        f = data.qfrc_actuator.copy()
        cols.append(np.r_[R.T @ f[:3], f[3:6]])  # linear part is world frame, angular body frame
    return np.array(cols).T


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("attitude", ["identity", "random"])
def test_mujoco_actuators_equal_cas(name, attitude):
    af = mjrotor.load_airframe(name)
    gamma = cas_matrix(af)
    model = mjrotor.build_model(af)
    data = mujoco.MjData(model)
    if attitude == "random":
        rng = np.random.default_rng(7)
        q = rng.normal(size=4)
        data.qpos[3:7] = q / np.linalg.norm(q)
        data.qpos[:3] = rng.normal(size=3)
    cols = actuator_columns(model, data)
    # relative to each column's size (the rotated force picks up ~1e-23 rounding where Gamma is 0)
    scale = np.abs(gamma).max(axis=0, keepdims=True)
    assert np.max(np.abs(cols - gamma) / scale) < 1e-12


def _px4_tables():
    text = (DATA / "px4_layouts.md").read_text()
    tables = {}
    for block in re.split(r"\n### ", text)[1:]:
        header = block.split("\n", 1)[0]
        key = header.split("(")[0].split("—")[-1].strip()
        pattern = r"^\| (\d+) \| (\w+) \| ([+-][\d.]+) \| ([+-][\d.]+) \| .*? \| (CW|CCW) \| ([+-]1) \|"
        rows = re.findall(pattern, block, re.M)
        matrix = re.search(r"```\n(.*?)```", block, re.S).group(1)
        numbers = [float(x) for x in re.findall(r"-?\d+\.\d*", matrix)]
        tables[key] = (rows, np.array(numbers).reshape(4, -1))
    return tables


PX4_NAMES = ["quad_x", "hex_x", "hex_plus", "octa_x", "octa_plus", "hex_cox", "octa_cox"]


@pytest.mark.parametrize("layout", PX4_NAMES)
def test_layouts_match_px4(layout):
    rows, px4_gamma = _px4_tables()[layout]
    spec = {
        "mass": 1.0, "inertia": [0.01, 0.01, 0.02], "layout": layout, "arm_length": 1.0,
        "propulsion": {"b": 1.0, "d": 0.05, "omega_max": 1.0},
    }
    if layout.endswith("cox"):
        spec["coax_spacing"] = 0.2
    af = mjrotor.parse_airframe(spec, allow_infeasible=True)  # geometry only: never flown
    assert af.n_rotors == len(rows) == len(LAYOUTS[layout])
    for rotor, (_num, name, x_frd, y_frd, spin, p) in zip(af.rotors, rows, strict=True):
        assert rotor.name == name
        assert rotor.position[0] == pytest.approx(float(x_frd), abs=6e-5)
        assert rotor.position[1] == pytest.approx(-float(y_frd), abs=6e-5)  # FRD -> FLU
        assert rotor.spin == int(p) == (1 if spin == "CW" else -1)
    gamma = cas_matrix(af)[2:]
    assert np.allclose(gamma, px4_gamma, atol=6e-4)  # the reference prints 3 decimals
    assert np.all(cas_matrix(af)[:2] == 0)


def test_quad_plus_matches_ardupilot_order():
    af = mjrotor.load_airframe("quad_plus")
    # ArduPilot/PX4 quad +: 1 right CCW, 2 left CCW, 3 front CW, 4 rear CW
    expected = [((0, -1), -1), ((0, 1), -1), ((1, 0), 1), ((-1, 0), 1)]
    for rotor, (xy, spin) in zip(af.rotors, expected, strict=True):
        assert np.allclose(rotor.position[:2] / af.arm_length, xy, atol=1e-12)
        assert rotor.spin == spin


@pytest.mark.parametrize("name", SHIPPED)
def test_rank(name):
    af = mjrotor.load_airframe(name)
    gamma = cas_matrix(af)
    expected = 6 if name == "hex_tilted" else 4
    assert matrix_rank(gamma) == expected
    if name != "hex_tilted":
        assert independent_rows(gamma) == (2, 3, 4, 5)
        assert summarize(af).missing == ()


def test_single_spin_direction_lacks_yaw():
    spec = {
        "name": "all_cw", "mass": 0.5, "inertia": [1e-3, 1e-3, 2e-3],
        "rotors": [{"angle_deg": a, "arm": 0.1, "spin": "cw"} for a in (45, 135, 225, 315)],
        "propulsion": {"b": 1e-6, "d": 1e-8, "omega_max": 2000},
    }
    with pytest.raises(mjrotor.AirframeError, match="cannot set the yaw torque Tpsi independently"):
        mjrotor.parse_airframe(spec)  # refused on load: the controller could not hold its yaw
    af = mjrotor.parse_airframe(spec, allow_infeasible=True)
    assert af.infeasible and "yaw torque Tpsi" in af.infeasible[0]
    s = summarize(af)
    assert s.rank == 3
    assert s.missing == ("Tpsi",)
    assert "yaw torque" in s.describe()


@pytest.mark.parametrize("name", FLAT)
def test_hover_equal_speeds_and_still(name):
    af = mjrotor.load_airframe(name)
    hover = hover_allocation(af)
    if np.all(af.b == af.b[0]):
        assert np.allclose(hover.omega2, hover.omega2[0], rtol=1e-12)
    else:  # coaxial wake: the bottom rotors' b is penalised; each level spins at its own equal speed
        assert name in ("y6", "x8") and af.coax is not None
        for level in ("top", "bottom"):
            w2 = hover.omega2[[r.level == level for r in af.rotors]]
            assert np.allclose(w2, w2[0], rtol=1e-12)
    assert np.allclose(hover.achieved, [0, 0, af.weight, 0, 0, 0], atol=1e-12 * af.weight)
    model = mjrotor.build_model(af)
    data = mujoco.MjData(model)
    data.ctrl[:] = hover.omega2
    data.act[:] = hover.omega2
    start = data.qpos[:3].copy()
    mujoco.mj_step(model, data, nstep=int(round(10.0 / model.opt.timestep)))
    assert np.max(np.abs(data.qpos[:3] - start)) < 1e-9


def test_authority_closed_form():
    af = mjrotor.load_airframe("x4")
    a = mjrotor.control_authority(af)
    w2 = af.omega_max[0] ** 2
    b, d, l = af.b[0], af.d[0], af.arm_length
    assert a.max_thrust_n == pytest.approx(4 * b * w2, rel=1e-12)
    assert a.max_roll_torque_nm == pytest.approx(2 * b * w2 * l * np.sqrt(0.5), rel=1e-12)
    assert a.max_yaw_torque_nm == pytest.approx(2 * d * w2, rel=1e-12)


def test_tilted_axis_from_tilt_deg():
    af = mjrotor.load_airframe("hex_tilted")
    for rotor in af.rotors:
        assert np.linalg.norm(rotor.axis) == pytest.approx(1.0, abs=1e-15)
        assert np.degrees(np.arccos(rotor.axis[2])) == pytest.approx(20.0, abs=1e-9)
        # tilted about the arm: the axis stays perpendicular to the arm direction
        assert abs(rotor.axis[:2] @ rotor.position[:2]) < 1e-15
