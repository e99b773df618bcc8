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
    path.write_text(h6 + "\nsensors: {imu: {}}\n", encoding="utf-8")  # no position sensor
    for scene in ([], ["--scene", "room"]):
        assert main([str(path), "--no-record", "--scenario", "hover_hold", "--estimator", "ekf", *scene]) == 2
        err = capsys.readouterr().err
        assert "the EKF needs motion capture or a GPS in 'sensors:'" in err and "flying" not in err, err


def test_a_sweep_axis_of_estimators_puts_the_estimation_rmse_in_the_metrics(tmp_path):
    from mjrotor.sweep import expand, load_sweep
    from mjrotor.sweep.worker import Task, run_task

    spec = tmp_path / "e.yaml"
    spec.write_text("airframes: [h6]\nscenarios: [{name: figure8, duration: 1.0, estimator: [truth, ekf]}]\n")
    points = expand(load_sweep(spec))
    assert [p.estimator for p in points] == ["truth", "ekf"] and [p.backend for p in points] == ["batch", "single"]
    rows = run_task(Task(tuple(points), "single", "none", 1, None)).rows
    truth, ekf = rows
    assert truth["estimator"] == "truth" and "metric.est_position_rmse_m" not in truth
    assert ekf["status"] == "ok" and ekf["estimator"] == "ekf"
    assert 0 < ekf["metric.est_position_rmse_m"] < 0.01 and ekf["metric.est_attitude_rmse_deg"] < 1.0  # mocap
    assert 0 < ekf["metric.rmse_position_m"] < 0.05
    # in a scene (its world frame: the spawn is moved and turned), the same columns
    spec.write_text("airframes: [h6]\nscenarios: [{name: hover_hold, duration: 0.5, estimator: ekf, scene: room, "
                    "spawn: '1,1,0.02,90'}]\n")
    (point,) = expand(load_sweep(spec))
    (row,) = run_task(Task((point,), "single", "none", 1, None)).rows
    assert row["status"] == "ok" and row["sim_path"] == "scene", row.get("error")
    assert 0 < row["metric.est_position_rmse_m"] < 0.01 and row["metric.est_attitude_rmse_deg"] < 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("airframes: [h6]\nscenarios: [{name: figure8, estimator: kalman}]\n")
    with pytest.raises(Exception, match="unknown estimator 'kalman'; expected one of truth, ekf, complementary"):
        load_sweep(bad)
    bad.write_text("airframes: [h6]\nscenarios: [{name: hover, estimator: ekf}]\n")
    with pytest.raises(Exception, match="open loop: an estimator needs a closed-loop scenario"):
        expand(load_sweep(bad))


def test_the_estimator_is_aligned_at_the_start_as_a_flight_controller_is(h6):
    """With GPS the estimate starts where the GPS puts the vehicle (its correlated error then; the
    height from the barometer referenced at take-off) and the controller flies relative to that
    home: no jump at the first fix (the take-off tilted 35 deg before this alignment)."""
    from mjrotor.physics.engine import Simulator
    from mjrotor.sensors import SensorSuite

    af = with_sensors(h6, "gps")
    r = fly(af, "mission", duration=2.0, with_crosscheck=False, estimator="ekf", seed=4)
    t, s = r.trajectory, r.trajectory.streams
    sim = Simulator(af)
    offset = SensorSuite(af, sim.model, sim.dt, seed=4).start_offset()  # the same seed: the same draw
    assert np.linalg.norm(offset[:2]) > 0.05 and offset[2] == 0.0
    np.testing.assert_allclose(s["estimate.position"][0] - t.position[0], offset, rtol=0, atol=1e-12)
    first = s["gps.position"][0] - t.position[np.searchsorted(t.time, s["gps.truth_time"][0] - 1e-9)]
    assert np.abs(first[:2] - offset[:2]).max() < 0.25  # the first fix agrees with the start (white noise 0.05 m)
    tilt = np.degrees(np.arccos(np.clip(1 - 2 * (t.quaternion[:, 1] ** 2 + t.quaternion[:, 2] ** 2), -1, 1)))
    assert tilt.max() < 20.0
    mocap = with_sensors(h6, "mocap")
    sim_m = Simulator(mocap)
    assert not np.any(SensorSuite(mocap, sim_m.model, sim_m.dt, seed=4).start_offset())


def test_takeoff_and_landing_on_a_barometric_height(h6):
    """With GPS and a barometer the height is noisier than the land detector's 3 cm: it tells the
    ground by the descent reference pressing below a vehicle that does not follow, and disarms."""
    r = fly(with_sensors(h6, "gps"), "takeoff_land", with_crosscheck=False, estimator="ekf", seed=0)
    m = r.metrics
    assert m["landed_detected_s"] is not None and m["landed_detected_s"] > m["touchdown_time_s"]
    assert m["rotors_stopped"] and not m["crashed"]
    assert m["landing_position_error_m"] < 0.25  # the GPS drift since take-off, not its 0.5 m error
