"""Sweeps end to end: the (reduced) paper sweep, SIGKILL and resume, Ray against local, batches.

The paper sweep here is scripts/sweeps/paper.yaml reduced to keep the suite fast on two cores:
2 single layouts x 2 propellers and 1 coaxial layout x 2 pairs, 0.3 s flights (the full sweep:
5 layouts, 20 designs, 80 runs of 1 s, ~20 s on this machine; docs/sweeps.md).
"""

from __future__ import annotations

import math
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.csv as pcsv
import pyarrow.parquet as pq
import pytest
import yaml

from mjrotor.sweep import expand, load_sweep, run_sweep
from mjrotor.sweep.results import comparable
from mjrotor.sweep.worker import Task, run_task

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scripts" / "sweeps" / "paper.yaml"
N_REDUCED = (2 * 2 + 1 * 2) * 4


def reduced_paper(folder: Path) -> Path:
    data = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    single, coax = data["grids"]
    single.update(airframes=["x4", "h6"], propellers=["4045_2_BN", "5030_2"])
    coax.update(airframes=["y6"], propellers=["5030_2/5030_2", "5030_2/5040_2"])
    for s in data["scenarios"]:
        s["duration"] = 0.3
        if s["name"].startswith("step_"):
            s["params"] = {"step_time": 0.1}
    path = folder / "paper_reduced.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def sweep_cmd(spec: Path, out: Path, *extra: str, jobs: int = 2) -> list[str]:
    return [sys.executable, "-m", "mjrotor.sweep", str(spec), "--out", str(out), "--jobs", str(jobs), *extra]


def same_rows(a, b) -> None:
    """Equal tables (timings aside), NaN equal to NaN: bit-identical metrics."""
    a, b = comparable(a), comparable(b)
    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        for x, y in zip(a[name].to_pylist(), b[name].to_pylist(), strict=True):
            both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
            assert both_nan or x == y, (name, x, y)


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("paper")
    spec = reduced_paper(folder)
    out = folder / "out"
    proc = subprocess.run(sweep_cmd(spec, out, "-q"), capture_output=True, text=True, cwd=ROOT, timeout=300)
    return spec, out, proc


def test_paper_sweep_end_to_end(paper_run):
    spec, out, proc = paper_run
    assert proc.returncode == 0, proc.stderr
    table = pq.read_table(out / "results.parquet")
    assert table.num_rows == N_REDUCED
    assert table.column_names[0] == "run_id"
    assert len(set(table["run_id"].to_pylist())) == N_REDUCED
    assert set(table["status"].to_pylist()) == {"ok"}
    assert pcsv.read_csv(out / "results.csv").num_rows == N_REDUCED
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "hover autonomy" in proc.stdout and "hover autonomy" in (out / "summary.txt").read_text()
    rows = table.to_pylist()
    # every flight agrees with the analytic Newton-Euler model
    assert max(r["crosscheck.max_position_error_m"] for r in rows) < 1e-9
    # Fig. 7: the simulated max-thrust climb is the closed form with motor lag
    for r in (r for r in rows if r["scenario"] == "climb_max"):
        assert r["metric.climb_height_m"] == pytest.approx(r["metric.predicted_climb_height_m"], rel=1e-6)
        assert r["metric.climb_height_m"] > 0.1
    # Tables 2-3: the shape the paper reports - with the same propeller, the flat hexarotor
    # hovers longer than the coaxial Y6 (six motors each)
    auto = {(r["airframe"], r["propeller"], r["propeller_bottom"]): r["analysis.autonomy_min"] for r in rows}
    assert auto[("h6", "5030_2", None)] > auto[("y6", "5030_2", "5030_2")] > 0
    # the torque steps turn the vehicle about the commanded axis
    roll = [r for r in rows if r["scenario"] == "step_roll"]
    assert all(r["metric.measured_mean_angular_accel_rad_s2"] > 0 for r in roll)


KILL_AT_PART = """
import os, signal, sys, time
import mjrotor.sweep.results as results
k, mode = int(sys.argv[1]), sys.argv[2]
real_write, real_table = results.ResultStore.write_part, results.pq.write_table
count = [0]

def die():
    os.killpg(0, signal.SIGKILL)  # the sweep and its pool's workers (their own session, not pytest)
    while True:
        time.sleep(1)

def write_part(self, rows, recordings=None):
    count[0] += 1
    if count[0] == k and mode == "before":  # the task's runs flown, its part not begun
        die()
    if count[0] == k and mode == "mid":  # the part's bytes in its temporary file, not renamed into place
        def table_then_die(table, where, *args, **kwargs):
            real_table(table, where, *args, **kwargs)
            die()
        results.pq.write_table = table_then_die
    out = real_write(self, rows, recordings)
    if count[0] == k and mode == "after":  # the part in place, the next task not written
        die()
    return out

results.ResultStore.write_part = write_part
from mjrotor.cli.sweep import main
sys.exit(main(sys.argv[3:]))
"""


