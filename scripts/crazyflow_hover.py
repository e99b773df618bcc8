"""Time crazyflow's documented control loop (run by scripts/bench_envs.py and bench_fleet.py in
crazyflow's own environment).

crazyflow (JAX, 4 rotors) is installed in an environment of its own (``pip install crazyflow``);
this script runs there and prints one JSON line: world-steps/s per number of worlds, for its
default Crazyflie and dynamics at ``--freq`` Hz (explicit Euler) and its state controller at
``--state-freq`` Hz holding a hover at 1 m, flown with the loop crazyflow documents,

    sim.state_control(cmd); sim.step(sim.freq // sim.control_freq)

once per control period (a new command every period, as a learning loop gives one). Compilation
is excluded (a warm-up first), as a user running long batches would see it. (An earlier version
of this script called ``sim.step(1000)`` once, a slower invocation: about 0.46M world-steps/s at
1024 worlds against about 2.1M for the documented loop on the same machine.)

    /path/to/crazyflow-env/bin/python scripts/crazyflow_hover.py --worlds 1 64 1024

``--serve``: read requests ``WORLDS PERIODS`` from stdin, one a line, and answer each with one JSON
line (the best of ``--repeat`` windows of PERIODS control periods, compiled once per WORLDS), so
that a benchmark can interleave its own windows with crazyflow's one by one
(scripts/bench_envs.py).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from crazyflow.control import Control
from crazyflow.sim import Sim


class Hover:
    """crazyflow's state-controlled hover of ``worlds`` worlds, compiled (warm)."""

    def __init__(self, worlds: int, freq: int, state_freq: int) -> None:
        self.worlds = worlds
        self.sim = sim = Sim(n_worlds=worlds, n_drones=1, control=Control.state, freq=freq, state_freq=state_freq)
        sim.reset()
        cmd = np.zeros((worlds, 1, 16))  # crazyflow's state command
        cmd[..., 2] = 1.0  # hover at 1 m
        cmd[..., 12] = 1.0  # identity attitude quaternion (x, y, z, w)
        self.cmd = jnp.asarray(cmd)
        self.steps = sim.freq // sim.control_freq
        self.loop(3)  # warm-up: compiles

    def loop(self, n: int) -> None:
        for _ in range(n):
            self.sim.state_control(self.cmd)
            self.sim.step(self.steps)
        jax.block_until_ready(self.sim.data.states.pos)

    def rate(self, periods: int, repeat: int) -> dict:
        best = float("inf")
        for _ in range(repeat):
            start = time.perf_counter()
            self.loop(periods)
            best = min(best, time.perf_counter() - start)
        z = float(np.asarray(self.sim.data.states.pos)[0, 0, 2])
        return {"worlds": self.worlds, "control_periods": periods, "steps_per_period": int(self.steps),
                "seconds": best, "world_steps_s": self.worlds * periods * self.steps / best, "final_z_m": z,
                "jax": jax.__version__}


def hover_rate(worlds: int, periods: int, freq: int, state_freq: int, repeat: int) -> dict:
    return Hover(worlds, freq, state_freq).rate(periods, repeat)


def serve(freq: int, state_freq: int, repeat: int) -> None:
    sims: dict[int, Hover] = {}
    for line in sys.stdin:
        worlds, periods = (int(x) for x in line.split())
        if worlds not in sims:
            sims[worlds] = Hover(worlds, freq, state_freq)
        print(json.dumps(sims[worlds].rate(periods, repeat)), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--periods", type=int, default=200, help="control periods timed")
    ap.add_argument("--freq", type=int, default=500)
    ap.add_argument("--state-freq", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--serve", action="store_true", help="answer 'WORLDS PERIODS' requests from stdin")
    args = ap.parse_args()
    if args.serve:
        serve(args.freq, args.state_freq, args.repeat)
        return
    rows = [hover_rate(w, args.periods, args.freq, args.state_freq, args.repeat) for w in args.worlds]
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
