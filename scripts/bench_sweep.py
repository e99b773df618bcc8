"""Sweep throughput, from one run of this script:

1. runs/s of one sweep with ``--jobs 2`` against ``--jobs 1`` (end to end: expansion, workers,
   analyses, flights, metrics, cross-checks, result parts and the table; target >= 1.7x on two cores);
2. world-steps/s of the sweep's batched open-loop path (the engine's ``mujoco.batch`` over the
   group's models, the force model at every stage, with its own set-up and trajectories) against a
   bare ``mujoco.rollout`` call on the same models, initial states and controls, at the same thread
   count, with no callbacks (target >= 0.8x).

    python scripts/bench_sweep.py [--runs 192] [--duration 1.0] [--vehicles 64] [--steps 2000] [--json]

Timings are best of ``--repeat``; the machine is shared, so expect some noise.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import yaml
from mujoco import rollout

from mjrotor.model.airframe import load_airframe, parse_airframe
from mjrotor.physics import forces
from mjrotor.physics.engine import Simulator
from mjrotor.scenarios import get_scenario
from mjrotor.sweep import run_sweep
from mjrotor.sweep.grouping import PointFlight, fly_batch_group
from mjrotor.sweep.worker import perturb_state

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import load_average, verdict  # noqa: E402


def best_of(repeat: int, *fns) -> list[float]:
    """Best wall time of each function, timed in turn ``repeat`` times (interleaved, so a load
    that comes and goes on a shared machine affects each alike)."""
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, out in zip(fns, times, strict=True):
            t = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t)
    return [min(t) for t in times]


# ---------------------------------------------------------------------------------------------
# 1. runs/s, 2 jobs against 1


def sweep_spec(folder: Path, runs: int, duration: float) -> Path:
    """A paper-like grid of about ``runs`` runs: layouts x propellers x open-loop flights."""
    airframes = ["x4", "h6", "o8"]
    props = ["4045_2_BN", "4045_3_BN", "5030_2", "5040_2"]
    scenarios = ["climb_max", "step_roll", "step_pitch", "spin_up"]
    per_design = len(airframes) * len(scenarios)
    n_props = max(1, min(len(props), round(runs / per_design)))
    n_mass = max(1, round(runs / (per_design * n_props)))  # then masses 0.45, 0.455, ... kg
    spec = {
        "name": "bench",
        "airframes": airframes,
        "propellers": props[:n_props],
        "scenarios": [{"name": s, "duration": duration} for s in scenarios],
    }
    if n_mass > 1:
        spec["fields"] = {"mass": [round(0.45 + 0.005 * i, 6) for i in range(n_mass)]}
    path = folder / "bench.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def bench_jobs(runs: int, duration: float, repeat: int) -> dict:
    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        spec = sweep_spec(Path(tmp), runs, duration)
        runs = {}

        def sweep(jobs: int):
            def go():
                report = run_sweep(
                    spec, Path(tmp) / f"out{jobs}-{time.time_ns()}", jobs=jobs, progress=False, plot=False
                )
                assert report.ran == len(report.points) and report.n_failed == 0
                runs[jobs] = len(report.points)

            return go

        walls = best_of(repeat, sweep(1), sweep(2))
        for jobs, wall in zip((1, 2), walls, strict=True):
            out[f"jobs{jobs}"] = {"runs": runs[jobs], "wall_s": wall, "runs_per_s": runs[jobs] / wall}
        # the fixed cost of an invocation: the same sweep again with every run done (resume)
        done = Path(tmp) / "done"
        run_sweep(spec, done, jobs=2, progress=False, plot=False)
        (out["resume_nothing_left_s"],) = best_of(
            repeat, lambda: run_sweep(spec, done, jobs=2, progress=False, plot=False)
        )
    out["speedup_2_vs_1"] = out["jobs2"]["runs_per_s"] / out["jobs1"]["runs_per_s"]
    return out


# ---------------------------------------------------------------------------------------------
# 2. world-steps/s, batched open-loop path against bare mujoco.rollout


def group(vehicles: int, steps: int, rotor_inertia: float):
    """``vehicles`` hover points of one airframe (as a seeds x perturb grid gives), J_TP set."""
    base = load_airframe("x4")
    spec = copy.deepcopy(base.spec)
    spec["propulsion"] = {**spec["propulsion"], "rotor_inertia": rotor_inertia}
    af = parse_airframe(spec, source="x4 (bench)")
    sc = get_scenario("gust")  # open loop, a disturbance: the rollout carries qfrc_applied too
    params = sc.params()
    duration = steps * af.simulation.timestep
    setups = []
    for seed in range(vehicles):
        setup = sc.build(af, params, duration)
        setup.initial = perturb_state(setup.initial, {"euler_deg": 1.0, "omega_body_rad_s": 0.1}, seed)
        setups.append(setup)
    return [af] * vehicles, setups, [duration] * vehicles


def bare_rollout_inputs(airframes, setups, durations):
    """The engine's own models, initial states and per-step controls (commands and disturbance)."""
    sims = {id(a): Simulator(a) for a in airframes}
    models, inits, controls = [], [], []
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    for af, setup, dur in zip(airframes, setups, durations, strict=True):
        sim = sims[id(af)]
        n = int(round(dur / sim.dt))
        d = mujoco.MjData(sim.model)
        d.qpos[:3] = setup.initial.position
        d.qpos[3:7] = setup.initial.quaternion
        d.qvel[3:6] = setup.initial.omega_body
        d.act[:] = np.sqrt(setup.initial.rotor_omega2)
        init = np.empty(mujoco.mj_stateSize(sim.model, full))
        mujoco.mj_getState(sim.model, d, init, full)
        ctrl = np.clip(setup.commands.per_step(n, sim.dt), 0.0, sim.omega2_max[0])
        dist = setup.disturbance.sample(setup.initial.time + np.arange(n) * sim.dt)
        models.append(sim.model)
        inits.append(init)
        controls.append(np.concatenate([ctrl, dist], axis=1))
    return models, np.stack(inits), np.stack(controls)


