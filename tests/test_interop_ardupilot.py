"""ArduPilot export: the factors against ArduPilot's own frame tables, normalised as ArduPilot does.

The tables below are copied from ArduPilot's libraries/AP_Motors/AP_MotorsMatrix.cpp (ArduPilot/ardupilot,
GPL-3.0; the copy read has the functions setup_quad_matrix, setup_hexa_matrix, setup_octa_matrix,
setup_octaquad_matrix and setup_y6_matrix), with AP_MotorsMatrix.h's
``AP_MOTORS_MATRIX_YAW_FACTOR_CW -1`` and ``..._CCW 1``. ArduPilot turns a ``MotorDef`` row
``{angle, yaw, order}`` into ``add_motor_raw(roll = cos(angle + 90 deg), pitch = cos(angle), yaw, order)``
(AP_MotorsMatrix::add_motor), then ``normalise_rpy_factors()`` scales roll, pitch and yaw each to a
largest magnitude of 0.5 and throttle to a largest value of 1. Both steps are written again here.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from mjrotor.cli import main as cli
from mjrotor.interop.ardupilot import builtin_frame, motor_factors, to_ardupilot_lua
from mjrotor.interop.px4 import from_px4
from mjrotor.model.airframe import load_airframe, parse_airframe

CW, CCW = -1.0, 1.0
# (angle_degrees, yaw_factor, testing_order) per motor, in motor order
QUAD_PLUS = [(90, CCW, 2), (-90, CCW, 4), (0, CW, 1), (180, CW, 3)]  # setup_quad_matrix, MOTOR_FRAME_TYPE_PLUS
QUAD_X = [(45, CCW, 1), (-135, CCW, 3), (-45, CW, 4), (135, CW, 2)]  # setup_quad_matrix, MOTOR_FRAME_TYPE_X
HEXA_PLUS = [(0, CW, 1), (180, CCW, 4), (-120, CW, 5), (60, CCW, 2), (-60, CCW, 6), (120, CW, 3)]  # setup_hexa_matrix
HEXA_X = [(90, CW, 2), (-90, CCW, 5), (-30, CW, 6), (150, CCW, 3), (30, CCW, 1), (-150, CW, 4)]  # setup_hexa_matrix
OCTA_PLUS = [  # setup_octa_matrix, MOTOR_FRAME_TYPE_PLUS
    (0, CW, 1), (180, CW, 5), (45, CCW, 2), (135, CCW, 4), (-45, CCW, 8), (-135, CCW, 6), (-90, CW, 7), (90, CW, 3),
]  # fmt: skip
OCTA_X = [  # setup_octa_matrix, MOTOR_FRAME_TYPE_X
    (22.5, CW, 1), (-157.5, CW, 5), (67.5, CCW, 2), (157.5, CCW, 4),
    (-22.5, CCW, 8), (-112.5, CCW, 6), (-67.5, CW, 7), (112.5, CW, 3),
]  # fmt: skip
OCTAQUAD_X = [  # setup_octaquad_matrix, MOTOR_FRAME_TYPE_X
    (45, CCW, 1), (-45, CW, 7), (-135, CCW, 5), (135, CW, 3), (-45, CCW, 8), (45, CW, 2), (135, CCW, 4), (-135, CW, 6),
]  # fmt: skip
# setup_y6_matrix, MOTOR_FRAME_TYPE_Y6B: MotorDefRaw rows (roll, pitch, yaw, testing_order)
Y6B_RAW = [(-1.0, 0.5, CW, 1), (-1.0, 0.5, CCW, 2), (0.0, -1.0, CW, 3), (0.0, -1.0, CCW, 4), (1.0, 0.5, CW, 5),
           (1.0, 0.5, CCW, 6)]  # fmt: skip

# mjrotor layout -> (ArduPilot table, FRAME_CLASS, FRAME_TYPE) (AP_Motors_Class.h: QUAD 1, HEXA 2, OCTA 3,
# OCTAQUAD 4, Y6 5; PLUS 0, X 1, Y6B 10)
TABLES = {
    "quad_plus": (QUAD_PLUS, 1, 0),
    "quad_x": (QUAD_X, 1, 1),
    "hex_plus": (HEXA_PLUS, 2, 0),
    "hex_x": (HEXA_X, 2, 1),
    "octa_plus": (OCTA_PLUS, 3, 0),
    "octa_x": (OCTA_X, 3, 1),
    "octa_cox": (OCTAQUAD_X, 4, 1),
    "hex_cox": (Y6B_RAW, 5, 10),
}
SHIPPED = {"x4": "quad_x", "quad_plus": "quad_plus", "h6": "hex_x", "hex_plus": "hex_plus", "o8": "octa_x",
           "octa_plus": "octa_plus", "y6": "hex_cox", "x8": "octa_cox"}  # fmt: skip


def raw_factors(table) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """roll, pitch, yaw, testing order as add_motor / add_motors_raw set them."""
    if len(table[0]) == 4:  # MotorDefRaw
        roll, pitch, yaw, order = (np.array(c, dtype=float) for c in zip(*table, strict=True))
        return roll, pitch, yaw, order.astype(int)
    angle, yaw, order = (np.array(c, dtype=float) for c in zip(*table, strict=True))
    roll = np.cos(np.radians(angle + 90.0))
    pitch = np.cos(np.radians(angle))
    return roll, pitch, yaw, order.astype(int)


def ap_normalise(*factors: np.ndarray, throttle: np.ndarray | None = None) -> list[np.ndarray]:
    """AP_MotorsMatrix::normalise_rpy_factors."""
    out = [0.5 * f / np.max(np.abs(f)) if np.max(np.abs(f)) > 0 else f for f in factors]
    if throttle is not None:
        out.append(np.maximum(0.0, throttle / np.max(np.maximum(0.0, throttle))))
    return out


def expected(layout: str, thrust_multiplier=None, torque_multiplier=None) -> np.ndarray:
    """The table's normalised factors (rows roll, pitch, yaw, throttle); with per-motor multipliers
    (a layer's weaker rotors, as ArduPilot's X8-corotating example scales a layer) before normalising."""
    roll, pitch, yaw, _ = raw_factors(TABLES[layout][0])
    n = len(roll)
    kt = np.ones(n) if thrust_multiplier is None else thrust_multiplier
    kq = np.ones(n) if torque_multiplier is None else torque_multiplier
    r, p, y, t = ap_normalise(roll * kt, pitch * kt, yaw * kq, throttle=kt.astype(float))
    return np.stack([r, p, y, t])


def layout_airframe(layout: str, arm: float = 0.37):
    spec = {"name": layout, "mass": 2.0, "inertia": [0.03, 0.03, 0.05], "layout": layout, "arm_length": arm,
            "propulsion": {"b": 2.0e-6, "d": 3.0e-8, "omega_max": 900.0}}  # fmt: skip
    if layout in ("hex_cox", "octa_cox"):
        spec["coax_spacing"] = 0.06
    return parse_airframe(spec, allow_infeasible=True)  # geometry only: never flown


@pytest.mark.parametrize("layout", list(TABLES))
def test_factors_equal_ardupilot_tables(layout):
    af = layout_airframe(layout)
    f = motor_factors(af)
    np.testing.assert_allclose(f.stacked(), expected(layout), rtol=0, atol=1e-12)
    assert list(f.testing_order) == list(raw_factors(TABLES[layout][0])[3])
    match = builtin_frame(af)
    assert match is not None and match.same_factors
    assert (match.frame_class, match.frame_type) == TABLES[layout][1:]


@pytest.mark.parametrize("name", list(SHIPPED))
def test_shipped_airframes_against_the_tables(name):
    af = load_airframe(name)
    layout = SHIPPED[name]
    f = motor_factors(af)
    if af.coax is None:
        np.testing.assert_allclose(f.stacked(), expected(layout), rtol=0, atol=1e-12)
        return
    # coaxial frames: the bottom rotors work in the top rotors' wake (b, d multiplied by the coax model)
    kt = np.array([af.coax.thrust_factor if r.level == "bottom" else 1.0 for r in af.rotors])
    kq = np.array([af.coax.torque_factor if r.level == "bottom" else 1.0 for r in af.rotors])
    assert np.any(kt < 1.0)
    np.testing.assert_allclose(f.stacked(), expected(layout, kt, kq), rtol=0, atol=1e-12)
    match = builtin_frame(af)
    assert match is not None and not match.same_factors and (match.frame_class, match.frame_type) == TABLES[layout][1:]


def test_signs_follow_ardupilot_conventions():
    # one rotor front-right of a quad: a right roll (right side down) lowers it, nose-up raises it;
    # a CCW rotor yaws the body nose-right, so its yaw factor is positive
    af = layout_airframe("quad_x")
    f = motor_factors(af)
    assert af.rotors[0].name == "front_right" and af.rotors[0].spin == -1
    assert f.roll[0] < 0 < f.pitch[0] and f.yaw[0] > 0


def _lua_rows(text: str) -> np.ndarray:
    rows = re.findall(r"^MotorsMatrix:add_motor_raw\(([^)]*)\)", text, re.M)
    return np.array([[float(x) for x in r.split(",")] for r in rows])


@pytest.mark.parametrize("layout", list(TABLES))
def test_lua_script_carries_the_factors(layout):
    af = layout_airframe(layout)
    text = to_ardupilot_lua(af)
    rows = _lua_rows(text)
    n = af.n_rotors
    assert rows.shape == (n, 5)
    assert list(rows[:, 0]) == list(range(n))  # 0-based motor numbers
    np.testing.assert_allclose(rows[:, 1:4].T, expected(layout)[:3], rtol=0, atol=5e-9)  # 9 significant digits
    assert list(rows[:, 4].astype(int)) == list(raw_factors(TABLES[layout][0])[3])
    assert f"assert(MotorsMatrix:init({n})," in text
    assert "set_throttle_factor" not in text  # all rotors alike
    cls, typ = TABLES[layout][1:]
    assert f"set FRAME_CLASS {cls} " in text and f"FRAME_TYPE {typ} " in text


def test_lua_script_of_a_coaxial_frame_sets_throttle_factors():
    af = load_airframe("y6")
    text = to_ardupilot_lua(af)
    factors = dict(re.findall(r"set_throttle_factor\((\d+), ([0-9.e-]+)\)", text))
    assert len(factors) == 6
    bottom = [i for i, r in enumerate(af.rotors) if r.level == "bottom"]
    for i in range(6):
        want = af.coax.thrust_factor if i in bottom else 1.0
        assert math.isclose(float(factors[str(i)]), want, abs_tol=5e-9)
    assert "FRAME_CLASS 5 (Y6)" in text and "whose factors assume a symmetric frame" in text


def test_asymmetric_px4_quad_is_like_quad_x_with_its_own_factors():
    # the PX4 SITL quad: x500-like arms of 0.245 m and 0.1875 m sideways, 0.1515 m fore and aft
    rotors = [(0.1515, 0.245), (-0.1515, -0.1875), (0.1515, -0.245), (-0.1515, 0.1875)]
    params = {"CA_AIRFRAME": 0, "CA_ROTOR_COUNT": 4}
    names = ("PX", "PY", "PZ", "AX", "AY", "AZ", "CT", "KM")
    for i, ((x, y), km) in enumerate(zip(rotors, (0.05, 0.05, -0.05, -0.05), strict=True)):
        values = (x, y, 0.0, 0.0, 0.0, -1.0, 6.5, km)
        params.update({f"CA_ROTOR{i}_{k}": v for k, v in zip(names, values, strict=True)})
    af = from_px4(params, omega_max=1000.0, mass=1.5, inertia=[0.03, 0.03, 0.05])
    f = motor_factors(af)
    # roll factor ~ -PY, normalised by the largest |PY| = 0.245; pitch ~ PX, all |PX| equal
    np.testing.assert_allclose(f.roll, [-0.5, 0.5 * 0.1875 / 0.245, 0.5, -0.5 * 0.1875 / 0.245], rtol=0, atol=1e-12)
    np.testing.assert_allclose(f.pitch, [0.5, -0.5, 0.5, -0.5], rtol=0, atol=1e-12)
    match = builtin_frame(af)
    assert match is not None and (match.frame_class, match.frame_type) == (1, 1) and not match.same_factors
    assert match.max_difference == pytest.approx(0.5 - 0.5 * 0.1875 / 0.245)


def test_export_ardupilot_cli(tmp_path, capsys):
    out = tmp_path / "h6.lua"
    assert cli.main(["export", "ardupilot", "h6", "-o", str(out)]) == 0
    assert "FRAME_CLASS 2, FRAME_TYPE 1" in capsys.readouterr().err
    np.testing.assert_allclose(_lua_rows(out.read_text())[:, 1:4].T, expected("hex_x")[:3], rtol=0, atol=5e-9)
