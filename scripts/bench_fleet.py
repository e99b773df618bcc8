"""Fleet-scale speed: world-steps/s of B vehicles hovering closed-loop, all paths in one run.

For B = 1, 64, 1024 and three rate sets (500 Hz Euler physics with the controller at 500 Hz
or 100 Hz, and 1 kHz RK4 physics with the controller at 500 Hz), this times, one after the
other in this process:

* ``bare``: one ``mujoco.rollout`` call of the engine's own compiled model (the force model installed)
  at the same rate, with constant hover commands, one MjData per thread — the baseline;
* ``mujoco``: mjrotor's closed-loop hover through MuJoCo (:class:`mjrotor.physics.engine.BatchSimulator`:
  the cascade controller and its allocator flown compiled inside the engine's stepping, the force
  model at every stage);
* ``analytic``: the same controller on mjrotor's batched Newton-Euler model
  (:meth:`mjrotor.physics.analytic.AnalyticModel.run`, explicit Euler or RK4 to match the rate set;
  compiled by numba when it is installed);
* ``crazyflow``: crazyflow 0.4's own hover (JAX, its Crazyflie, state controller at 100 Hz,
  explicit Euler at 500 Hz) flown with its documented loop (``sim.state_control(cmd);
  sim.step(sim.freq // sim.control_freq)`` each control period), when a Python with crazyflow is given by
  ``--crazyflow-python`` or ``$MJROTOR_CRAZYFLOW_PYTHON`` (``pip install crazyflow`` in its own
  environment: it pins its own JAX). It is compared with mjrotor's 500 Hz Euler set with the
  whole controller at 500 Hz (crazyflow runs its position loop at only 100 Hz).

A world-step is one vehicle advanced by one physics step. Memory per vehicle is stated.

    python scripts/bench_fleet.py [--airframe x4] [--sizes 1 64 1024] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

import mjrotor
from mjrotor.control import CascadeController, Hold
from mjrotor.physics.analytic import AnalyticModel
from mjrotor.physics.engine import BatchSimulator
from mjrotor.physics.forcemodel import Effects
from mjrotor.scenarios import hover_start

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import load_average, verdict  # noqa: E402

FLEET_TARGET, FLEET_TARGET_B = 0.8, 1024  # the closed loop through MuJoCo >= 0.8x the bare rollout at B >= 1024
RATE_SETS = {  # physics integrator and step, controller period
    "euler_500hz_ctrl500": {"integrator": "euler", "timestep": 0.002, "control_period": 0.002},
    "euler_500hz_ctrl100": {"integrator": "euler", "timestep": 0.002, "control_period": 0.01},
    "rk4_1khz_ctrl500": {"integrator": "rk4", "timestep": 0.001, "control_period": 0.002},
    # the same without rotor inertia: nothing is applied per physics step, so mjrotor steps each
    # control tick in one mujoco.batch call (the bare rollout has no gyroscopic torque either)
    "euler_500hz_ctrl100_no_gyro": {"integrator": "euler", "timestep": 0.002, "control_period": 0.01,
                                    "gyroscopic": False},
}
CRAZYFLOW_SET = "euler_500hz_ctrl500"  # crazyflow: 500 Hz Euler, attitude at 500 Hz, state at 100 Hz
ROOT = Path(__file__).resolve().parents[1]


def n_steps_for(B: int, integrator: str) -> int:
    budget = 300_000 if integrator == "euler" else 150_000  # world-steps per measurement
    return int(min(2000, max(100, budget // B)))


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def bare_rollout(af, rates: dict, B: int, n: int) -> float:
    model = BatchSimulator(af, 1, integrator=rates["integrator"], timestep=rates["timestep"],
                           gyroscopic=rates.get("gyroscopic", True)).model  # the engine's own compiled model
    nthread = 1 if B == 1 else os.cpu_count() or 1
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    hover = mjrotor.hover_allocation(af).omega2
    d = datas[0]
    d.qpos[:3] = (0, 0, 1)
    d.act[:] = hover
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    init = np.empty(mujoco.mj_stateSize(model, full))
    mujoco.mj_getState(model, d, init, full)
    init = np.tile(init, (B, 1))
    ctrl = np.broadcast_to(hover, (B, n, af.n_rotors)).copy()
    state = np.empty((B, n, init.shape[1]))
    rollout.rollout(model, datas, init, ctrl[:, :10], state=state[:, :10])  # warm the pool
    return B * n / timed(lambda: rollout.rollout(model, datas, init, ctrl, state=state))


def mujoco_fleet(af, rates: dict, B: int, n: int) -> tuple[float, float]:
    sim = BatchSimulator(af, B, integrator=rates["integrator"], timestep=rates["timestep"],
                         nthread=1 if B == 1 else 0, gyroscopic=rates.get("gyroscopic", True))
    ctrl = CascadeController(af, Hold((0.0, 0.0, 1.0)), period=rates["control_period"])
    init = hover_start(af)
    duration = n * sim.dt
    result = {}

    def go():
        result["traj"] = sim.run(ctrl, duration, init, record_every=None)

    seconds = timed(go)
    final_z = result["traj"].position[:, -1, 2]
    return B * n / seconds, float(np.max(np.abs(final_z - 1.0)))


def analytic_fleet(af, rates: dict, B: int, n: int) -> tuple[float, float]:
    model = AnalyticModel(af, rates["timestep"], integrator=rates["integrator"],
                          effects=Effects(gyroscopic=rates.get("gyroscopic", True)))
    ctrl = CascadeController(af, Hold((0.0, 0.0, 1.0)), period=rates["control_period"])
    init = hover_start(af)
    result = {}

    def go():
        result["traj"] = model.run(ctrl, n * rates["timestep"], init, n_vehicles=B, record_every=None)

    seconds = timed(go)
    return B * n / seconds, float(np.max(np.abs(result["traj"].position[:, -1, 2] - 1.0)))


def crazyflow_rates(python: str, sizes: list[int]) -> dict[int, dict]:
    script = ROOT / "scripts" / "crazyflow_hover.py"
    out = subprocess.run([python, str(script), "--worlds", *map(str, sizes), "--periods", "200"],
                         capture_output=True, text=True, timeout=1800)
    if out.returncode != 0:
        raise RuntimeError(out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "crazyflow failed")
    rows = json.loads(out.stdout.strip().splitlines()[-1])
    return {r["worlds"]: r for r in rows}


MEMORY_PROBE = """
import os, sys, mjrotor
from mjrotor.physics.engine import BatchSimulator
from mjrotor.scenarios import hover_start
def rss():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
af = mjrotor.load_airframe(sys.argv[1])
hover = mjrotor.hover_allocation(af).omega2
one = BatchSimulator(af, 1)  # libraries, the compiled stepping and the thread pool loaded
one.set_state(hover_start(af))
one.step(hover)
r0 = rss()
sim = BatchSimulator(af, 1024)
sim.set_state(hover_start(af))
sim.step(hover)
print((rss() - r0) / 1024)
"""


def batch_memory_per_vehicle(airframe: str) -> float:
    """Resident memory a batch of 1024 adds, per vehicle, measured in a fresh process."""
    out = subprocess.run([sys.executable, "-c", MEMORY_PROBE, airframe], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def find_crazyflow(explicit: str | None) -> str | None:
    cand = explicit or os.environ.get("MJROTOR_CRAZYFLOW_PYTHON")
    if cand:
        return cand
    try:
        import crazyflow  # noqa: F401

        return sys.executable
    except ImportError:
        return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--airframe", default="x4")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--crazyflow-python", help="a Python that has crazyflow installed")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved repetitions; the best of each is kept")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    af = mjrotor.load_airframe(args.airframe)
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    log(f"before: {load_average()}; interleaved, best of {args.repeat} each")
    result: dict = {"airframe": af.name, "n_rotors": af.n_rotors, "cpu_count": os.cpu_count(),
                    "mjrotor_world_steps_s": {}, "bare_rollout_world_steps_s": {}, "ratio_vs_bare": {},
                    "max_hover_error_m": {}}
    for name, rates in RATE_SETS.items():
        for key in ("mjrotor_world_steps_s", "bare_rollout_world_steps_s", "ratio_vs_bare", "max_hover_error_m"):
            result[key][name] = {}
        for B in args.sizes:
            n = n_steps_for(B, rates["integrator"])
            # interleaved, best of `repeat`: this machine is shared and noisy
            bares, fleets, ans = [], [], []
            for _ in range(args.repeat):
                bares.append(bare_rollout(af, rates, B, n))
                fleet, err_m = mujoco_fleet(af, rates, B, n)
                an, err_a = analytic_fleet(af, rates, B, n)
                fleets.append(fleet)
                ans.append(an)
            bare, fleet, an = max(bares), max(fleets), max(ans)
            result["bare_rollout_world_steps_s"][name][B] = bare
            result["mjrotor_world_steps_s"][name][B] = {"mujoco": fleet, "analytic": an}
            result["ratio_vs_bare"][name][B] = {"mujoco": fleet / bare, "analytic": an / bare}
            result["max_hover_error_m"][name][B] = {"mujoco": err_m, "analytic": err_a}
            target = f"; closed loop {verdict(fleet / bare, FLEET_TARGET)}" if B >= FLEET_TARGET_B else ""
            log(f"{name:27s} B={B:5d} steps={n:5d}  bare rollout {bare:11.0f}  mjrotor mujoco {fleet:11.0f} "
                f"({fleet / bare:.2f}x)  mjrotor analytic {an:11.0f} ({an / bare:.2f}x)  world-steps/s{target}")
    per_vehicle = batch_memory_per_vehicle(af.name)
    sim = BatchSimulator(af, 1)
    result["memory_per_vehicle_bytes"] = {
        "mujoco_batch_resident": int(per_vehicle),
        "mujoco_state_row": int(sim._batch.state[0].nbytes),
        "analytic_state": int((12 + af.n_rotors) * 8),
        "recorded_sample": int((7 + 6 + af.n_rotors) * 8),
    }
    log(f"memory per vehicle: a batch of 1024 adds {per_vehicle:.0f} B resident per vehicle (state row "
        f"{int(sim._batch.state[0].nbytes)} B; one MjData per thread is shared); analytic state "
        f"{(12 + af.n_rotors) * 8} B; each recorded sample {(7 + 6 + af.n_rotors) * 8} B")
    python = find_crazyflow(args.crazyflow_python)
    if python:
        try:
            cf = crazyflow_rates(python, args.sizes)
            result["crazyflow_world_steps_s"] = {B: r["world_steps_s"] for B, r in cf.items()}
            for B, r in cf.items():
                ours = result["mjrotor_world_steps_s"][CRAZYFLOW_SET][B]
                best = max(ours.values())
                log(f"crazyflow    B={B:5d}  {r['world_steps_s']:11.0f} world-steps/s (JAX {r['jax']}, 500 Hz Euler)"
                    f"   mjrotor fastest at the same rates {best:11.0f}  ratio {best / r['world_steps_s']:.2f}x")
                result.setdefault("ratio_vs_crazyflow", {})[B] = best / r["world_steps_s"]
        except (OSError, RuntimeError, subprocess.TimeoutExpired, json.JSONDecodeError) as exc:
            log(f"crazyflow: not timed ({exc})")
    else:
        log("crazyflow: not installed here (give --crazyflow-python or $MJROTOR_CRAZYFLOW_PYTHON)")
    result["load_average"] = load_average()
    log(result["load_average"])
    if args.json:
        print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
