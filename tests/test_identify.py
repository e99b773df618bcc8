"""Identification with known truth: a flight written by ``mjrotor run --log`` from an airframe whose
b, d, inertia, motor constants and rotor drag differ from the base is identified back, and the
fitted airframe replays the flight as well as the truth does."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli.main import main as mjrotor_main
from mjrotor.logs import read_log
from mjrotor.logs.identify import IdentifyOptions, identify
from mjrotor.logs.replay import replay
from mjrotor.model.airframe import load_airframe

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "real_flights"  # docs/real-flights.md flies these
BASE, TRUE, NOISY = (load_airframe(EXAMPLE / f) for f in ("x4_base.yaml", "x4_truth.yaml", "x4_truth_noisy.yaml"))
B0, D0 = float(BASE.b[0]), float(BASE.d[0])
P = TRUE.rotors[0].propulsion
TRUTH = {"b": float(TRUE.b[0]), "d": float(TRUE.d[0]), **{f"I_{a}{a}": float(TRUE.inertia[k, k])
         for k, a in enumerate("xyz")}, "k_d": P.k_d, "tau_up": P.tau_up, "tau_down": P.tau_down,
         "omega_max": P.omega_max}  # fmt: skip
# a figure-eight through waypoints, with a yaw step at each (steps and yaw steps), at up to ~2 m/s
WAYPOINTS = "1,0.5,1.3,0;0,0,1,90;-1,-0.5,1.4,180;-1,0.5,1,90;0,0,1.3,0;1,-0.5,1,-90;0,0,1,0"
FLIGHT = ["--scenario", "track", "--param", f"waypoints={WAYPOINTS}", "--param", "speed=2.0", "--duration", "9",
          "--no-record", "--no-crosscheck"]
SPLIT_AT = 0.7


def test_the_truth_differs_from_the_base():
    p0 = BASE.rotors[0].propulsion
    base = {"b": B0, "d": D0, **{f"I_{a}{a}": float(BASE.inertia[k, k]) for k, a in enumerate("xyz")},
            "k_d": p0.k_d, "tau_up": p0.tau_up, "tau_down": p0.tau_down}
    for name, value in base.items():
        assert abs(TRUTH[name] - value) > 0.05 * TRUTH[name], name
    assert NOISY.sensors is not None and NOISY.sensors.noise and TRUE.sensors is None


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    root = tmp_path_factory.mktemp("identify")
    files = {"base": EXAMPLE / "x4_base.yaml", "truth": EXAMPLE / "x4_truth.yaml",
             "noisy_truth": EXAMPLE / "x4_truth_noisy.yaml"}
    for log, af in (("clean", "truth"), ("noisy", "noisy_truth")):
        files[log] = root / f"{log}.csv"
        assert mjrotor_main(["run", str(files[af]), *FLIGHT, "--log", str(files[log])]) == 0
    return files


@pytest.fixture(scope="module")
def clean_fit(flights):
    log = read_log(flights["clean"])
    return log, identify(log, load_airframe(flights["base"]), IdentifyOptions(split=SPLIT_AT),
                         base_ref=str(flights["base"]))


def _values(result) -> dict[str, float]:
    return {v.name: v.value for v in result.values}


def test_the_log_holds_what_run_wrote(flights):
    log = read_log(flights["clean"])
    assert log.present() == ["position", "quaternion", "velocity", "omega_body", "accel", "thrust", "rotor_speed",
                             "rotor_command"]
    assert log.n_samples == 9000 and np.allclose(np.diff(log.time), 1e-3)  # the exact IMU at every physics step
    text = flights["clean"].read_text()
    assert "# rows: the IMU's samples; sensors: imu (noise off)" in text
    noisy = read_log(flights["noisy"])
    assert noisy.n_samples == 4500  # the airframe's IMU at 500 Hz
    assert "sensors: imu, mocap (noise on)" in flights["noisy"].read_text()


def test_noise_off_gives_the_truth_back(clean_fit):
    _, result = clean_fit
    got = _values(result)
    for name in ("b", "d", "I_xx", "I_yy", "I_zz"):
        assert got[name] == pytest.approx(TRUTH[name], rel=0.02), name
    for name in ("k_d", "tau_up", "tau_down", "omega_max"):
        assert got[name] == pytest.approx(TRUTH[name], rel=0.10), name
    status = {v.name: v.status for v in result.values}
    assert all(status[n] == "fitted" for n in TRUTH), status
    # the drag forms the truth does not have come out as nothing: dropped, or too small to act
    speed, rate = 2.5, 5.0
    for name in ("c_lin_x", "c_lin_y", "c_lin_z", "c_quad_x", "c_quad_y", "c_quad_z", "k_z", "k_h"):
        assert status[name] == "dropped" or got[name] * speed**2 < 1e-3 * BASE.weight, (name, got[name])
    for name in ("c_ang_x", "c_ang_y", "c_ang_z", "k_flap"):
        assert status[name] == "dropped" or got[name] * rate < 1e-3 * B0 * 1000.0**2 * BASE.arm_length, name
    assert result.delay == 0.0


def test_the_fitted_airframe_predicts_1_s_rollouts_within_1_cm(clean_fit):
    log, result = clean_fit
    validation = log.between(result.split["validation_s"][0])
    fitted = replay(validation, result.fitted).as_dict()
    assert fitted["rollout_position_error_m"]["1.0"]["median"] < 0.01
    assert fitted["specific_force_rmse_m_s2"]["horizontal"] < 1e-6  # the model is the truth's, to its last digits
    nominal = fitted["nominal"]["rollout_position_error_m"]["1.0"]["median"]
    assert nominal > 0.1  # and the nominal base, without rotor drag, is far off


def test_with_noise_the_fitted_airframe_replays_within_1_2_times_the_truth(flights):
    log = read_log(flights["noisy"])
    base = load_airframe(flights["base"])
    result = identify(log, base, IdentifyOptions(split=SPLIT_AT))
    validation = log.between(result.split["validation_s"][0])
    fitted = replay(validation, result.fitted, nominal=base).as_dict()
    truth = replay(validation, load_airframe(flights["noisy_truth"]), nominal=base).as_dict()
    for h in ("0.1", "0.5", "1.0"):
        a, b = fitted["rollout_position_error_m"][h]["median"], truth["rollout_position_error_m"][h]["median"]
        assert a <= 1.2 * b, (h, a, b)
    for axis in ("horizontal", "z"):
        a, b = fitted["specific_force_rmse_m_s2"][axis], truth["specific_force_rmse_m_s2"][axis]
        assert a <= 1.2 * b, (axis, a, b)


def _late_by_one_sample(log):
    late = np.vstack([log.rotor_speed[:1], log.rotor_speed[:-1]])
    thrust = np.concatenate([log.thrust[:1], log.thrust[:-1]])
    return dataclasses.replace(log, rotor_speed=late, thrust=thrust)


def _jitter_and_gaps(log):
    """Samples about every 4 ms, each up to 1 ms early or late (steps of 2 to 6 ms), and a 0.6 s gap."""
    rng = np.random.default_rng(1)
    rows = np.arange(2, log.n_samples - 2, 4) + rng.integers(-1, 2, (log.n_samples - 4) // 4 + 1)[:len(
        range(2, log.n_samples - 2, 4))]
    rows = rows[(rows < 4000) | (rows > 4600)]
    return log.rows(rows)


def _vibration(log):
    rng = np.random.default_rng(2)
    n = log.n_samples
    buzz = 0.5 * np.sin(2 * np.pi * 120.0 * log.time)[:, None] * np.array([1.0, 0.7, 1.3])
    return dataclasses.replace(log, accel=log.accel + buzz + rng.normal(0.0, 0.2, (n, 3)))


@pytest.mark.parametrize("spoil", [_late_by_one_sample, _jitter_and_gaps, _vibration])
def test_robust_to_what_real_logs_have(flights, spoil):
    log = spoil(read_log(flights["clean"]))
    result = identify(log, load_airframe(flights["base"]))
    got = _values(result)
    for name in ("b", "d", "I_xx", "I_yy", "I_zz"):
        assert got[name] == pytest.approx(TRUTH[name], rel=0.02), (spoil.__name__, name)
    assert got["k_d"] == pytest.approx(TRUTH["k_d"], rel=0.10), spoil.__name__
    if spoil is _late_by_one_sample:
        assert result.delay == pytest.approx(1e-3, abs=2.5e-4)  # found: the actuation is read a sample ahead


def test_a_thrust_only_log_says_what_it_cannot_tell(flights):
    log = read_log(flights["clean"])
    thrust_only = dataclasses.replace(log, rotor_speed=None, rotor_command=None)
    result = identify(thrust_only, load_airframe(flights["base"]))
    status = {v.name: v for v in result.values}
    for name in ("I_xx", "I_yy", "I_zz", "d", "tau_up", "tau_down", "omega_max"):
        assert status[name].status == "base" and "not identifiable" in status[name].note, name
    assert status["I_xx"].note.startswith("not identifiable: a thrust-only log holds no torques")
    # the log's thrust is the flight's (sum b w^2 with the truth's b): the scale it needs is 1
    assert status["b"].value / B0 == pytest.approx(1.0, rel=0.02)
    assert any("the mass is the base's" in n for n in result.notes)
    assert any("taken as computed with the base's b" in n for n in result.notes)


def test_identify_cli_writes_a_fitted_airframe_and_json(flights, tmp_path, capsys):
    out = tmp_path / "fitted.yaml"
    assert mjrotor_main(["identify", str(flights["clean"]), "--airframe", str(flights["base"]), "-o", str(out),
                         "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["output"] == str(out) and data["values"]["b"]["status"] == "fitted"
    assert set(data["values"]["b"]) == {"value", "standard_error", "unit", "status", "note"}
    assert data["values"]["b"]["value"] == pytest.approx(TRUTH["b"], rel=0.02)
    text = out.read_text()
    assert "fitted to the flight log clean.csv by mjrotor identify" in text and "# Residuals" in text
    fitted = load_airframe(out)
    assert fitted.identified is not None and fitted.identified.log == "clean.csv"
    # named relative to the fitted file, so that a replay of the fitted airframe finds its nominal model
    assert (out.parent / fitted.identified.base).resolve() == flights["base"].resolve()
    assert float(fitted.b[0]) == pytest.approx(data["values"]["b"]["value"], rel=1e-8)
    assert math.isclose(fitted.rotors[0].propulsion.tau_up, data["values"]["tau_up"]["value"], rel_tol=1e-8)


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--split", "1.5"], "--split: expected a fraction in [0.05, 0.95], got '1.5'"),
        (["-o", "fitted.txt"], "-o fitted.txt: expected a file name ending in .yaml"),
        (["--airframe", "h6"], "the log has 4 rotors (omega_i / u_i columns), the base h6 6"),
    ],
)
def test_bad_identify_arguments_are_one_line_exit_2(flights, capsys, argv, expected):
    args = ["identify", str(flights["clean"]), "--airframe", str(flights["base"]), *argv]
    assert mjrotor_main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len([line for line in err if line.startswith(("error:", "mjrotor identify: error:"))]) == 1
    assert expected in err[-1], err
