"""Stepping speed with every term of the force model on, against bare MuJoCo on the same model.

1. One vehicle, open loop: mjrotor's Simulator (the C force model at every RK4 stage, the
   trajectory kept at every step, divergence checks) against a bare Python loop of ``mj_step`` on
   the same compiled model with no callbacks installed (issue target: >= 0.5x).
2. A batch of B vehicles, open loop: mjrotor's BatchSimulator against a bare ``mujoco.rollout`` of
   the same model, B rollouts on the same threads, no callbacks (target: >= 0.5x).
3. The same one-vehicle flight with the force model as Python callbacks (the fallback without a C
   compiler), and the analytic model's steps/s, for information.

Both sides of each ratio run in this process, one after the other, best of ``--repeat``.

    python scripts/bench_sim.py [--airframe h6] [--seconds 5] [--batch 1024] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

import mjrotor
from mjrotor.physics import native
from mjrotor.physics.analytic import AnalyticModel
from mjrotor.physics.engine import BatchSimulator, Simulator
from mjrotor.physics.wind import Dryden, Wind
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import best_of, load_average, verdict  # noqa: E402

TARGET = 0.5  # mjrotor's steps/s against a bare mj_step loop on the same model


def everything_on(name: str) -> mjrotor.Airframe:
    """The airframe with every term of the force model switched on (rotor aerodynamics, the motor on w
    with spin-up/down constants, gyroscopic and reaction torque, body drag; ground effect and wind
    come from the run)."""
    spec = copy.deepcopy(mjrotor.load_airframe(name).spec)
    spec["propulsion"].update(k_d=2e-5, k_z=1.5e-5, k_h=2e-3, k_flap=1e-6, motor_time_constant_up=0.025,
                              motor_time_constant_down=0.04)
    spec["drag"] = {"linear": [0.05, 0.05, 0.08], "angular": [1e-4, 1e-4, 2e-4], "c_Dx": 0.02, "c_Dy": 0.02,
                    "c_Dz": 0.04}
    return mjrotor.parse_airframe(spec, source=f"<{name}, every term on>")


def inputs(af: mjrotor.Airframe, seconds: float) -> tuple[HeldCommands, VehicleState, Wind]:
    rng = np.random.default_rng(0)
    hover = mjrotor.hover_allocation(af).omega2
    commands = HeldCommands(hover * rng.uniform(0.98, 1.02, size=(int(seconds / 0.002), af.n_rotors)), 0.002)
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, 0.3), rotor_omega2=hover)
    wind = Wind(mean=[2.0, 1.0, 0.0], turbulence=Dryden("light", altitude=5.0, seed=1))
    return commands, init, wind


def bare_loop(sim: Simulator, commands: HeldCommands, n: int) -> float:
    """Seconds of a Python loop of mj_step on the engine's own model, callbacks removed."""
    m = sim.model
    d = mujoco.MjData(m)
    ctrl = commands.per_step(n, sim.dt)
    native.uninstall()
    try:
        def loop() -> None:
            mujoco.mj_resetData(m, d)
            d.qpos[2] = 0.3
            for i in range(n):
                d.ctrl[:] = ctrl[i]
                mujoco.mj_step(m, d)

        return best_of(REPEAT, loop)
    finally:
        native.install()


def bare_rollout(sim: BatchSimulator, commands: HeldCommands, n: int, nthread: int) -> float:
    m = sim.model
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(m)
    d.qpos[2] = 0.3
    init = np.empty(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, init, full)
    inits = np.tile(init, (sim.B, 1))
    ctrl = np.ascontiguousarray(np.broadcast_to(commands.per_step(n, sim.dt)[None], (sim.B, n, m.nu)))
    datas = [mujoco.MjData(m) for _ in range(max(1, nthread))]
    native.uninstall()
    try:
        with rollout.Rollout(nthread=nthread) as ro:
            return best_of(REPEAT, lambda: ro.rollout([m] * sim.B, datas, inits, ctrl))
    finally:
        native.install()


REPEAT = 3


