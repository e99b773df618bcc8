"""Stepping speed of the force model (every term on) against bare MuJoCo on the same model.

The physics callbacks are timed where the engine runs them, inside ``mujoco.batch``'s rollout
(the per-step commands and the wind in userdata as the engine sends them), against the same
rollout of the same compiled model with no callbacks installed (the bare baseline):

1. one vehicle, RK4 at 1 ms, one thread;
2. a batch of ``--batch`` vehicles (default 256) on ``--threads`` threads (default 2).

The two run in this process, interleaved (A, B, A, B, ...), best of ``--repeat`` each. Then, for
information, mjrotor's Simulator (the engine: divergence checks, the trajectory kept at every step)
against the bare rollout, and whether 1 and 2 threads give identical arrays through
``mujoco.batch`` and ``mujoco.rollout``.

    python scripts/bench_sim.py [--airframe h6] [--seconds 5] [--batch 256] [--threads 2] [--repeat 5] [--json]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
from mujoco import batch as mjbatch
from mujoco import rollout

import mjrotor
from mjrotor.physics import forcemodel as fm
from mjrotor.physics import forces
from mjrotor.physics.engine import STATE_SPEC, Simulator
from mjrotor.physics.wind import Dryden, Wind
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import load_average  # noqa: E402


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
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, 100.0), rotor_omega2=hover)  # high: open loop drifts
    wind = Wind(mean=[2.0, 1.0, 0.0], turbulence=Dryden("light", altitude=5.0, seed=1))
    return commands, init, wind


class Rollouts:
    """B copies of the engine's model stepped n steps by ``mujoco.batch`` (or ``mujoco.rollout``)
    with the engine's per-step inputs: the commands and the wind at the RK4 stage times."""

    def __init__(self, sim: Simulator, commands: HeldCommands, init: VehicleState, wind: Wind, n: int, B: int) -> None:
        self.model, self.n, self.B = sim.model, n, B
        sim.set_state(init)
        self.start = sim._state[0]  # the engine's start row (STATE_SPEC)
        ctrl = commands.per_step(n, sim.dt)
        ud = np.empty((n, fm.userdata_size(1)))
        ud[:, fm.USERDATA_T0] = np.arange(n) * sim.dt
        ud[:, 1:] = wind.stage_samples(0.0, sim.dt, n).reshape(n, 9)
        rows = np.concatenate([ctrl, ud], axis=1)
        self.control = np.ascontiguousarray(np.broadcast_to(rows, (B, *rows.shape)))
        self.spec = int(mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_USERDATA)
        self._batches: dict[int, mjbatch.Batch] = {}

    def batch(self, nthread: int) -> np.ndarray:
        b = self._batches.get(nthread)
        if b is None:
            b = self._batches[nthread] = mjbatch.Batch(self.model, self.B, nthread=nthread)
        b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        nq, nv = self.model.nq, self.model.nv
        b.bind("time")[:] = self.start[0]
        b.bind("qpos")[:] = self.start[1 : 1 + nq]
        b.bind("qvel")[:] = self.start[1 + nq : 1 + nq + nv]
        b.bind("act")[:] = self.start[1 + nq + nv :]
        return b.rollout(self.n, self.control, control_spec=self.spec, record=(STATE_SPEC,))[STATE_SPEC]

    def rollout(self, nthread: int) -> np.ndarray:
        m = self.model
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, self.start, STATE_SPEC)
        init = np.empty(mujoco.mj_stateSize(m, full))
        mujoco.mj_getState(m, d, init, full)
        datas = [mujoco.MjData(m) for _ in range(nthread)]
        state, _ = rollout.rollout([m] * self.B, datas, np.tile(init, (self.B, 1)), self.control,
                                   control_spec=self.spec, nstep=self.n, persistent_pool=False)
        return state


def set_callbacks(pointers: tuple | None) -> None:
    p = pointers or (None, None, None)
    mujoco.set_mjcb_passive(p[0])
    mujoco.set_mjcb_act_dyn(p[1])
    mujoco.set_mjcb_act_gain(p[2])


CPU: dict[str, float] = {}  # the best CPU seconds (every thread of the process) of each program timed last


