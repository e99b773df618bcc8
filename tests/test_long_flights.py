"""Long flights in bounded memory: a run keeps every k-th sample, its metrics stay exact (computed
over every step as it flies), and a run beyond the limits is refused before it starts, with the
numbers. (``--duration 3600`` itself is measured by ``scripts/long_flight.py``; see docs/running.md.)"""

from __future__ import annotations

import numpy as np
import pytest

from mjrotor.cli import job, run
from mjrotor.model.airframe import load_airframe
from mjrotor.performance.demand import FROM_KEPT_SAMPLES
from mjrotor.physics.engine import Simulator
from mjrotor.scenarios import flight
from mjrotor.scenarios.flight import fly, plan
from mjrotor.scenarios.registry import get_scenario
from mjrotor.types.commands import HeldCommands
from mjrotor.util.errors import InputError


@pytest.fixture(scope="module")
def h6():
    return load_airframe("h6")


@pytest.mark.parametrize(
    "scenario, duration",
    [("mission", 2.0), ("figure8", 1.5), ("hover_hold", 1.2), ("hover", 1.0), ("gust", 1.2), ("demo", 3.0),
     ("climb_max", 0.3), ("spin_up", 0.3)],
)
def test_thinned_flight_has_the_metrics_of_every_step(h6, scenario, duration):
    full = fly(h6, scenario, duration=duration, with_crosscheck=False, record_every=1)
    thin = fly(h6, scenario, duration=duration, with_crosscheck=False, record_every=7)
    n = full.trajectory.n_samples
    assert thin.trajectory.n_samples == (n - 1) // 7 + 1 + (1 if (n - 1) % 7 else 0)
    assert thin.trajectory.meta["record_every"] == 7
    # the kept samples are the full flight's samples, bit for bit (the last one always kept)
    steps = np.r_[np.arange(0, n - 1, 7), n - 1]
    for name in ("time", "position", "quaternion", "velocity", "omega", "omega_cmd", "disturbance", "force_body"):
        assert np.array_equal(getattr(thin.trajectory, name), getattr(full.trajectory, name)[steps]), name
    assert full.metrics.keys() == thin.metrics.keys()
    for key, value in full.metrics.items():
        if key in FROM_KEPT_SAMPLES:  # the rotor and energy figures: over the kept samples, by definition
            np.testing.assert_allclose(thin.metrics[key], value, rtol=0.05, atol=1e-3, err_msg=key)
            continue
        np.testing.assert_allclose(thin.metrics[key], value, rtol=1e-12, atol=0, err_msg=key)


def test_a_thinned_flight_would_miss_the_extremes_without_the_every_step_metrics(h6):
    """The test above can fail: the same metrics evaluated on the kept samples alone differ."""
    sc = get_scenario("mission")
    full = fly(h6, sc, duration=2.0, with_crosscheck=False, record_every=1)
    thin = fly(h6, sc, duration=2.0, with_crosscheck=False, record_every=7)
    assert sc.metrics is not None
    naive = sc.metrics(h6, thin.trajectory, thin.setup, thin.params)
    assert naive["rmse_position_m"] != pytest.approx(full.metrics["rmse_position_m"], rel=1e-9)


def test_long_flights_are_thinned_automatically(h6, monkeypatch):
    monkeypatch.setattr(flight, "FULL_RATE_STEPS", 300)
    auto = fly(h6, "hover_hold", duration=1.0, with_crosscheck=False)
    assert auto.trajectory.meta["record_every"] == 4  # ceil(1000 / 300)
    assert auto.trajectory.n_samples == 251
    full = fly(h6, "hover_hold", duration=1.0, with_crosscheck=False, record_every=1)
    for key, value in full.metrics.items():
        if key not in FROM_KEPT_SAMPLES:  # those are over the kept samples (mjrotor.performance.demand)
            np.testing.assert_allclose(auto.metrics[key], value, rtol=1e-12, atol=0, err_msg=key)
    # a scenario whose metrics need every sample keeps every step
    assert plan(get_scenario("step_xyz"), 6, 10.0, 1e-3).record_every == 1


def test_normal_flights_keep_every_step(h6):
    fp = plan(get_scenario("mission"), 6, 14.0, 1e-3)
    assert (fp.n_steps, fp.record_every, fp.kept_samples) == (14_000, 1, 14_002)
    fp = plan(get_scenario("mission"), 6, 3600.0, 1e-3)
    assert (fp.n_steps, fp.record_every) == (3_600_000, 36)
    assert fp.memory_bytes < 200 * 1024**2


def test_held_commands_of_a_chunk_are_those_of_the_whole():
    cmds = HeldCommands(np.arange(30.0).reshape(10, 3), period=0.002)
    whole = cmds.per_step(25, 0.001)
    assert np.array_equal(cmds.per_step(25, 0.001, start=11), whole[11:])


def test_disturbance_of_a_flight_sampled_chunk_by_chunk(h6):
    result = fly(h6, "hover_hold", duration=2.5, with_crosscheck=False)
    traj, dist = result.trajectory, result.setup.disturbance
    assert dist is not None and np.abs(traj.disturbance).max() > 0.5
    # sample k holds the disturbance of the step starting there; the last repeats the last step's
    expected = dist.sample(traj.time[0] + np.arange(traj.n_samples - 1) * Simulator(h6).dt)
    assert np.array_equal(traj.disturbance[:-1], expected)
    assert np.array_equal(traj.disturbance[-1], expected[-1])