def main() -> int:
    global REPEAT
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--airframe", default="h6")
    ap.add_argument("--seconds", type=float, default=5.0, help="flight length, one vehicle (default 5 s)")
    ap.add_argument("--batch", type=int, default=1024, help="vehicles of the batch (default 1024)")
    ap.add_argument("--batch-seconds", type=float, default=0.5, help="flight length of the batch (default 0.5 s)")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    REPEAT = args.repeat
    af = everything_on(args.airframe)
    commands, init, wind = inputs(af, max(args.seconds, args.batch_seconds))

    sim = Simulator(af, ground=0.0)
    n = int(round(args.seconds / sim.dt))
    t_bare = bare_loop(sim, commands, n)
    t_ours = best_of(REPEAT, lambda: sim.run(commands, args.seconds, init, wind=wind))
    single = {"steps": n, "bare_mj_step_steps_s": n / t_bare, "mjrotor_steps_s": n / t_ours, "ratio": t_bare / t_ours}

    batch = BatchSimulator(af, args.batch, ground=0.0, nthread=args.threads)
    nb = int(round(args.batch_seconds / batch.dt))
    t_bare_b = bare_rollout(batch, commands, nb, args.threads)
    t_ours_b = best_of(REPEAT, lambda: batch.run(commands, args.batch_seconds, init, wind=wind, record_every=None))
    world = args.batch * nb
    batched = {"vehicles": args.batch, "steps": nb, "bare_rollout_world_steps_s": world / t_bare_b,
               "mjrotor_world_steps_s": world / t_ours_b, "ratio": t_bare_b / t_ours_b}

    # the Python form of the force model (what a machine without a C compiler runs), and the analytic model
    short = min(args.seconds, 0.5)
    with native.python_callbacks():
        py_sim = Simulator(af, ground=0.0, per_data=True)  # a batch refuses Python callbacks
        m_short = int(round(short / sim.dt))
        t_py = best_of(1, lambda: py_sim.run(commands, short, init, wind=wind))
    model = AnalyticModel(af, sim.dt, ground=0.0)
    steps = min(n, 2000)
    cmds = np.broadcast_to(commands.per_step(steps, sim.dt), (steps, af.n_rotors))
    t_an = best_of(REPEAT, lambda: model.simulate(init, cmds, None, wind.stage_samples(0.0, sim.dt, steps)[None]))
    result = {
        "airframe": af.name, "integrator": af.simulation.integrator, "timestep": af.simulation.timestep,
        "force_model": sim.backend.kind, "single": single, "batch": batched,
        "python_callbacks_steps_s": m_short / t_py, "analytic_steps_s": steps / t_an,
        "load_average": os.getloadavg(), "targets": {"single": 0.5, "batch": 0.5},
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{af.name} with every term on (motor on w, gyroscopic + reaction torque, rotor aerodynamics, body drag, "
          f"ground effect, Dryden wind), {af.simulation.integrator} at {sim.dt * 1e3:g} ms, best of {REPEAT}; "
          f"force model: {sim.backend.kind}; {load_average()}")
    print(f"  one vehicle, {args.seconds:g} s: mjrotor {single['mjrotor_steps_s']:9.0f} steps/s, bare mj_step loop "
          f"{single['bare_mj_step_steps_s']:9.0f} steps/s: {verdict(single['ratio'], TARGET)}")
    print(f"  batch of {args.batch}, {args.batch_seconds:g} s, {args.threads} threads: mjrotor "
          f"{batched['mjrotor_world_steps_s'] / 1e3:7.0f}k world-steps/s, bare mujoco.rollout "
          f"{batched['bare_rollout_world_steps_s'] / 1e3:7.0f}k: {verdict(batched['ratio'], TARGET)}")
    print(f"  the force model as Python callbacks (no C compiler): {result['python_callbacks_steps_s']:.0f} steps/s "
          f"({result['python_callbacks_steps_s'] / single['mjrotor_steps_s']:.3f}x the C callbacks)")
    print(f"  analytic model (Python floats, one vehicle, every term): {result['analytic_steps_s']:.0f} steps/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
