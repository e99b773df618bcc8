"""mjrotor replay: the model's predictions against a log, exact where the log is the model's own
flight; the JSON's keys; the recording; the translational replay of a thrust-only log against a
closed form; the PX4 sample log (its frames, its geometry from CA_ROTOR*, a replay)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli.main import main as mjrotor_main
from mjrotor.logs import read_log
from mjrotor.logs.predict import predict
from mjrotor.logs.reading import airframe_for_log
from mjrotor.logs.replay import replay
from mjrotor.model.airframe import load_airframe
from mjrotor.model.paper import paper_model
from mjrotor.types.telemetry import FlightLog
from mjrotor.util.constants import GRAVITY

DATA = Path(__file__).resolve().parent / "data"
ULOG = DATA / "px4" / "sample_px4_events.ulg"
PX4_BASE = DATA / "px4" / "sample_px4_events_base.yaml"
FLIGHT = ["--scenario", "track", "--param", "waypoints=1,0,1.2,0;0,1,1,90;0,0,1,0", "--param", "speed=1.5",
          "--duration", "4", "--no-record", "--no-crosscheck"]
KEYS = {"specific_force_rmse_m_s2", "angular_acceleration_rmse_rad_s2", "rollout_position_error_m",
        "rollout_attitude_error_deg"}


@pytest.fixture(scope="module")
def h6_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "h6.csv"
    assert mjrotor_main(["run", "h6", *FLIGHT, "--log", str(path)]) == 0
    return path


def test_the_model_predicts_its_own_imu_to_rounding(h6_log):
    """Specific force from the analytic model's terms at each logged state = MuJoCo's accelerometer
    in the flight (rotor drag, induced inflow and parasitic drag on), to 1e-9 m/s^2."""
    log = read_log(h6_log)
    pred = predict(log, load_airframe("h6"), "rotor_speed")
    assert np.abs(pred.specific_force - log.accel).max() < 1e-9
    nominal = predict(log, load_airframe("h6"), "rotor_speed", nominal=True)
    assert np.abs(nominal.specific_force - log.accel).max() > 0.1  # without the aerodynamics it is off


def test_replay_json_has_the_figures_for_the_model_and_the_nominal(h6_log, tmp_path, capsys):
    out = tmp_path / "rec"
    assert mjrotor_main(["replay", str(h6_log), "--airframe", "h6", "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert KEYS <= set(data) and KEYS == set(data["nominal"])
    assert set(data["specific_force_rmse_m_s2"]) == {"horizontal", "z"}
    for key in ("rollout_position_error_m", "rollout_attitude_error_deg"):
        assert list(data[key]) == ["0.1", "0.5", "1.0"]
        assert all(set(v) == {"median", "p90"} for v in data[key].values())
    assert data["rollout_position_error_m"]["1.0"]["median"] < 1e-3  # its own model: the flight again
    assert data["nominal"]["rollout_position_error_m"]["1.0"]["median"] > 0.05
    assert data["dynamics"].startswith("6-DoF") and data["restarts"] == 40
    # restarts at t = 0.001 + 0.1 k; a horizon counts those that end within the log (t <= 4.0)
    assert data["rollouts_per_horizon"] == {"0.1": 39, "0.5": 35, "1.0": 30}
    rrd = Path(data["recording"])
    assert rrd == out / "h6_replay.rrd" and rrd.stat().st_size > 0
    from rerun.chunk import RrdReader

    entities = {chunk.entity_path for chunk in RrdReader(str(rrd)).stream()}
    for entity in ("/world/logged/path", "/world/model/rollout", "/world/nominal/rollout",
                   "/timeseries/specific_force_residual/model/x", "/timeseries/rollout_position_error/nominal/1.0"):
        assert entity in entities, entity


def test_horizons_and_restarts_follow_the_flags(h6_log, capsys):
    assert mjrotor_main(["replay", str(h6_log), "--airframe", "h6", "--no-record", "--json",
                         "--horizons", "0.2,0.4", "--restart-every", "0.5"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data["rollout_position_error_m"]) == ["0.2", "0.4"] and data["restarts"] == 8


def _ballistic_log(thrust: float, mass: float, n: int = 301, dt: float = 0.01) -> FlightLog:
    """Level flight with a constant thrust along body z: z(t) = z0 + v0 t + (T/m - g) t^2 / 2."""
    t = dt * np.arange(n)
    a = thrust / mass - GRAVITY
    z = 1.0 + 0.3 * t + 0.5 * a * t * t
    vz = 0.3 + a * t
    zeros = np.zeros(n)
    return FlightLog(time=t, position=np.column_stack([zeros, zeros, z]),
                     quaternion=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)), velocity=np.column_stack([zeros, zeros, vz]),
                     omega_body=np.zeros((n, 3)), accel=np.column_stack([zeros, zeros, zeros + thrust / mass]),
                     thrust=np.full(n, thrust), source="<ballistic>")


def test_a_thrust_only_replay_flies_the_closed_form():
    x4 = paper_model(load_airframe("x4"))  # the closed form has no drag: the paper's idealised model
    log = _ballistic_log(thrust=6.0, mass=x4.mass)
    result = replay(log, x4).as_dict()
    assert result["dynamics"].startswith("translational dynamics with the logged attitude")
    assert "angular_acceleration_rmse_rad_s2" not in result and "rollout_attitude_error_deg" not in result
    for h in ("0.1", "0.5", "1.0"):
        assert result["rollout_position_error_m"][h]["p90"] < 1e-9
        assert result["nominal"]["rollout_position_error_m"][h]["p90"] < 1e-9
    assert result["specific_force_rmse_m_s2"]["z"] < 1e-12


def test_the_ulog_is_read_in_mjrotors_frames():
    log = read_log(ULOG)
    assert log.meta["format"] == "ulog" and log.per_rotor and log.n_rotors == 4
    assert log.actuation == "rotor_command"  # logged at 10 Hz; the ESCs' speeds at 4 Hz
    at_rest = log.time < 14.0  # disarmed on the ground: FRD's -g turned into FLU's +g
    assert np.median(log.accel[at_rest, 2]) == pytest.approx(GRAVITY, abs=0.1)
    np.testing.assert_allclose(np.linalg.norm(log.quaternion, axis=1), 1.0, atol=1e-12)
    climb = (log.time > 18.5) & (log.time < 20.5)
    assert log.position[climb, 2].max() > log.position[climb, 2].min() + 1.0  # climbs: z up
    assert np.corrcoef(np.gradient(log.position[:, 2], log.time), log.velocity[:, 2])[0, 1] > 0.9
    texts = [e.text for e in log.events]
    assert "arming: armed" in texts and any("Takeoff detected" in t for t in texts)


def test_the_ulog_geometry_is_its_ca_rotor_parameters():
    log = read_log(ULOG)
    merged, note = airframe_for_log(log, load_airframe(PX4_BASE))
    px4 = np.array([[0.1515, 0.245], [-0.1515, -0.1875], [0.1515, -0.245], [-0.1515, 0.1875]])  # PX, PY (FRD)
    np.testing.assert_allclose(merged.positions[:, :2], px4 * [1.0, -1.0], atol=1e-6)  # FLU: y = -PY
    assert list(merged.spins) == [-1.0, -1.0, 1.0, 1.0]  # KM > 0: CCW
    assert merged.b[0] == pytest.approx(6.5 / 629.0**2, rel=1e-6)  # CT / omega_max^2
    assert note is not None and "CA_ROTOR*" in note


def test_the_px4_sample_log_replays(capsys):
    assert mjrotor_main(["replay", str(ULOG), "--airframe", str(PX4_BASE), "--start", "19", "--end", "26.3",
                         "--no-record", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["actuation"] == "rotor_command" and data["restarts"] == 73
    assert KEYS <= set(data)
    assert any("CA_ROTOR*" in n for n in data["notes"])
    assert 0 < data["specific_force_rmse_m_s2"]["z"] < 1.0  # the base's mass against the hover: about right


def test_replay_refuses_what_it_cannot_fly(h6_log, tmp_path, capsys):
    assert mjrotor_main(["replay", str(h6_log), "--airframe", "x4", "--no-record"]) == 2
    assert "the log has 6 rotors (omega_i / u_i columns), the airframe x4 4" in capsys.readouterr().err
    log = read_log(h6_log)
    short = dataclasses.replace(log.rows(slice(0, 50)), rotor_speed=None)
    from mjrotor.logs.csvwrite import write_csv_log

    path = tmp_path / "short.csv"
    write_csv_log(path, short)
    assert mjrotor_main(["replay", str(path), "--airframe", "h6", "--no-record", "--actuation",
                         "rotor_speed"]) == 2
    assert "--actuation rotor_speed: the log has no rotor_speed" in capsys.readouterr().err
    assert mjrotor_main(["run", "h6", "--duration", "0.1", "--no-record", "--log", str(tmp_path / "x.txt")]) == 2
    assert "expected a file name ending in .csv" in capsys.readouterr().err
