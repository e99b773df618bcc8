"""References: minimum-jerk segments, the figure-eight's derivatives, YAML and command-line input."""

import math

import numpy as np
import pytest
from conftest import ROOT

import mjrotor
from mjrotor.control.reference import Chain, FigureEight, Waypoint, Waypoints
from mjrotor.control.refspec import load_reference, setpoint_from_text, waypoints_from_text
from mjrotor.scenarios.flight import fly
from mjrotor.util.errors import InputError


def _numeric_derivatives(ref, t, h=1e-5):
    a, b = np.array(ref.evaluate(t - h)), np.array(ref.evaluate(t + h))
    c = np.array(ref.evaluate(t))
    return (b - a) / (2 * h), (b - 2 * c + a) / h**2


@pytest.mark.parametrize(
    "ref",
    [
        Waypoints((0, 0, 1), [Waypoint((1, 2, 1.5), yaw=1.0, duration=2.0), Waypoint((0, 1, 1), hold=0.5)]),
        FigureEight((0, 0, 1.5), size=1.2, period=4.0, laps=1.5, ramp=1.5),
    ],
)
def test_velocity_and_acceleration_are_the_derivatives(ref):
    for t in np.linspace(0.05, ref.duration - 0.05, 37):
        d1, d2 = _numeric_derivatives(ref, t)
        row = np.array(ref.evaluate(t))
        np.testing.assert_allclose(row[3:6], d1[0:3], atol=1e-6)
        np.testing.assert_allclose(row[6:9], d2[0:3], atol=2e-3)
        assert row[10] == pytest.approx(d1[9], abs=1e-6)


def test_min_jerk_rest_to_rest_and_figure8_returns_to_centre():
    wp = Waypoints((0, 0, 0), [Waypoint((3, 0, 1), duration=2.0)])
    start, end = np.array(wp.evaluate(0.0)), np.array(wp.evaluate(2.0))
    np.testing.assert_allclose(start[:3], [0, 0, 0]) and np.testing.assert_allclose(end[:3], [3, 0, 1])
    assert np.all(start[3:9] == 0) and np.allclose(end[3:9], 0)
    fig = FigureEight((1, 2, 3), size=1.0, period=5.0, laps=2, ramp=2.0)
    assert fig.duration == pytest.approx(12.0)
    for t in (0.0, fig.duration):
        row = np.array(fig.evaluate(t))
        np.testing.assert_allclose(row[:3], [1, 2, 3], atol=1e-12)
        np.testing.assert_allclose(row[3:9], 0, atol=1e-12)
    chain = Chain([wp, fig])
    assert chain.duration == pytest.approx(14.0)
    assert chain.evaluate(2.0 + 3.0) == fig.evaluate(3.0)


def test_shipped_reference_files_load_and_fly():
    square = load_reference(ROOT / "scripts/references/square.yaml", (0, 0, 1))
    assert isinstance(square, Waypoints) and square.duration > 10
    fig = load_reference(ROOT / "scripts/references/figure8.yaml", (0, 0, 1))
    assert isinstance(fig, FigureEight) and fig.laps == 2
    r = fly(mjrotor.load_airframe("h6"), "track", duration=6.0,
            params={"reference": str(ROOT / "scripts/references/square.yaml")}, with_crosscheck=False)
    assert r.metrics["max_position_error_m"] < 0.02


@pytest.mark.parametrize(
    "text, expected",
    [
        ("kind: circle\n", "bad.yaml:1: kind: unknown reference kind 'circle'"),
        ("kind: hold\nposition: [0, 0]\n", "bad.yaml:2: position: expected a list of 3 numbers"),
        ("kind: figure8\ncenter: [0, 0, 1]\nperiod: -2\n", "bad.yaml:3: period: expected a positive number"),
        ("kind: waypoints\nwaypoints:\n  - {position: [0, 0, 1], hodl: 1}\n",
         "bad.yaml:3: waypoints[0].hodl: unknown key 'hodl' (did you mean 'hold'?)"),
        ("kind: waypoints\nwaypoints: []\n", "bad.yaml:2: waypoints: expected a non-empty list"),
        ("kind: hold\nposition: [0, 0, 1]\nspeed: 2\n", "bad.yaml:3: speed: unknown key 'speed'"),
        ("kind: [hold\n", "bad.yaml:2: not valid YAML"),
    ],
)
def test_bad_reference_files_name_file_line_and_field(tmp_path, text, expected):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_reference(p, (0, 0, 1))
    assert str(info.value).replace(str(tmp_path) + "/", "").startswith(expected), str(info.value)


def test_command_line_references():
    sp = setpoint_from_text("1, 2, 3, 90")
    assert sp.position == (1.0, 2.0, 3.0) and sp.yaw == pytest.approx(math.pi / 2)
    wp = waypoints_from_text("1,0,1; 1,1,1,45", (0, 0, 1), speed=2.0)
    assert wp.evaluate(wp.duration)[:3] == pytest.approx((1, 1, 1))
    for bad, msg in [("1,2", "expected 3 or 4 finite numbers"), ("a,b,c", "comma-separated numbers"),
                     ("1,2,nan", "finite")]:
        with pytest.raises(InputError, match=msg):
            setpoint_from_text(bad)
    with pytest.raises(InputError, match="exactly one of"):
        fly(mjrotor.load_airframe("x4"), "track", duration=0.1)
    with pytest.raises(InputError, match="no such reference file"):
        fly(mjrotor.load_airframe("x4"), "track", duration=0.1, params={"reference": "nope.yaml"})
    with pytest.raises(InputError, match="rotor must be 1..6"):
        fly(mjrotor.load_airframe("h6"), "motor_failure", duration=0.1, params={"rotor": 7})
    with pytest.raises(InputError, match="step_time = 0.5 s must lie within the flight"):
        fly(mjrotor.load_airframe("x4"), "step_xyz", duration=0.3)
    with pytest.raises(InputError, match="fail_time = 2 s must lie within the flight"):
        fly(mjrotor.load_airframe("h6"), "motor_failure", duration=1.0)
    with pytest.raises(InputError, match="gust_profile must be"):
        fly(mjrotor.load_airframe("h6"), "hover_hold", duration=0.1, params={"gust_profile": "square"})
