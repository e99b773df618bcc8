"""Estimation: the controller flown on an estimate (mjrotor.estimation) with the sensors' default noise.

The figures asserted are the issue's: EKF on the figure-eight, attitude RMSE <= 1 deg and position
RMSE <= 5 cm with motion capture, horizontal RMSE <= 1 m with GPS; a hover on the estimate holds
within 10 cm (motion capture). With the noise off the EKF must follow the truth closely (a sign
or frame error in any Jacobian breaks that)."""

from __future__ import annotations

import numpy as np
import pytest

import mjrotor
from mjrotor.estimation.errors import estimation_errors
from mjrotor.scenarios.flight import fly
from mjrotor.sensors.presets import with_sensors
from mjrotor.util.errors import InputError


@pytest.fixture(scope="module")
def h6():
    return mjrotor.load_airframe("h6")


def test_ekf_figure_eight_with_motion_capture(h6):
    r = fly(with_sensors(h6, "mocap"), "figure8", with_crosscheck=False, estimator="ekf", seed=0)
    m = r.metrics
    assert m["est_attitude_rmse_deg"] <= 1.0
    assert m["est_position_rmse_m"] <= 0.05
    assert m["rmse_position_m"] < 0.02  # it flew the figure on the estimate
    assert m["max_speed_m_s"] > 1.0
    s = r.trajectory.streams
    assert len(s["estimate.time"]) == 4000 and len(s["imu.time"]) == 4000 and len(s["mocap.time"]) == 1600


def test_ekf_figure_eight_with_gps_baro_mag(h6):
    r = fly(with_sensors(h6, "gps"), "figure8", with_crosscheck=False, estimator="ekf", seed=0)
    m = r.metrics
    assert m["est_horizontal_rmse_m"] <= 1.0
    assert m["est_attitude_rmse_deg"] <= 1.0  # the magnetometer's heading and the GPS velocity's tilt
    assert m["est_velocity_rmse_m_s"] < 0.2
    # the GPS error the estimate cannot remove (a Gauss-Markov process with tau = 60 s) is of that size
    s = r.trajectory.streams
    i = np.searchsorted(r.trajectory.time, s["gps.truth_time"] - 1e-9)
    gps_error = np.sqrt(np.mean(np.sum((s["gps.position"] - r.trajectory.position[i])[:, :2] ** 2, axis=1)))
    assert 0.5 * gps_error < m["est_horizontal_rmse_m"] < 1.5 * gps_error


def test_hover_on_the_estimate_holds_within_10_cm(h6):
    r = fly(with_sensors(h6, "mocap"), "track", duration=3.0, params={"setpoint": "0,0,1"}, with_crosscheck=False,
            estimator="ekf", seed=1)
    err = np.linalg.norm(r.trajectory.position - np.array([0.0, 0.0, 1.0]), axis=1)
    assert err.max() < 0.10


def test_ekf_with_the_noise_off_follows_the_truth(h6):
    from dataclasses import replace

    af = with_sensors(h6, "mocap")
    af = replace(af, sensors=af.sensors.model_copy(update={"noise": False}))
    r = fly(af, "figure8", duration=3.0, with_crosscheck=False, estimator="ekf")
    e = estimation_errors(r.trajectory)
    assert e["est_position_rmse_m"] < 1e-3 and e["est_attitude_rmse_deg"] < 0.05


def test_complementary_filter_flies_the_figure(h6):
    r = fly(with_sensors(h6, "mocap"), "figure8", duration=4.0, with_crosscheck=False, estimator="complementary")
    assert r.metrics["est_attitude_rmse_deg"] < 2.0 and r.metrics["est_position_rmse_m"] < 0.1


def test_bad_estimator_requests(h6):
    with pytest.raises(InputError, match="needs sensors: add a 'sensors:' section"):
        fly(h6, "figure8", duration=0.1, with_crosscheck=False, estimator="ekf")
    with pytest.raises(InputError, match="unknown estimator 'kalman'"):
        fly(with_sensors(h6, "mocap"), "figure8", duration=0.1, with_crosscheck=False, estimator="kalman")
    with pytest.raises(InputError, match="open loop"):
        fly(with_sensors(h6, "mocap"), "hover", duration=0.1, with_crosscheck=False, estimator="ekf")
    with pytest.raises(InputError, match="unknown sensor set 'lab'"):
        with_sensors(h6, "lab")


def test_command_line_flies_on_the_estimate_and_refuses_bad_input(tmp_path, capsys):
    import json
    from pathlib import Path

    from mjrotor.cli.run import main

    args = ["h6", "--scenario", "track", "--param", "setpoint=0,0,1", "--duration", "0.5", "--no-record",
            "--no-crosscheck", "--json", "--estimator", "ekf"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["estimator"] == "ekf" and out["sensors"] == ["imu", "mocap"]
    assert out["metrics"]["est_position_rmse_m"] < 0.01
    h6 = (Path(__file__).resolve().parents[1] / "airframes" / "h6.yaml").read_text(encoding="utf-8")
    for extra, message in (
        ("sensors: {imu: {rate: -5}}", "sensors.imu.rate: expected a positive number (Hz), got -5"),
        ("sensors: {sonar: {}}", "sensors.sonar: unknown sensor kind 'sonar'"),
        ("sensors: {gps: {position_noise: -1.0}}", "sensors.gps.position_noise: expected a non-negative number"),
    ):
        path = tmp_path / "bad.yaml"
        path.write_text(h6 + "\n" + extra + "\n", encoding="utf-8")
        assert main([str(path), "--no-record", "--estimator", "ekf"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert message in err[-1] and "Traceback" not in "\n".join(err)
    assert main(["h6", "--no-record", "--estimator", "ekf", "--sensors", "lab"]) == 2
    assert "unknown sensor set 'lab'" in capsys.readouterr().err
