"""What tells airframes apart on one mission: the summary and --json of x4 and h6 differ in the
rotor, power, margin and gust figures, and say why their tracking does not."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjrotor.cli.main import main
from mjrotor.model.airframe import load_airframe
from mjrotor.performance.demand import rotor_metrics, saturated_samples
from mjrotor.scenarios.flight import fly

SHORT = ["--duration", "4", "--no-record", "--no-crosscheck"]


def report(capsys, *argv: str) -> dict:
    assert main(["run", *argv, "--json", *SHORT]) == 0
    return json.loads(capsys.readouterr().out)


def test_x4_and_h6_differ_in_the_new_metrics_and_say_why_tracking_does_not(capsys):
    x4, h6 = report(capsys, "x4"), report(capsys, "h6")
    figures = {
        "peak rotor speed": lambda r: r["metrics"]["peak_rotor_speed_fraction"],
        "energy": lambda r: r["metrics"]["energy_j"],
        "mean electrical power": lambda r: r["metrics"]["mean_electrical_power_w"],
        "peak electrical power": lambda r: r["metrics"]["peak_electrical_power_w"],
        "roll margin": lambda r: min(r["hover_margins"]["roll_torque_nm"]),
        "yaw margin": lambda r: min(r["hover_margins"]["yaw_torque_nm"]),
        "gust response": lambda r: r["gust_response"]["max_position_error_m"],
    }
    differ = [k for k, f in figures.items() if abs(f(x4) - f(h6)) > 0.01 * max(abs(f(x4)), abs(f(h6)))]
    assert len(differ) >= 3, differ
    assert x4["metrics"]["time_saturated_s"] == h6["metrics"]["time_saturated_s"] == 0
    for r in (x4, h6):
        assert r["tracking_note"].startswith("tracking: no rotor saturated, and the controller inverts")
        assert r["model"]["name"] == "full" and r["mjrotor_version"]
    # the same mission without the drag the controller does not model: the tracking is the same
    x4p, h6p = report(capsys, "x4", "--model", "paper"), report(capsys, "h6", "--model", "paper")
    assert x4p["metrics"]["max_position_error_m"] == pytest.approx(h6p["metrics"]["max_position_error_m"], rel=1e-4)
    assert "is the same on every airframe that does not saturate" in x4p["tracking_note"]


def test_saturation_and_energy_of_a_flight_by_hand():
    af = load_airframe("x4")
    r = fly(af, "hover", duration=0.2, with_crosscheck=False)
    m = rotor_metrics(af, r.trajectory)
    w = r.trajectory.omega
    assert m["peak_rotor_speed_fraction"] == pytest.approx(float(np.max(w / af.omega_max)), rel=1e-12)
    assert m["time_saturated_s"] == 0.0
    p = af.power.electrical_power(np.sum(af.d * w**3, axis=1))
    assert m["energy_j"] == pytest.approx(float(np.trapezoid(p, r.trajectory.time)), rel=1e-9)
    # a command at w_max, or at 0 beside a spinning rotor, is saturated; every rotor off is not
    cmd = np.array([[af.omega_max[0], 1000, 1000, 1000], [0.0, 1000, 1000, 1000], [0.0, 0, 0, 0],
                    [900, 1000, 1000, 1000]])
    assert saturated_samples(af, cmd).tolist() == [True, True, False, False]
