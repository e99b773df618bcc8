"""Airframe propulsion sections: named propeller, per-level propellers, coax wake, power, battery."""

import numpy as np
import pytest

import mjrotor
from mjrotor import AirframeError
from mjrotor.model.cas import cas_matrix
from mjrotor.propulsion import get_propeller

QUAD = """\
name: t
mass: 0.5
inertia: [1.0e-3, 1.0e-3, 2.0e-3]
layout: quad_x
arm_length: 0.1
propulsion:
  propeller: PROP
  omega_max: 2000
"""

Y6 = """\
name: y6t
mass: 0.6
inertia: [1.9e-3, 2.0e-3, 3.7e-3]
layout: hex_cox
arm_length: 0.12
coax_spacing: 0.04
propulsion: {propeller: "5030_2", omega_max: 2200}
EXTRA"""

BATTERY = """\
power: {motor_efficiency: 0.75, esc_efficiency: 0.9, avionics_power: 3.0}
battery:
  cells: 3
  capacity_mah: 1500
  cell_resistance: 0.01
"""


def load(tmp_path, text):
    p = tmp_path / "af.yaml"
    p.write_text(text)
    return mjrotor.load_airframe(p)


def error_of(tmp_path, text) -> AirframeError:
    with pytest.raises(AirframeError) as info:
        load(tmp_path, text)
    assert str(tmp_path / "af.yaml") in str(info.value)
    return info.value


def test_named_propeller_gives_b_d_and_explicit_values_override(tmp_path):
    p = get_propeller("5040_2")
    af = load(tmp_path, QUAD.replace("PROP", '"5040_2"'))
    assert np.all(af.b == p.b) and np.all(af.d == p.d)
    assert {r.propulsion.propeller for r in af.rotors} == {"5040_2"}
    af = load(tmp_path, QUAD.replace("PROP", "5040_2"))  # unquoted: YAML's int 50402
    assert np.all(af.b == p.b)
    af = load(tmp_path, QUAD.replace("PROP", '"5040_2"\n  b: 1.5e-6'))
    assert np.all(af.b == 1.5e-6) and np.all(af.d == p.d)


def test_shipped_airframes_name_their_propeller():
    b, d = get_propeller("5030_2").b, get_propeller("5030_2").d
    for name in mjrotor.shipped_airframes():
        af = mjrotor.load_airframe(name)
        assert {r.propulsion.propeller for r in af.rotors} == {"5030_2"}, name
        assert np.all(af.b_isolated == b) and np.all(af.d_isolated == d), name
        assert af.power is not None and af.battery is not None, name


def test_unknown_propeller_names_file_line_field(tmp_path):
    err = error_of(tmp_path, QUAD.replace("PROP", "5030-2"))
    assert err.path == "propulsion.propeller" and err.line == 7
    assert "unknown propeller '5030-2'" in str(err) and "did you mean '5030_2'" in str(err)
    assert "4045_2_BN" in str(err)  # lists the known names


def test_coax_wake_penalty_on_bottom_rotors_everywhere(tmp_path):
    af = load(tmp_path, Y6.replace("EXTRA", "coax: {model: momentum}\n"))
    bottom = np.array([r.level == "bottom" for r in af.rotors])
    b0 = get_propeller("5030_2").b
    assert bottom.sum() == 3
    assert np.all(af.b[bottom] == b0 * 0.696) and np.all(af.b[~bottom] == b0)
    assert np.all(af.b_isolated == b0) and np.all(af.d == af.d_isolated)
    # Gamma_B and the MJCF actuators see the penalised b (one source of truth)
    assert np.allclose(cas_matrix(af)[2], af.b, rtol=0, atol=0)
    model = mjrotor.build_model(af)
    assert np.all(model.actuator_gear[:, 2] == af.b)
    # a coax section without a model is momentum theory; factors can be given
    af = load(tmp_path, Y6.replace("EXTRA", "coax: {thrust_factor: 0.8, torque_factor: 1.1}\n"))
    assert np.allclose(af.b[bottom], 0.8 * b0, rtol=1e-15) and np.allclose(af.d[bottom], 1.1 * af.d_isolated[bottom])
    # no section: no penalty (the geometric Gamma_B)
    af = load(tmp_path, Y6.replace("EXTRA", ""))
    assert np.all(af.b == b0) and af.coax is not None and af.coax.name == "none"


