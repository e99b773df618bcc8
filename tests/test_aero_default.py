"""Aerodynamics on by default: every shipped airframe carries the estimated coefficients, wind and
drag act on it, the paper's idealised model is one switch away, and a wind that could not act is
refused."""

from __future__ import annotations

import copy
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import FLAT, SHIPPED

import mjrotor
from mjrotor.cli.main import main
from mjrotor.model.aerodynamics import rotor_aero
from mjrotor.model.airframe import load_airframe, parse_airframe
from mjrotor.model.cas import cas_matrix, hover_allocation
from mjrotor.physics import newton_euler as ne
from mjrotor.physics.analytic import parameter_row
from mjrotor.physics.wind import Wind, parse_wind_argument
from mjrotor.propulsion.database import get_propeller
from mjrotor.scenarios.flight import fly
from mjrotor.util.constants import AIR_DENSITY
from mjrotor.util.errors import InputError
from mjrotor.util.rotations import quat_to_matrix

ROOT = Path(__file__).resolve().parents[1]
AIRFRAME_FILES = [*sorted((ROOT / "airframes").glob("*.yaml")), ROOT / "examples" / "my_hex.yaml",
                  ROOT / "examples" / "x4_skids.yaml"]


def test_every_shipped_airframe_carries_the_estimate():
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import aero_coefficients
    finally:
        sys.path.pop(0)
    for path in AIRFRAME_FILES:
        af = load_airframe(path)
        assert af.rotors[0].propulsion.k_d > 0 and af.rotors[0].propulsion.k_z > 0 and af.drag.active, path.name
        assert aero_coefficients.differences(path) == [], path.name


def test_the_inflow_coefficient_is_the_slope_of_the_bemt_thrust():
    """k_z = -dT/dV / w, against the blade-element momentum solution solved at two climb speeds
    (an independent route to the gust response the estimate uses in closed form)."""
    est = rotor_aero("5030_2")
    sa, theta, R = est.sigma_a, est.blade_pitch, est.radius

    def thrust_coefficient(lam_c: float) -> float:
        # C_T = (sigma a / 2)(theta / 3 - (lam_c + lam_i) / 2) and C_T = 2 lam_i (lam_c + lam_i)
        a, b = 2.0, 2.0 * lam_c + sa / 4.0
        c = -(sa / 2.0) * (theta / 3.0 - lam_c / 2.0)
        lam_i = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
        return 2.0 * lam_i * (lam_c + lam_i)

    h = 1e-6
    slope = (thrust_coefficient(h) - thrust_coefficient(-h)) / (2 * h)
    k_z = -AIR_DENSITY * math.pi * R**3 * slope
    assert est.k_z == pytest.approx(k_z, rel=1e-6)
    assert thrust_coefficient(0.0) == pytest.approx(est.ct, rel=1e-9)  # sigma a reproduces the measured C_T
    prop = get_propeller("5030_2")
    assert est.ct == pytest.approx(4 * prop.ct / math.pi**3, rel=1e-12)


def analytic_drag(af, air_speed: float) -> np.ndarray:
    """The E-frame aerodynamic force of the analytic model on the level vehicle at the hover rotor
    speeds in an air flow of ``air_speed`` along x (the wrench less Gamma_B Omega)."""
    prm = parameter_row(af)
    w = np.sqrt(np.clip(hover_allocation(af).omega2, 0.0, None))
    y = np.zeros(13 + af.n_rotors)
    y[13:] = w
    level = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    f = ne.wrench(y, 13, 1.0, level, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), w, np.array([air_speed, 0.0, 0.0]), prm,
                  np.zeros(13 + af.n_rotors), 0)
    return np.array(f[:3]) - (cas_matrix(af) @ w**2)[:3]


