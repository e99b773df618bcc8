"""Time crazyflow's own closed-loop hover (run by scripts/bench_fleet.py in crazyflow's environment).

crazyflow (JAX, 4 rotors) is installed in an environment of its own (``pip install crazyflow``);
this script runs there and prints one JSON line: world-steps/s per number of worlds, for its
default Crazyflie, first-principles dynamics, explicit Euler at ``--freq`` Hz and its Mellinger
state controller at ``--state-freq`` Hz holding a hover at 1 m. Compilation is excluded (a
warm-up run first), as a user running long batches would see it.

    /path/to/crazyflow-env/bin/python scripts/crazyflow_hover.py --worlds 1 64 1024
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np
from crazyflow.control import Control
from crazyflow.sim import Sim


def hover_rate(worlds: int, steps: int, freq: int, state_freq: int) -> dict:
    sim = Sim(n_worlds=worlds, n_drones=1, control=Control.state, freq=freq, state_freq=state_freq)
    sim.reset()
    cmd = np.zeros((worlds, 1, 16))
    cmd[..., 2] = 1.0  # hover at 1 m
    cmd[..., 12] = 1.0  # identity attitude quaternion (x, y, z, w)
    sim.state_control(jnp.asarray(cmd))
    sim.step(steps)  # warm-up: compiles
    jax.block_until_ready(sim.data.states.pos)
    start = time.perf_counter()
    sim.step(steps)
    jax.block_until_ready(sim.data.states.pos)
    elapsed = time.perf_counter() - start
    z = float(np.asarray(sim.data.states.pos)[0, 0, 2])
    return {"worlds": worlds, "steps": steps, "seconds": elapsed, "world_steps_s": worlds * steps / elapsed,
            "final_z_m": z, "jax": jax.__version__}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--freq", type=int, default=500)
    ap.add_argument("--state-freq", type=int, default=100)
    args = ap.parse_args()
    rows = [hover_rate(w, args.steps, args.freq, args.state_freq) for w in args.worlds]
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