def interleaved(repeat: int, programs: dict[str, tuple[tuple | None, Callable[[], object]]]) -> dict[str, float]:
    """Best wall time of each program, run in turn (A, B, C, A, B, C, ...), each with its callbacks;
    the best CPU time of each in CPU (less disturbed by other work on a loaded machine)."""
    best = dict.fromkeys(programs, float("inf"))
    CPU.clear()
    CPU.update(best)
    for _ in range(repeat):
        for name, (callbacks, fn) in programs.items():
            set_callbacks(callbacks)
            t, c = time.perf_counter(), time.process_time()
            fn()
            best[name] = min(best[name], time.perf_counter() - t)
            CPU[name] = min(CPU[name], time.process_time() - c)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--airframe", default="h6")
    ap.add_argument("--seconds", type=float, default=5.0, help="flight length, one vehicle (default 5 s)")
    ap.add_argument("--batch", type=int, default=256, help="vehicles of the batch (default 256)")
    ap.add_argument("--batch-seconds", type=float, default=0.5, help="flight length of the batch (default 0.5 s)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    af = everything_on(args.airframe)
    commands, init, wind = inputs(af, max(args.seconds, args.batch_seconds))
    sim = Simulator(af, ground=0.0, contacts=False)  # installs the compiled force model; no contacts: the bare
    # rollout (no thrust without the callbacks) falls, and contacts would make its steps dearer
    cfunc = tuple(f.ctypes for f in forces.compiled())
    n, nb = int(round(args.seconds / sim.dt)), int(round(args.batch_seconds / sim.dt))
    one = Rollouts(sim, commands, init, wind, n, 1)
    many = Rollouts(sim, commands, init, wind, nb, args.batch)

    load = os.getloadavg()
    single = interleaved(args.repeat, {"bare": (None, lambda: one.batch(1)), "cfunc": (cfunc, lambda: one.batch(1))})
    single_cpu = dict(CPU)
    batched = interleaved(args.repeat, {"bare": (None, lambda: many.batch(args.threads)),
                                        "cfunc": (cfunc, lambda: many.batch(args.threads))})
    batched_cpu = dict(CPU)
    set_callbacks(cfunc)
    engine = interleaved(args.repeat, {"bare": (None, lambda: one.batch(1)),
                                       "engine": (cfunc, lambda: sim.run(commands, args.seconds, init, wind=wind))})
    set_callbacks(cfunc)
    one_thread = many.batch(1)
    size = one_thread.shape[-1]  # mujoco.rollout's full physics state starts with STATE_SPEC's fields
    same = {
        "batch": np.array_equal(one_thread, many.batch(args.threads)),
        "rollout": np.array_equal(many.rollout(1), many.rollout(args.threads)),
        "batch_equals_rollout": np.array_equal(one_thread, many.rollout(1)[..., :size]),
    }
    load_after = os.getloadavg()
    result = {
        "airframe": af.name, "timestep": sim.dt, "integrator": sim.integrator,
        "single": {"steps": n, **{k: n / t for k, t in single.items()}},
        "batch": {"vehicles": args.batch, "steps": nb, "threads": args.threads,
                  **{k: args.batch * nb / t for k, t in batched.items()}},
        "engine_steps_s": n / engine["engine"], "bare_steps_s": n / engine["bare"],
        "identical": same, "load_average": [load, load_after],
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    s, b = result["single"], result["batch"]
    print(f"{af.name} with every term on (motor on w, gyroscopic + reaction torque, rotor aerodynamics, body drag, "
          f"ground effect, Dryden wind), {sim.integrator} at {sim.dt * 1e3:g} ms, interleaved, best of {args.repeat}; "
          f"{load_average()}")
    print(f"  one vehicle, {args.seconds:g} s (mujoco.batch, 1 thread): bare {s['bare']:8.0f} steps/s, "
          f"with the force model {s['cfunc']:8.0f} ({s['cfunc'] / s['bare']:.2f}x bare)")
    print(f"  batch of {args.batch}, {args.batch_seconds:g} s, {args.threads} threads: bare {b['bare'] / 1e3:7.0f}k "
          f"world-steps/s, with the force model {b['cfunc'] / 1e3:7.0f}k ({b['cfunc'] / b['bare']:.2f}x)")
    for label, cpu in (("one vehicle", single_cpu), ("batch", batched_cpu)):
        print(f"  CPU time, {label}: bare {cpu['bare']:.3f} s, with the force model {cpu['cfunc']:.3f} s "
              f"({cpu['bare'] / cpu['cfunc']:.2f}x)")
    print(f"  the engine (Simulator.run, every step kept): {result['engine_steps_s']:8.0f} steps/s, "
          f"{result['engine_steps_s'] / result['bare_steps_s']:.2f}x the bare rollout")
    print("  identical arrays: " + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in same.items())
          + f" (1 and {args.threads} threads)")
    print(f"  load average before {load[0]:.2f}, after {load_after[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