@pytest.mark.parametrize("name", FLAT)
def test_hover_in_a_steady_wind_tilts_to_the_drag_trim(name):
    """mjrotor run NAME --scenario hover_hold --wind 5,0,0: the steady tilt is atan(D_h / (m g - D_v)),
    D the analytic model's drag at 5 m/s and the hover rotor speeds, within 5 % (a flat frame: one
    that can push sideways only by tilting; hex_tilted, fully actuated, is not one)."""
    af = load_airframe(name)
    D = analytic_drag(af, 5.0)
    assert D[0] > 0.05  # the air pushes downwind
    expected = math.atan(math.hypot(D[0], D[1]) / (af.weight - D[2]))
    tr = fly(af, "hover_hold", wind=Wind.constant([5.0, 0.0, 0.0]), with_crosscheck=False).trajectory
    assert np.linalg.norm(tr.velocity[-1]) < 1e-4  # settled
    R = quat_to_matrix(tr.quaternion[-1])
    assert math.acos(min(R[2, 2], 1.0)) == pytest.approx(expected, rel=0.05)
    assert R[0, 2] < 0  # the thrust leans into the wind


@pytest.mark.parametrize("name", SHIPPED)
def test_dryden_turbulence_changes_the_tracking_error(name):
    af = load_airframe(name)
    still = fly(af, "hover_hold", with_crosscheck=False).metrics
    gusty = fly(af, "hover_hold", with_crosscheck=False, wind=parse_wind_argument("dryden:moderate", seed=0)).metrics
    # the RMS error of hover_hold (its 1 N gust) grows by more than 5 % in moderate turbulence
    assert gusty["rmse_position_m"] > 1.05 * still["rmse_position_m"], (still, gusty)


def test_the_paper_model_is_the_airframe_without_its_aerodynamics():
    """--model paper flies exactly what the airframe flew before it had coefficients."""
    af = load_airframe("h6")
    bare = copy.deepcopy(af.spec)
    for key in ("k_d", "k_z"):
        bare["propulsion"].pop(key)
    bare.pop("drag")
    old = fly(parse_airframe(bare, source="<h6 without aerodynamics>"), "hover_hold")
    paper = fly(af, "hover_hold", model="paper")
    assert paper.airframe.model == "paper" and not paper.airframe.drag.active
    assert np.array_equal(paper.trajectory.position, old.trajectory.position)
    assert paper.metrics == old.metrics
    full = fly(af, "hover_hold")
    assert not np.array_equal(full.trajectory.position, old.trajectory.position)  # the drag acts by default
    assert full.crosscheck.max_position_error_m < 1e-9  # and the analytic model has it too


def test_the_paper_model_has_no_ground_effect():
    af = load_airframe("x4")
    full = fly(af, "takeoff_land", duration=1.5, with_crosscheck=False)
    paper = fly(af, "takeoff_land", duration=1.5, with_crosscheck=False, model="paper")
    assert paper.metrics["liftoff_time_s"] > full.metrics["liftoff_time_s"]  # no cushion of air under the rotors


def test_a_wind_that_could_not_act_is_refused(tmp_path, capsys):
    spec = copy.deepcopy(load_airframe("x4").spec)
    for key in ("k_d", "k_z"):
        spec["propulsion"].pop(key)
    spec.pop("drag")
    path = tmp_path / "bare.yaml"
    import yaml

    path.write_text(yaml.safe_dump(spec))
    assert main(["run", str(path), "--wind", "3,0,0", "--no-record"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has no aerodynamic coefficients" in err and "analyze" in err
    assert main(["run", "h6", "--model", "paper", "--wind", "dryden:light", "--no-record"]) == 2
    assert "the paper's model (--model paper) has no aerodynamics" in capsys.readouterr().err
    with pytest.raises(InputError, match="would not act"):
        fly(mjrotor.load_airframe(path), "hover", wind=Wind.constant([3.0, 0.0, 0.0]))
    assert main(["run", "h6", "--wind", "3,0,0", "--no-record", "--duration", "0.5", "--no-crosscheck"]) == 0
    out = capsys.readouterr().out
    assert "model: full aerodynamics" in out and "mjrotor 0." in out and "mean [3, 0, 0] m/s" in out
