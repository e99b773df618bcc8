"""Gains derived from the airframe: the cascade's poles are where the derivation puts them, and
the controller follows the airframe's motor lag and thrust instead of being tuned per airframe."""

import copy

import numpy as np
import pytest
import yaml

import mjrotor
from mjrotor.control.gains import cascade_gains, derive_gains
from mjrotor.model.airframe import parse_airframe, shipped_airframes
from mjrotor.scenarios.flight import fly
from mjrotor.util.errors import ControlError, InputError


@pytest.mark.parametrize("n, lam_fraction", [(4, 1.0), (4, 0.6), (2, 1.0), (2, 0.5)])
def test_cascade_poles_are_placed(n, lam_fraction):
    tau = 0.009
    lam = lam_fraction / ((n + 1) * tau)
    gains = cascade_gains(tau, n, lam)
    # tau s^(n+1) + s^n + K1 s^(n-1) + K1 K2 s^(n-2) + ... (innermost gain first)
    coeffs = [tau, 1.0] + list(np.cumprod(gains))
    roots = np.sort_complex(np.roots(coeffs))
    expected = np.sort_complex(np.array([-lam] * n + [-(1.0 / tau - n * lam)], dtype=complex))
    np.testing.assert_allclose(roots, expected, atol=2e-3 * lam)  # a repeated root is found to ~1e-3
    with pytest.raises(InputError, match="too fast"):
        cascade_gains(tau, n, 1.5 / ((n + 1) * tau))


def _x4(**changes):
    spec = yaml.safe_load(shipped_airframes()["x4"].read_text())
    spec = copy.deepcopy(spec)
    for key, value in changes.items():
        if key == "mass":
            spec["mass"] = value
        else:
            spec["propulsion"][key] = value
    return parse_airframe(spec, source="x4-variant")


def test_gains_follow_the_motor_lag():
    shipped = derive_gains(mjrotor.load_airframe("x4"))
    assert shipped.design_lag == pytest.approx(0.009) and shipped.bandwidth == pytest.approx(1 / 0.045)
    slow_af = _x4(motor_time_constant=0.05)
    slow = derive_gains(slow_af)
    assert slow.virtual_lag == pytest.approx(0.02) and slow.bandwidth < 0.5 * shipped.bandwidth
    r = fly(slow_af, "step_xyz", duration=2.5, with_crosscheck=False)
    assert r.metrics["overshoot_pct"] < 10 and r.metrics["settling_time_s"] < 2.0
    none = derive_gains(_x4(motor_time_constant=0.0, rotor_inertia=0.0))
    assert none.virtual_lag == pytest.approx(4 * 0.002)  # never faster than 4 control periods
    assert np.all(none.overdrive < 1)  # no lag to undo: the command is only smoothed


def test_too_little_thrust_is_refused():
    with pytest.raises(ControlError, match="1.15 x its weight.*needs more than 1.33 x"):
        fly(_x4(mass=1.6), "hover_hold")
    r = fly(_x4(mass=1.2), "step_xyz", duration=3.0, with_crosscheck=False)  # T/W 1.5 still flies
    assert r.metrics["overshoot_pct"] < 10 and r.metrics["final_position_error_m"] < 0.01
