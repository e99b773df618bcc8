"""Bad input of the real-flight terms: one clear line naming the file and the field, exit 2."""

from __future__ import annotations

import copy

import pytest
import yaml

from mjrotor.cli.main import main as mjrotor_main
from mjrotor.model.airframe import load_airframe


def airframe_file(tmp_path, **propulsion):
    spec = copy.deepcopy(load_airframe("h6").spec)
    spec["propulsion"].update(propulsion)
    path = tmp_path / "af.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.parametrize(
    "field, value, expected",
    [
        ("k_d", -1e-5, "propulsion.k_d: expected a non-negative number (N/(m/s)/(rad/s), rotor drag), got -1e-05"),
        ("k_flap", -1.0, "propulsion.k_flap: expected a non-negative number"),
        ("motor_time_constant_up", 0.0, "propulsion.motor_time_constant_up: expected a positive number"),
        ("motor_time_constant_down", -0.01, "propulsion.motor_time_constant_down: expected a positive number"),
        ("omega_min", 2500.0, "propulsion.omega_min: idle speed 2500 rad/s must be below omega_max 2200 rad/s"),
        ("motor_time_constant", 0.001, "simulation.timestep: timestep 0.001 s is too coarse for the motor time "
                                       "constant 0.001 s"),
        ("motor_model", "omega3", "propulsion.motor_model: unknown motor model 'omega3'"),
    ],
)
def test_bad_coefficient_is_one_line_exit_2(tmp_path, capsys, field, value, expected):
    path = airframe_file(tmp_path, **{field: value})
    assert mjrotor_main(["run", str(path), "--no-record", "--duration", "0.01"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert str(path) in err and expected in err, err


@pytest.mark.parametrize(
    "wind, expected",
    [
        ("dryden:stormy", "unknown Dryden turbulence level 'stormy'; expected one of light, moderate, severe"),
        ("3,0", "expected wx,wy,wz in m/s"),
        ("3,0,nan", "expected finite numbers"),
    ],
)
def test_bad_wind_is_one_line_exit_2(capsys, wind, expected):
    assert mjrotor_main(["run", "h6", "--no-record", "--duration", "0.01", "--wind", wind]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err


def test_a_timestep_too_coarse_for_the_motor_on_the_command_line(capsys):
    assert mjrotor_main(["run", "h6", "--no-record", "--duration", "0.1", "--dt", "0.02"]) == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "timestep 0.02 s is too coarse for the motor time constant 0.02 s" in err[0], err


def test_a_wind_file_flies_and_a_bad_one_names_the_line(tmp_path, capsys):
    good = tmp_path / "wind.yaml"
    good.write_text("mean: [2.0, 0.0, 0.0]\ngusts: [{start: 0.2, duration: 0.3, velocity: [0, 3, 0]}]\n"
                    "turbulence: {level: light}\n")
    assert mjrotor_main(["run", "h6", "--scenario", "hover_hold", "--no-record", "--duration", "0.6",
                         "--wind", str(good), "--json"]) == 0
    assert "mean [2, 0, 0] m/s, 1 gust, Dryden light turbulence" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text("mean: [1, 0, 0]\ngusts:\n  - {start: 0.5, duration: -1, velocity: [0, 2, 0]}\n")
    assert mjrotor_main(["run", "h6", "--no-record", "--wind", str(bad)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert err == [f"error: {bad}:3: gusts[0].duration: expected a positive number (s), got -1"], err
