"""Hover autonomy: against hand calculations, and a simulated hover flight on a discharging battery."""

import copy
import math

import numpy as np
import pytest

import mjrotor
from mjrotor.model.airframe import parse_airframe
from mjrotor.performance.design import analyze
from mjrotor.performance.endurance import simulate_hover_endurance
from mjrotor.propulsion.battery import END_CUTOFF, END_THRUST, END_USABLE

G, RHO, D5 = 9.81, 1.225, 5.0 * 0.0254


def variant(name, battery=None, **top):
    af = mjrotor.load_airframe(name)
    spec = copy.deepcopy(af.spec)
    spec["battery"].update(battery or {})
    for key, value in top.items():
        if key == "omega_max":
            spec["propulsion"]["omega_max"] = value
        else:
            spec[key] = value
    return parse_airframe(spec, source=f"{name} variant")


def x4_hover_power_by_hand():
    """x4 (0.5 kg, 4 x 5030_2: C_T 0.1157, C_P 0.0471), motor 0.75, ESC 0.90, avionics 3 W."""
    b = 0.1157 * RHO * D5**4 / (4 * math.pi**2)
    d = 0.0471 * RHO * D5**5 / (8 * math.pi**3)
    w = math.sqrt(0.5 * G / 4 / b)
    return 4 * d * w**3 / (0.75 * 0.90) + 3.0, w


def test_x4_autonomy_by_hand_flat_ocv():
    """Flat OCV: I = (V - sqrt(V^2 - 4 R P)) / (2 R) is constant and t = usable C / I."""
    af = variant("x4", {"ocv": [[0.0, 3.8], [1.0, 3.8]], "cell_resistance": 0.01})
    p_el, w = x4_hover_power_by_hand()
    v, r = 3 * 3.8, 3 * 0.01
    i = (v - math.sqrt(v * v - 4 * r * p_el)) / (2 * r)
    t = 0.8 * 1500 * 3.6 / i
    a = analyze(af)
    assert a.hover.omega == pytest.approx(w, rel=1e-12)
    assert a.electrical_power == pytest.approx(p_el, rel=1e-12)
    assert a.autonomy.reason == END_USABLE
    assert a.autonomy.time == pytest.approx(t, rel=1e-9)
    assert a.autonomy.current_start == pytest.approx(i, rel=1e-12)
    # Peukert k = 1.05 at the 1-hour reference current: t = usable C / (I (I / I_ref)^0.05)
    a = analyze(variant("x4", {"ocv": [[0.0, 3.8], [1.0, 3.8]], "cell_resistance": 0.01, "peukert_exponent": 1.05}))
    assert a.autonomy.time == pytest.approx(t / (i / (1.5)) ** 0.05, rel=1e-9)
    # the shipped curve lies between the flat curves at its end points' voltages
    shipped = analyze(mjrotor.load_airframe("x4")).autonomy.time
    lo = analyze(variant("x4", {"ocv": [[0.0, 3.73], [1.0, 3.73]]})).autonomy.time
    hi = analyze(variant("x4", {"ocv": [[0.0, 4.2], [1.0, 4.2]]})).autonomy.time
    assert lo < shipped < hi  # more volts, less current for the same power


def _linear_ocv_time(p, v0, k, v_end, capacity, r):
    """t = C / k * integral dv / I(v) with 1/I = (v + sqrt(v^2 - 4 R P)) / (2 P) (closed form)."""
    c = 4 * r * p

    def f(v):
        s = math.sqrt(v * v - c)
        return v * v / 2 + (v * s - c * math.log(v + s)) / 2

    return capacity / (2 * p * k) * (f(v0 + k) - f(v_end))


@pytest.mark.parametrize("case", ["cutoff", "thrust"])
def test_linear_ocv_cutoff_and_thrust_limit_by_hand(case):
    """Linear OCV 3.0 -> 4.2 V: the flight ends where the loaded voltage V_oc - I R reaches the
    cut-off (I = P / V_cut, so V_oc = V_cut + R P / V_cut) or the voltage at which w_max(V) =
    w_max V / V_nom drops to the hover speed."""
    wmax = 2200.0 if case == "cutoff" else 1200.0
    af = variant("x4", {"ocv": [[0.0, 3.0], [1.0, 4.2]], "cell_resistance": 0.04, "usable_fraction": 1.0},
                 omega_max=wmax)  # fmt: skip
    p_el, w = x4_hover_power_by_hand()
    r = 3 * 0.04
    v_cut = 3 * 3.3 if case == "cutoff" else 3 * 3.7 * w / wmax
    v_end = v_cut + r * p_el / v_cut  # open-circuit voltage at the end
    t = _linear_ocv_time(p_el, 3 * 3.0, 3 * 1.2, v_end, 1500 * 3.6, r)
    a = analyze(af)
    assert a.autonomy.reason == (END_CUTOFF if case == "cutoff" else END_THRUST)
    assert a.autonomy.voltage_end == pytest.approx(v_cut, rel=1e-9)
    assert a.autonomy.time == pytest.approx(t, rel=1e-6)


@pytest.mark.parametrize(
    "name, battery, top, reason",
    [
        ("x4", {"capacity_mah": 60, "usable_fraction": 1.0, "cell_resistance": 0.05}, {}, END_CUTOFF),
        ("x4", {"capacity_mah": 60, "usable_fraction": 1.0, "cell_resistance": 0.05}, {"omega_max": 1250.0},
         END_THRUST),
        ("y6", {"capacity_mah": 60, "usable_fraction": 0.8, "cell_resistance": 0.02, "peukert_exponent": 1.05},
         {"coax": {"model": "momentum"}}, END_USABLE),
    ],
)  # fmt: skip
def test_simulated_endurance_agrees_with_analytic(name, battery, top, reason):
    """A hover in MuJoCo (altitude hold, climbing 0.1 m first) with the battery updated every 0.1 s
    from the simulated rotor speeds: voltage sag caps w_max; the flight ends within 2 % of the
    analytic autonomy, for the same reason."""
    af = variant(name, battery, **top)
    r = simulate_hover_endurance(af, battery_period=0.1, start_below=0.1)
    assert r.reason == r.analytic.reason == reason
    assert abs(r.relative_difference) < 0.02
    assert abs(r.time - r.analytic.time) < 0.3  # s: a battery period or two plus the initial climb
    assert abs(r.altitude_error_end) < 1e-3 and r.max_altitude_error <= 0.1 + 1e-9
    # the sag is real: the loaded voltage falls through the flight, the current rises
    assert r.voltage[-1] < r.voltage[0] - 0.3 and r.current[-1] > r.current[0]
    assert np.all(np.diff(r.times) > 0)