# ---------------------------------------------------------------------------------------------
# refused before anything is flown, one line, exit 2


def one_line_error(capsys, *argv: str) -> str:
    code = run.main(list(argv))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert "flying" not in " ".join(err)  # refused before the flight is announced
    return err[-1]


def test_duration_beyond_the_step_limit(capsys):
    assert one_line_error(capsys, "h6", "--duration", "1e9", "--no-record") == (
        "error: a flight of 1e+09 s at a timestep of 0.001 s is 1e+12 physics steps, more than the 1e+08 one run "
        "may take; shorten the duration or lengthen the timestep"
    )


def test_tiny_timestep(capsys):
    assert one_line_error(capsys, "h6", "--dt", "1e-12", "--no-record") == (
        "error: a flight of 14 s at a timestep of 1e-12 s is 1.4e+13 physics steps, more than the 1e+08 one run "
        "may take; shorten the duration or lengthen the timestep"
    )


def test_airframe_timestep_of_1e_8(capsys, tmp_path):
    p = tmp_path / "fine.yaml"
    p.write_text("name: t\nmass: 0.5\ninertia: [1.0e-3, 1.0e-3, 2.0e-3]\n"
                 "propulsion: {b: 1.0e-6, d: 1.0e-8, omega_max: 2000}\nlayout: quad_x\narm_length: 0.1\n"
                 "simulation: {timestep: 1.0e-8}\n")
    msg = one_line_error(capsys, str(p), "--no-record")
    assert msg.startswith(f"error: {p}:") and "simulation.timestep: expected a timestep in [1e-06, 0.1] s, got 1e-08" \
        in msg, msg


def test_memory_beyond_the_limit(capsys):
    assert one_line_error(capsys, "h6", "--scenario", "step_xyz", "--duration", "90000", "--no-record") == (
        "error: a flight of 90000 s at a timestep of 0.001 s is 90,000,000 steps; keeping 90,000,002 samples (every "
        "1 step) takes about 159 GiB, more than the 2 GiB a run may use (MJROTOR_MAX_RUN_MEMORY); shorten the "
        "duration"
    )


def test_thinning_a_scenario_that_needs_every_step(capsys):
    assert one_line_error(capsys, "h6", "--scenario", "step_xyz", "--record-every", "5", "--no-record") == (
        "error: scenario 'step_xyz' computes its metrics from every step: record_every must be 1, got 5"
    )


def test_recording_larger_than_the_free_disk(capsys, tmp_path, monkeypatch):
    class Usage:
        free = 10 * 1024**2

    monkeypatch.setattr(job.shutil, "disk_usage", lambda path: Usage())
    msg = one_line_error(capsys, "h6", "--duration", "60", "--out", str(tmp_path))
    assert msg == (
        f"error: --out {tmp_path}: the recording of 60,002 samples needs about 44 MiB, the disk has 10 MiB free; "
        "free some space, keep fewer samples (--record-every) or give --no-record"
    )
    assert list(tmp_path.iterdir()) == []


def test_memory_limit_is_read_from_the_environment(monkeypatch):
    monkeypatch.setenv("MJROTOR_MAX_RUN_MEMORY", "1e6")
    with pytest.raises(InputError, match=r"keeping 14,002 samples \(every 1 step\) takes about 25.3 MiB, more "
                                         r"than the 0.954 MiB a run may use"):
        plan(get_scenario("mission"), 6, 14.0, 1e-3)


def test_chunks_that_keep_nothing_add_nothing():
    """A closed-loop flight steps in chunks of a control period (a step or two): over an hour that
    is millions of chunks, so one that keeps no sample must not leave even an empty array behind
    (they took ~200 B a step: 720 MB over 3,600 s; measured with /usr/bin/time, docs/running.md)."""
    from mjrotor.physics.engine import _Recorder

    size, n_rotors, every, n_steps = 20, 6, 100, 1000
    rec = _Recorder(every, n_steps, np.zeros((1, size)))
    for start in range(0, n_steps, 2):
        states = np.full((1, 2, size), float(start))
        rec.add(start, states, np.ones((1, 2, n_rotors)), np.zeros((1, 2, 3, 3)), np.zeros((2, 6)))
    assert len(rec.cmd) == len(rec.wind) == len(rec.dist) == n_steps // every  # one per kept sample
    assert len(rec.rows) == 1 + n_steps // every and rec.steps == [0, *range(every, n_steps + 1, every)]


def test_ordinals():
    assert [job.ordinal(n) for n in (1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 36, 101, 102, 111, 112, 113, 1000)] == [
        "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd", "36th", "101st", "102nd",
        "111th", "112th", "113th", "1000th"]


def test_a_thinned_run_says_which_steps_it_kept(capsys):
    assert run.main(["h6", "--scenario", "hover", "--duration", "0.2", "--record-every", "2", "--no-record",
                     "--no-crosscheck"]) == 0
    out = capsys.readouterr()
    text = out.out + out.err
    assert "kept every 2nd of 200 steps (101 samples; the metrics are over every step)" in text, text