def bench_batched(vehicles: int, steps: int, repeat: int) -> dict:
    return {f"nthread{n}": bench_batched_at(n, vehicles, steps, repeat) for n in (1, 2)}


def bench_batched_at(nthread: int, vehicles: int, steps: int, repeat: int) -> dict:
    """The sweep's batch path (the engine, every term of the force model at every stage) against a
    bare mujoco.rollout of the same models with no callbacks (which cannot apply those terms)."""
    world_steps = vehicles * steps
    afs, setups, durs = group(vehicles, steps, 5.0e-6)
    models, inits, controls = bare_rollout_inputs(afs, setups, durs)
    sc = get_scenario("gust")
    hows = [PointFlight(sc, sc.params(), d, {}, crosscheck=False) for d in durs]
    datas = [mujoco.MjData(models[0]) for _ in range(nthread)]
    spec = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED

    def bare():
        forces.uninstall()
        try:
            rollout.rollout(models, datas, inits, controls, control_spec=spec)
        finally:
            forces.install()

    bare_s, batch = best_of(
        repeat, bare, lambda: fly_batch_group(afs, setups, hows, nthread),
    )
    return {
        "bare_rollout_world_steps_s": world_steps / bare_s,
        "sweep_batch_path_world_steps_s": world_steps / batch,
        "ratio_batch_path_vs_bare": bare_s / batch,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=192, help="about this many runs in the jobs benchmark")
    ap.add_argument("--duration", type=float, default=1.0, help="s per flight in the jobs benchmark")
    ap.add_argument("--vehicles", type=int, default=64, help="points in the batched group")
    ap.add_argument("--steps", type=int, default=2000, help="physics steps per point in the batched group")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    result = {
        "jobs": bench_jobs(args.runs, args.duration, args.repeat),
        "batched_open_loop": bench_batched(args.vehicles, args.steps, max(args.repeat, 3)),
        "vehicles": args.vehicles,
        "steps": args.steps,
    }
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    j = result["jobs"]
    print(
        f"sweep of {j['jobs1']['runs']} runs ({args.duration:g} s flights, cross-checked): "
        f"1 job {j['jobs1']['runs_per_s']:.2f} runs/s ({j['jobs1']['wall_s']:.1f} s), "
        f"2 jobs {j['jobs2']['runs_per_s']:.2f} runs/s ({j['jobs2']['wall_s']:.1f} s): "
        f"{verdict(j['speedup_2_vs_1'], 1.7)}; an invocation with nothing left to run takes "
        f"{j['resume_nothing_left_s']:.2f} s"
    )
    for key, b in result["batched_open_loop"].items():
        print(
            f"batched open loop, {args.vehicles} x {args.steps} steps, {key}: bare mujoco.rollout (no force "
            f"model) {b['bare_rollout_world_steps_s'] / 1e3:.0f}k world-steps/s; the sweep's batch path "
            f"{b['sweep_batch_path_world_steps_s'] / 1e3:.0f}k ({verdict(b['ratio_batch_path_vs_bare'], 0.8)})"
        )
    print(load_average())
    return 0


if __name__ == "__main__":
    sys.exit(main())
