"""Speed of mjrotor's learning environments, and crazyflow's documented loop in the same run.

    python scripts/bench_envs.py                                  # mjrotor alone
    python scripts/bench_envs.py --crazyflow-python /tmp/cf/bin/python

For B = 1, 64, 1024 worlds (x4 hover, actions at 100 Hz, physics 500 Hz, classical RK4 -- the
default -- and MuJoCo's semi-implicit Euler, crazyflow's order): env-steps/s of the vector
environment (``gymnasium.make_vec``; observations, rewards, autoreset and info included) for each
action mode, the same in world-steps/s (physics steps x worlds: crazyflow's unit), and the engine's
own rate without the Gymnasium layer: ``kernel``, the fused step (ctbr inner loops, physics,
rewards, observations, autoreset: ``Fleet.step``) without Gymnasium, and ``engine``, the compiled
integrator alone over the worlds' blocks (5 steps a call). With a Python
that has crazyflow (``python3 -m venv /tmp/cf && /tmp/cf/bin/pip install crazyflow``), crazyflow's
state-controlled hover at the same B with its documented loop (scripts/crazyflow_hover.py), and
the ratios. Both sides timed alike: the best of ``--windows`` windows of ``--periods`` env steps
(control periods), over ``--repeat`` repetitions, crazyflow's windows interleaved with mjrotor's
one by one (its script serves measurements on request: after each ``ctbr`` measurement and after
each B's, crazyflow's at that B); the load average when each best was measured is printed beside it.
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

TARGETS, TARGET_B = {"rk4": 3.0, "euler": 6.0}, 1024  # ctbr world-steps/s against crazyflow's documented loop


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
    rewards, observations and autoreset in one compiled call) without the Gymnasium layer; every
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
    """world-steps/s of the compiled integrator alone over the worlds' blocks (5 physics steps per
    call, as one action)."""
    envs = gymnasium.make_vec("mjrotor/Hover-v0", num_envs=B, airframe="x4", action="rotors", integrator=integrator)
    envs.reset(seed=0)
    f = envs.unwrapped.fleet
    w = f.worlds

    def advance() -> None:
        ne.advance_blocks(w.y, w.cmd, w.drive, w.prm, f.dt, 5, f.rk4, f._chunks, B)

    advance()
    return 5 * periods * B / best_window(advance, periods, windows)


class Crazyflow:
    """crazyflow's documented loop in its own Python (scripts/crazyflow_hover.py --serve), asked for
    one measurement at a time, so that its windows interleave with mjrotor's."""

    def __init__(self, python: str, windows: int) -> None:
        self.proc = subprocess.Popen([python, str(ROOT / "scripts" / "crazyflow_hover.py"), "--serve", "--repeat",
                                      str(windows)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def rate(self, B: int, periods: int) -> float:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(f"{B} {periods}\n")
        self.proc.stdin.flush()
        while True:  # skip what crazyflow itself prints (MuJoCo's warnings)
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError(f"crazyflow_hover.py --serve ended (exit {self.proc.wait()})")
            if line.startswith("{"):
                return float(json.loads(line)["world_steps_s"])

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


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
    load: dict[tuple, float] = {}

    def keep(key: tuple, rate: float) -> None:
        if rate > best.get(key, 0.0):
            best[key], load[key] = rate, os.getloadavg()[0]

    crazyflow = Crazyflow(args.crazyflow_python, args.windows) if args.crazyflow_python else None
    try:
        for _ in range(args.repeat):
            for integrator in args.integrators:
                for B in args.worlds:
                    for action in args.actions:
                        keep((integrator, B, action), env_rate(B, action, args.periods, args.windows, integrator))
                        if crazyflow is not None and action == "ctbr":  # right after: the same load
                            keep(("crazyflow", B), crazyflow.rate(B, args.periods))
                    keep((integrator, B, "kernel"), kernel_rate(B, args.periods, args.windows, integrator))
                    keep((integrator, B, "engine"), engine_rate(B, args.periods, args.windows, integrator))
                    if crazyflow is not None:
                        keep(("crazyflow", B), crazyflow.rate(B, args.periods))
    finally:
        if crazyflow is not None:
            crazyflow.close()
    cf = {B: best[("crazyflow", B)] for B in args.worlds if ("crazyflow", B) in best}
    hz = 5  # physics steps per action (500 Hz / 100 Hz)
    print(f"{load_average()} after")
    head = f"{'integ':>5} {'B':>5} {'mode':>7} {'env-steps/s':>12} {'world-steps/s':>14}"
    print(head + ("  vs crazyflow" if cf else "") + "   load (1 min) at the best")
    for integrator in args.integrators:
        for B in args.worlds:
            for action in [*args.actions, "kernel", "engine"]:
                key = (integrator, B, action)
                rate = best[key]
                alone = action in ("kernel", "engine")  # world-steps/s already, no Gymnasium layer
                world = rate if alone else hz * rate
                env = "" if alone else f"{rate:>12,.0f}"
                ratio = f"  {world / cf[B]:.2f}x" if B in cf else ""
                print(f"{integrator:>5} {B:>5} {action:>7} {env:>12} {world:>14,.0f}{ratio:>8}   {load[key]:.2f}")
    for B in args.worlds:
        if B in cf:
            print(f"{'':>5} {B:>5} {'crazyfl':>7} {cf[B] / hz:>12,.0f} {cf[B]:>14,.0f}{'':>8}   "
                  f"{load[('crazyflow', B)]:.2f}  (its state control, Euler, documented loop)")
    for integrator in args.integrators:
        if TARGET_B in cf and (integrator, TARGET_B, "ctbr") in best:
            ratio = hz * best[(integrator, TARGET_B, "ctbr")] / cf[TARGET_B]
            print(f"ctbr ({integrator}) at B = {TARGET_B} against crazyflow: {verdict(ratio, TARGETS[integrator])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
