"""Design analyses: closed forms for x4, the coaxial penalty, propeller swaps, the CLI."""

import json
import math

import numpy as np
import pytest

import mjrotor
from mjrotor.cli import analyze as analyze_cli
from mjrotor.performance.design import analyze, with_coax, with_propeller
from mjrotor.propulsion import get_propeller

G = 9.81


def test_x4_closed_forms():
    af = mjrotor.load_airframe("x4")
    a = analyze(af, min_thrust_to_weight=2.5)
    b, d = get_propeller("5030_2").b, get_propeller("5030_2").d
    wmax, m, l = 2200.0, 0.5, 0.1125
    t_max = 4 * b * wmax**2
    assert a.thrust_to_weight == pytest.approx(t_max / (m * G), rel=1e-12)
    assert a.max_vertical_acceleration == pytest.approx(t_max / m - G, rel=1e-12)  # Fig. 7
    assert a.payload == pytest.approx(t_max / (2.5 * G) - m, rel=1e-12)
    w = math.sqrt(m * G / 4 / b)
    assert np.allclose(a.hover.omega, w, rtol=1e-12) and np.allclose(a.hover.throttle, w / wmax, rtol=1e-12)
    assert a.hover.shaft_power_total == pytest.approx(4 * d * w**3, rel=1e-12)
    assert a.grams_per_watt == pytest.approx(m * 1000 * G / 9.80665 / a.electrical_power, rel=1e-12)
    # quad_x: roll torque 2 b w^2 l sin 45 deg over Ixx; yaw 2 d w^2 over Izz
    ixx, iyy, izz = np.diag(af.inertia)
    roll = 2 * b * wmax**2 * l * math.sqrt(0.5)
    assert a.max_angular_acceleration == pytest.approx([roll / ixx, roll / iyy, 2 * d * wmax**2 / izz], rel=1e-12)


def test_coax_penalty_raises_hover_power_by_the_pair_ratio():
    """Y6 pairs run at equal speed (yaw balance), so the momentum model costs exactly
    (2 / (1 + 0.696))^1.5 in shaft power against no interference."""
    free = analyze(with_coax(mjrotor.load_airframe("y6"), "none"))
    wake = with_coax(mjrotor.load_airframe("y6"), "momentum")
    penal = analyze(wake)
    assert wake.coax.name == "momentum"
    ratio = penal.hover.shaft_power_total / free.hover.shaft_power_total
    assert ratio == pytest.approx((2 / 1.696) ** 1.5, rel=1e-9) == wake.coax.pair_power_ratio
    assert penal.autonomy.time < free.autonomy.time
    top = np.array([r.level == "top" for r in wake.rotors])
    assert np.allclose(penal.hover.omega[top], penal.hover.omega[~top], rtol=1e-9)
    assert np.allclose(penal.hover.thrust[~top], 0.696 * penal.hover.thrust[top], rtol=1e-9)


def test_momentum_pair_power_matches_reference_kappa(data_dir):
    """pair_power_ratio at T_l/T_u = 0.696 is the momentum-theory kappa_int at equal total thrust."""
    import csv

    with open(data_dir / "coax_models.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    kappa = float(next(r["value"] for r in rows if r["condition"].startswith("equal thrust")))
    ratio = with_coax(mjrotor.load_airframe("x8"), "momentum").coax.pair_power_ratio
    assert ratio == pytest.approx(kappa, abs=2e-3)


def test_with_propeller_swaps_every_rotor_and_per_level():
    af = with_propeller(mjrotor.load_airframe("h6"), "5040_2")
    assert np.all(af.b == get_propeller("5040_2").b) and np.all(af.omega_max == 2200.0)
    y6 = with_coax(with_propeller(mjrotor.load_airframe("y6"), "5030_2", "5040_2"), "momentum")
    for r in y6.rotors:
        want = "5040_2" if r.level == "bottom" else "5030_2"
        assert r.propulsion.propeller == want and r.propulsion.free_air[0] == get_propeller(want).b
    with pytest.raises(mjrotor.AirframeError, match="propulsion.propeller: unknown propeller 'nope'"):
        with_propeller(mjrotor.load_airframe("x4"), "nope")


def test_analyze_cli(capsys):
    assert analyze_cli.main(["x4", "--prop", "5040_2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["propellers"] == {"all": "5040_2"} and out["n_rotors"] == 4
    assert out["autonomy_min"] > 0 and out["thrust_to_weight"] > 1
    for key in ("electrical_power_w", "grams_per_watt", "payload_kg", "max_vertical_acceleration_m_s2",
                "max_angular_acceleration_rad_s2", "hover"):  # fmt: skip
        assert key in out
    assert analyze_cli.main(["h6"]) == 0
    text = capsys.readouterr().out
    assert "hover autonomy:" in text and "thrust-to-weight" in text and "Fig. 7" in text
    assert analyze_cli.main(["x4", "--prop", "5030_22"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "propulsion.propeller" in err and "did you mean '5030_2'" in err
    assert analyze_cli.main(["x4", "--coax", "momentum"]) == 2
    assert "coaxial pairs only" in capsys.readouterr().err