def test_per_level_propellers(tmp_path):
    extra = 'propulsion_bottom: {propeller: "5040_2"}\ncoax: {model: momentum}\n'
    af = load(tmp_path, Y6.replace("EXTRA", extra))
    top, low = get_propeller("5030_2"), get_propeller("5040_2")
    for r in af.rotors:
        want = (low.b * 0.696, low.d, "5040_2") if r.level == "bottom" else (top.b, top.d, "5030_2")
        assert r.propulsion.b == pytest.approx(want[0], rel=1e-15) and r.propulsion.d == want[1]
        assert r.propulsion.propeller == want[2] and r.propulsion.omega_max == 2200


@pytest.mark.parametrize(
    "text, path, words",
    [
        (QUAD.replace("PROP", '"5030_2"') + "coax: {model: momentum}\n", "coax", ["coaxial pairs only"]),
        (QUAD.replace("PROP", '"5030_2"') + 'propulsion_bottom: {propeller: "5040_2"}\n', "propulsion_bottom",
         ["no bottom rotors"]),
        (Y6.replace("EXTRA", "coax: {model: leishman}\n"), "coax.model", ["unknown coax model", "momentum"]),
        (Y6.replace("EXTRA", "coax: {thrust_factor: 1.3}\n"), "coax.thrust_factor", ["(0, 1]"]),
        (Y6.replace("EXTRA", BATTERY.replace("capacity_mah", "capacity")), "battery.capacity",
         ["did you mean 'capacity_mah'"]),
        (Y6.replace("EXTRA", BATTERY.replace("cells: 3", "cells: 2.5")), "battery.cells", ["whole number"]),
        (Y6.replace("EXTRA", BATTERY + "  usable_fraction: 1.2\n"), "battery.usable_fraction", ["(0, 1]"]),
        (Y6.replace("EXTRA", BATTERY + "  peukert_exponent: 2\n"), "battery.peukert_exponent", ["[1, 1.5]"]),
        (Y6.replace("EXTRA", BATTERY + "  cutoff_cell_voltage: 4.5\n"), "battery.cutoff_cell_voltage",
         ["not below the full-charge"]),
        (Y6.replace("EXTRA", BATTERY + "  ocv: [[0, 3.9], [1, 3.5]]\n"), "battery.ocv", ["must not fall"]),
        (Y6.replace("EXTRA", BATTERY + "  ocv: [[0.1, 3.5], [1, 3.9]]\n"), "battery.ocv", ["from 0 to 1"]),
        (Y6.replace("EXTRA", BATTERY.replace("0.9,", "1.4,")), "power.esc_efficiency", ["(0, 1]"]),
        (Y6.replace("EXTRA", BATTERY.replace("avionics_power: 3.0", "avionics_power: -1")), "power.avionics_power",
         ["non-negative"]),
        (Y6.replace("EXTRA", BATTERY.replace("motor_efficiency: 0.75, ", "")), "power.motor_efficiency",
         ["missing"]),
    ],
)  # fmt: skip
def test_bad_sections(tmp_path, text, path, words):
    err = error_of(tmp_path, text)
    assert err.path == path, str(err)
    for w in words:
        assert w in str(err), str(err)
    if "missing" not in words:
        assert err.line is not None


def test_battery_and_power_values(tmp_path):
    af = load(tmp_path, Y6.replace("EXTRA", BATTERY + "  peukert_exponent: 1.05\n"))
    bat = af.battery
    assert bat.cells == 3 and bat.capacity == pytest.approx(1500 * 3.6) and bat.resistance == pytest.approx(0.03)
    assert bat.usable_fraction == 0.8 and bat.peukert_exponent == 1.05 and bat.nominal_voltage == pytest.approx(11.1)
    assert float(bat.open_circuit_voltage(1.0)) == pytest.approx(3 * 4.2)
    assert af.power.efficiency == pytest.approx(0.675) and af.power.avionics_power == 3.0
