"""Open-loop stepping speed: mjrotor's Simulator (trajectory recorded) against a bare mj_step loop.

Both run the same model with the same integrator in this process, one after the other, so the
ratio is meaningful on a noisy machine. Also prints the analytic model's steps/s.

    python scripts/bench_sim.py [--airframe h6] [--seconds 10] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

import mjrotor
from mjrotor.physics.analytic import AnalyticModel
from mjrotor.physics.commands import HeldCommands
from mjrotor.physics.simulator import Simulator
from mjrotor.scenarios import hover_start

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import best_of, load_average, verdict  # noqa: E402

TARGET = 0.5  # mjrotor's steps/s against a bare mj_step loop on the same model


def bench(af: mjrotor.Airframe, seconds: float, repeat: int, label: str) -> dict:
    sim = Simulator(af)
    n = int(round(seconds / sim.dt))
    rng = np.random.default_rng(0)
    hover = mjrotor.hover_allocation(af).omega2
    commands = HeldCommands(hover * rng.uniform(0.98, 1.02, size=(int(seconds / 0.002), af.n_rotors)), 0.002)
    init = hover_start(af)

    def bare():
        m, d = sim.model, sim.data
        sim.set_state(init)
        for i in range(n):
            d.ctrl[:] = commands.omega2[min(i // 2, len(commands.omega2) - 1)]
            mujoco.mj_step(m, d)

    def ours():
        sim.run(commands, seconds, init)

    t_bare = best_of(repeat, bare)
    t_ours = best_of(repeat, ours)
    path = "step loop (gyroscopic torque on)" if sim.needs_step_loop else "mujoco.rollout"
    return {"label": label, "path": path, "steps": n, "bare_steps_s": n / t_bare, "mjrotor_steps_s": n / t_ours,
            "ratio": t_bare / t_ours}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--airframe", default="h6")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    af = mjrotor.load_airframe(args.airframe)
    spec = copy.deepcopy(af.spec)
    spec["propulsion"]["rotor_inertia"] = 0.0
    no_gyro = mjrotor.parse_airframe(spec, source=f"<{af.name} without rotor inertia>")
    rows = [bench(af, args.seconds, args.repeat, f"{af.name}"), bench(no_gyro, args.seconds, args.repeat,
                                                                       f"{af.name}, J_TP = 0")]
    model = AnalyticModel(af)
    steps = 2000
    cmds = np.tile(mjrotor.hover_allocation(af).omega2, (steps, 1))
    t_an = best_of(args.repeat, lambda: model.simulate(hover_start(af), cmds))
    result = {"airframe": af.name, "integrator": af.simulation.integrator, "timestep": af.simulation.timestep,
              "runs": rows, "analytic_steps_s": steps / t_an}
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"open-loop stepping, {af.name}, {af.simulation.integrator} at {af.simulation.timestep * 1e3:g} ms, "
          f"{args.seconds:g} s flights, best of {args.repeat}")
    for r in rows:
        print(f"  {r['label']:22s} {r['path']:34s} mjrotor {r['mjrotor_steps_s']:9.0f} steps/s   "
              f"bare mj_step {r['bare_steps_s']:9.0f} steps/s   {verdict(r['ratio'], TARGET)}")
    print(f"  analytic model (numpy, one vehicle): {result['analytic_steps_s']:.0f} steps/s")
    print(load_average())
    return 0


if __name__ == "__main__":
    sys.exit(main())