def _rows_in_parts(parts: Path) -> list[str]:
    """run_ids of every finished part (parts are renamed into place whole)."""
    return [r for part in parts.glob("part-*.parquet") for r in pq.read_table(part, columns=["run_id"])["run_id"]
            .to_pylist()]


def test_sigkill_at_random_points_then_resume_gives_the_same_table(paper_run, tmp_path):
    """SIGKILL of a sweep at random points, each followed by a rerun, gives every run exactly once
    with results equal to an uninterrupted sweep's, bit for bit. The kill is delivered from inside
    the sweep (deterministic: never a race with the sweep's progress): at the k-th part written
    (k drawn from a seeded RNG over the parts left), either before the part is begun, with its
    bytes in the temporary file but not renamed, or just after it is in place. The first kill stops
    a pool of 2 workers, the later ones a sweep in its own process (``--jobs 1``); the uninterrupted
    table is the 2-job one, so the resumed table also shows that the job count changes nothing."""
    import random

    spec, full_out, _ = paper_run
    n_parts = len(list((full_out / "parts").glob("part-*.parquet")))
    assert n_parts >= 4, n_parts
    out = tmp_path / "killed"
    parts = out / "parts"
    rng = random.Random(17)
    done = 0
    for jobs, mode in ((2, "mid"), (1, "before"), (1, "after")):
        k = rng.randint(1, 2)  # parts of this invocation (each resumes with fewer runs left)
        before = set(_rows_in_parts(parts)) if parts.is_dir() else set()
        proc = subprocess.run(
            [sys.executable, "-c", KILL_AT_PART, str(k), mode, str(spec), "--out", str(out), "--jobs", str(jobs),
             "-q", "--no-plot"], cwd=ROOT, capture_output=True, text=True, start_new_session=True, timeout=300)
        assert proc.returncode == -signal.SIGKILL, proc.stderr
        now = set(_rows_in_parts(parts))
        assert before <= now and len(now) < N_REDUCED, (mode, len(before), len(now))
        assert (len(now) > len(before)) == (mode == "after" or k > 1), (mode, k, len(before), len(now))
        if mode == "mid":
            assert list(parts.glob(".*.part")), "the killed part's temporary file"
        done = len(now)
    again = subprocess.run(sweep_cmd(spec, out, "-q", jobs=1), capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert again.returncode == 0, again.stderr
    ran, skipped = map(int, re.search(r"ran (\d+) \(0 failed\), (\d+) already done", again.stdout).groups())
    assert (ran, skipped) == (N_REDUCED - done, done)
    resumed = pq.read_table(out / "results.parquet")
    ids = resumed["run_id"].to_pylist()
    assert len(ids) == len(set(ids)) == N_REDUCED  # every run exactly once
    same_rows(resumed, pq.read_table(full_out / "results.parquet"))
    assert not list(out.rglob(".*.part"))  # no temporary file left behind


def test_ray_results_equal_local(paper_run, tmp_path):
    ray = pytest.importorskip("ray")
    spec, full_out, _ = paper_run
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        report = run_sweep(spec, tmp_path / "ray", executor="ray", jobs=2, progress=False, plot=False)
    finally:
        ray.shutdown()
    assert report.executor.startswith("ray") and report.ran == N_REDUCED
    same_rows(report.table, pq.read_table(full_out / "results.parquet"))


def _rows(points, backend: str, chunk: int) -> list[dict]:
    rows = []
    for i in range(0, len(points), chunk):
        rows += run_task(Task(tuple(points[i : i + chunk]), backend)).rows
    return [{k: v for k, v in r.items() if not k.startswith("time_")} for r in rows]


def test_batched_groups_match_single_runs(tmp_path):
    spec = tmp_path / "b.yaml"
    spec.write_text(
        "airframes: [x4]\npropellers: ['5030_2', '5040_2', '4045_3_BN']\n"
        "fields: {propulsion.rotor_inertia: [0.0, 5.0e-6]}\n"
        "scenarios: [{name: gust, duration: 0.3}, {name: step_roll, duration: 0.3}]\n"
    )
    points = expand(load_sweep(spec))
    assert {p.backend for p in points} == {"batch"} and len(points) == 12  # one engine for every point
    # a batch's results do not depend on its companions, so chunking and resuming are free
    gust = [p for p in points if p.scenario == "gust"]
    assert _rows(gust, "batch", 3) == _rows(gust, "batch", 1)
    # and equal single runs bit for bit (a single run is a batch of one)
    for b, s in zip(_rows(points, "batch", 6), _rows(points, "single", 1), strict=True):
        assert b["sim_path"] == "batch" and s["sim_path"] == "single"
        assert {k: v for k, v in b.items() if k != "sim_path"} == {k: v for k, v in s.items() if k != "sim_path"}


def test_closed_loop_points_fly_as_one_batch(tmp_path):
    """Fleet issue item 4: closed-loop points sharing rotor count and scenario run as one batch,
    each with its own controller; the same metrics as single runs, whatever the companions."""
    spec = tmp_path / "c.yaml"
    spec.write_text(
        "airframes: [h6, hex_plus]\nfields: {mass: [0.65, 0.75]}\n"
        "scenarios: [{name: step_xyz, duration: 2.0}]\n"
    )
    points = expand(load_sweep(spec))
    assert [p.backend for p in points] == ["batch"] * 4
    batched = _rows(points, "batch", 4)
    assert all(r["sim_path"] == "batch" and r["status"] == "ok" for r in batched)
    assert all(0 < r["metric.settling_time_s"] < 1.5 for r in batched)  # they really fly the step
    assert _rows(points, "batch", 2) == batched == _rows(points, "batch", 1)  # companions change nothing
    for b, s in zip(batched, _rows(points, "single", 1), strict=True):
        for k, v in b.items():
            if isinstance(v, float) and k.startswith("metric."):
                assert np.isclose(v, s[k], rtol=1e-9, atol=1e-12), k


def test_failed_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    spec = tmp_path / "fail.yaml"
    spec.write_text(
        "airframes: [x4]\nfields: {mass: [0.5, 0.01]}\n"  # 10 g: T/W 184 leaves the 10 km box
        "scenarios: [{name: climb_max, duration: 1.0}]\n"
        "model: paper\n"  # without drag: no terminal speed holds it inside
    )
    out = tmp_path / "out"
    report = run_sweep(spec, out, jobs=1, record="failed", progress=False, plot=False)
    rows = {r["field.mass"]: r for r in report.table.to_pylist()}
    assert rows[0.5]["status"] == "ok" and rows[0.5]["recording"] is None
    bad = rows[0.01]
    assert bad["status"] == "failed" and "diverged" in bad["error"] and "bounding box" in bad["error"]
    assert bad["analysis.thrust_to_weight"] > 100  # the analyses still ran
    assert (out / bad["recording"]).stat().st_size > 0  # the way to the divergence, as .rrd
    assert report.n_failed == 1
    again = run_sweep(spec, out, jobs=1, progress=False, plot=False)
    assert (again.ran, again.skipped) == (0, 2)
    retry = run_sweep(spec, out, jobs=1, retry_failed=True, progress=False, plot=False)
    assert (retry.ran, retry.table.num_rows) == (1, 2)


def test_seeded_perturbation_is_reproducible():
    from mjrotor.sweep.worker import perturb_state
    from mjrotor.types.state import VehicleState

    s0 = VehicleState.at_rest(4)
    sigma = {"position_m": 0.01, "euler_deg": 2.0, "velocity_m_s": 0.1, "omega_body_rad_s": 0.1}
    a, b, c = perturb_state(s0, sigma, 1), perturb_state(s0, sigma, 1), perturb_state(s0, sigma, 2)
    assert np.array_equal(a.quaternion, b.quaternion) and np.array_equal(a.position, b.position)
    assert not np.allclose(a.omega_body, c.omega_body)
    assert np.linalg.norm(a.quaternion) == pytest.approx(1.0)
    # one deviation does not change the others' draws
    only_rate = perturb_state(s0, {"omega_body_rad_s": 0.1}, 1)
    assert np.array_equal(only_rate.omega_body, a.omega_body) and np.array_equal(only_rate.position, s0.position)


def test_a_sweep_point_flies_what_run_flies_battery_in_the_loop(tmp_path):
    """A point (alone and in a batch) flies exactly what ``mjrotor run`` (fly) flies: the battery in
    the loop included. A pack with a high internal resistance sags under the climb and caps w_max,
    so the same flight without the battery ends elsewhere."""
    from mjrotor.model.airframe import parse_airframe
    from mjrotor.scenarios.flight import fly
    from mjrotor.sweep.worker import flatten

    spec = tmp_path / "bat.yaml"
    spec.write_text("airframes: [h6]\nfields: {battery.cell_resistance: [0.08, 0.09]}\n"
                    "scenarios: [{name: step_xyz, duration: 1.0}]\n")
    points = expand(load_sweep(spec))
    batch = _rows(points, "batch", 2)
    for point, in_batch in zip(points, batch, strict=True):
        alone = _rows([point], "single", 1)[0]
        af = parse_airframe(point.airframe_spec, source=point.airframe_source)
        run = fly(af, point.scenario, duration=point.duration, params=point.params)
        want = {**flatten(run.metrics, "metric."), **flatten(run.crosscheck.as_dict(), "crosscheck.")}
        for row in (alone, in_batch):
            assert row["status"] == "ok", row["error"]
            for k, v in want.items():  # bit for bit, NaN (a step never reached) as NaN
                assert row[k] == v or (isinstance(v, float) and math.isnan(v) and math.isnan(row[k])), k
        assert run.battery is not None and run.battery.ended == "voltage sag: w_max too low to hover"
        unlimited = fly(af, point.scenario, duration=point.duration, params=point.params, battery=False)
        assert unlimited.metrics["final_position_error_m"] != run.metrics["final_position_error_m"]
