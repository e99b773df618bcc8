"""Speed of mjrotor's learning environments, and crazyflow's documented loop in the same run.

    python scripts/bench_envs.py                                  # mjrotor alone
    python scripts/bench_envs.py --crazyflow-python /tmp/cf/bin/python

For B = 1, 64, 1024 worlds (x4 hover, actions at 100 Hz, physics 500 Hz, classical RK4 -- the
default -- and MuJoCo's semi-implicit Euler, crazyflow's order): env-steps/s of the vector
environment (``gymnasium.make_vec``; observations, rewards, autoreset and info included) for each
action mode, the same in world-steps/s (physics steps x worlds: crazyflow's unit), and the engine's
own rate without the Gymnasium layer: ``kernel``, the fused step (ctbr inner loops, physics,
rewards, observations: ``Fleet.step``) without Gymnasium and autoreset, and ``engine``, the
compiled integrator alone (5 steps a call). With a Python
that has crazyflow (``python3 -m venv /tmp/cf && /tmp/cf/bin/pip install crazyflow``), crazyflow's
state-controlled hover at the same B with its documented loop (scripts/crazyflow_hover.py), and
the ratios. Both sides timed alike: the best of ``--windows`` windows of ``--periods`` env steps
(control periods), over ``--repeat`` interleaved repetitions; the load average is printed beside.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np

import mjrotor.envs  # noqa: F401  (registers the ids)
from mjrotor.physics import newton_euler as ne
from mjrotor.util import jit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from benchutil import load_average, verdict  # noqa: E402

TARGET, TARGET_B = 5.0, 1024  # the issue's: ctbr world-steps/s >= 5x crazyflow's documented loop at B = 1024


def best_window(step, periods: int, windows: int) -> float:
    """The shortest time (s) of ``periods`` calls of ``step``, best of ``windows``: the way
    scripts/crazyflow_hover.py times crazyflow (best of its repeats of ``--periods`` control
    periods), so that both sides are timed alike on a machine whose load moves."""
    best = float("inf")
    for _ in range(windows):
        start = time.perf_counter()
        for _ in range(periods):
            step()
        best = min(best, time.perf_counter() - start)
    return best


def env_rate(B: int, action: str, periods: int, windows: int, integrator: str) -> float:
    """env-steps/s of the vector env (hover, x4) with steady actions near hover."""
    envs = gymnasium.make_vec("mjrotor/Hover-v0", num_envs=B, airframe="x4", action=action, integrator=integrator)
    envs.reset(seed=0)
    A = envs.single_action_space.shape[0]
    a = np.zeros((B, A), np.float32)
    if action != "rotors":
        f = envs.unwrapped.fleet
        a[:, 0] = 2.0 * f.airframe.weight / f.thrust_max - 1.0
    envs.step(a)
    return periods * B / best_window(lambda: envs.step(a), periods, windows)


def kernel_rate(B: int, periods: int, windows: int, integrator: str) -> float:
    """world-steps/s of the fused step alone (``Fleet.step``, ctbr: the inner loops, the physics,
    rewards and observations in one compiled call) without the Gymnasium layer and autoreset; every
    world restarts before each window."""
    envs = gymnasium.make_vec("mjrotor/Hover-v0", num_envs=B, airframe="x4", action="ctbr", integrator=integrator)
    envs.reset(seed=0)
    f = envs.unwrapped.fleet
    a = np.zeros((B, 4))
    a[:, 0] = 2.0 * f.airframe.weight / f.thrust_max - 1.0
    f.step(a)
    best = float("inf")
    for _ in range(windows):
        f.reset_worlds(np.arange(B))
        best = min(best, best_window(lambda: f.step(a), periods, 1))
    return 5 * periods * B / best


def engine_rate(B: int, periods: int, windows: int, integrator: str) -> float:
    """world-steps/s of the compiled integrator alone (5 physics steps per call, as one action)."""
    envs = gymnasium.make_vec("mjrotor/Hover-v0", num_envs=B, airframe="x4", action="rotors", integrator=integrator)
    envs.reset(seed=0)
    f = envs.unwrapped.fleet
    advance = ne.advance_held_serial if B == 1 else ne.advance_held
    advance(f.y, f.cmd, f.wind, f.prm, f.dt, 5, f.rk4)
    return 5 * periods * B / best_window(lambda: advance(f.y, f.cmd, f.wind, f.prm, f.dt, 5, f.rk4), periods, windows)


def crazyflow_rates(python: str, sizes: list[int], periods: int, windows: int) -> dict[int, float]:
    out = subprocess.run([python, str(ROOT / "scripts" / "crazyflow_hover.py"), "--worlds", *map(str, sizes),
                          "--periods", str(periods), "--repeat", str(windows)],
                         capture_output=True, text=True, timeout=1800)
    if out.returncode != 0:
        raise RuntimeError(out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "crazyflow failed")
    rows = json.loads(out.stdout.strip().splitlines()[-1])
    return {r["worlds"]: r["world_steps_s"] for r in rows}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--actions", nargs="+", default=["ctbr", "rotors", "cta"])
    ap.add_argument("--periods", type=int, default=200, help="env steps per timed window (crazyflow_hover.py's)")
    ap.add_argument("--windows", type=int, default=3, help="timed windows per measurement, the best kept")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved repetitions of everything")
    ap.add_argument("--integrators", nargs="+", choices=["rk4", "euler"], default=["rk4", "euler"])
    ap.add_argument("--crazyflow-python", default=os.environ.get("MJROTOR_CRAZYFLOW_PYTHON"))
    args = ap.parse_args()
    print(f"integrators {' '.join(args.integrators)}, actions 100 Hz, physics 500 Hz; numba: "
          f"{jit.threads()} threads; "
          f"{load_average()} before")
    best: dict[tuple, float] = {}
    cf: dict[int, float] = {}
    for _ in range(args.repeat):
        for integrator in args.integrators:
            for B in args.worlds:
                for action in args.actions:
                    key = (integrator, B, action)
                    best[key] = max(best.get(key, 0.0), env_rate(B, action, args.periods, args.windows, integrator))
                key = (integrator, B, "kernel")
                best[key] = max(best.get(key, 0.0), kernel_rate(B, args.periods, args.windows, integrator))
                key = (integrator, B, "engine")
                best[key] = max(best.get(key, 0.0), engine_rate(B, args.periods, args.windows, integrator))
        if args.crazyflow_python:
            for B, rate in crazyflow_rates(args.crazyflow_python, args.worlds, args.periods, args.windows).items():
                cf[B] = max(cf.get(B, 0.0), rate)
    hz = 5  # physics steps per action (500 Hz / 100 Hz)
    print(f"{load_average()} after")
    head = f"{'integ':>5} {'B':>5} {'mode':>7} {'env-steps/s':>12} {'world-steps/s':>14}"
    print(head + ("  vs crazyflow" if cf else ""))
    for integrator in args.integrators:
        for B in args.worlds:
            for action in [*args.actions, "kernel", "engine"]:
                rate = best[(integrator, B, action)]
                alone = action in ("kernel", "engine")  # world-steps/s already, no Gymnasium layer
                world = rate if alone else hz * rate
                env = "" if alone else f"{rate:>12,.0f}"
                ratio = f"  {world / cf[B]:.2f}x" if B in cf else ""
                print(f"{integrator:>5} {B:>5} {action:>7} {env:>12} {world:>14,.0f}{ratio}")
    for B in args.worlds:
        if B in cf:
            print(f"{'':>5} {B:>5} {'crazyfl':>7} {cf[B] / hz:>12,.0f} {cf[B]:>14,.0f}  (its state control, Euler, "
                  "documented loop)")
    for integrator in args.integrators:
        if TARGET_B in cf and (integrator, TARGET_B, "ctbr") in best:
            ratio = hz * best[(integrator, TARGET_B, "ctbr")] / cf[TARGET_B]
            print(f"ctbr ({integrator}) at B = {TARGET_B} against crazyflow: {verdict(ratio, TARGET)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
