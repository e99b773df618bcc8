"""Closed-loop single-run speed: mjrotor's controller + allocator flying in the Simulator, against a
bare ``mj_step`` loop on the same model, measured one after the other in this process.

Closed loop: :class:`mjrotor.control.CascadeController` at 500 Hz (every 2 physics steps) on the
airframe's 1 kHz RK4 physics with motor lag and gyroscopic torque, hovering under a 1 N gust
(``hover_hold``), the trajectory recorded. Bare: a Python loop of ``mujoco.mj_step`` on the same
MjModel with fixed hover commands. Also prints the cost of one controller call (one vehicle) and
of one batched call at B = 1024.

    python scripts/bench_control.py [--airframe h6 ...] [--seconds 10] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

import mjrotor
from mjrotor.physics.engine import Simulator
from mjrotor.scenarios import hover_start
from mjrotor.scenarios.flight import fly
from mjrotor.types.state import VehicleState

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import best_of, load_average, verdict  # noqa: E402

TARGET = 0.3




def bench(af: mjrotor.Airframe, seconds: float, repeat: int) -> dict:
    sim = Simulator(af)
    n = int(round(seconds / sim.dt))
    init = hover_start(af)
    hover = mjrotor.hover_allocation(af).omega2

    m = sim.model
    d = mujoco.MjData(m)

    def bare():  # the same model, stepped by a bare mj_step loop (mjrotor's callbacks still on)
        mujoco.mj_resetData(m, d)
        d.qpos[:3] = init.position
        d.qpos[3:7] = init.quaternion
        d.act[:] = np.sqrt(hover)
        d.ctrl[:] = hover
        for _ in range(n):
            mujoco.mj_step(m, d)

    def closed():
        setup = mjrotor.scenarios.get_scenario("hover_hold").build(af, mjrotor.scenarios.get_scenario("hover_hold")
                                                                     .params(), seconds)
        sim.run(setup.commands, seconds, setup.initial, setup.disturbance)

    t_bare, t_closed = [], []
    for _ in range(repeat):  # interleaved, so a busy spell hits both
        t_bare.append(best_of(1, bare))
        t_closed.append(best_of(1, closed))
    tb, tc = min(t_bare), min(t_closed)
    ctrl = fly(af, "hover_hold", duration=0.01, with_crosscheck=False).setup.info["controller"]
    ref = ctrl.reference.evaluate(0.0)
    calls = 20000
    t_call = best_of(repeat, lambda: [ctrl.command(init, ref) for _ in range(calls)]) / calls
    B = 1024
    batch = VehicleState(*(np.repeat(getattr(init, f)[None], B, axis=0) for f in
                           ("position", "quaternion", "velocity", "omega_body", "rotor_omega2")))
    batch.position[:, 0] += np.linspace(-0.5, 0.5, B)  # different errors, some saturating
    t_batch = best_of(repeat, lambda: [ctrl.command(batch, ref) for _ in range(20)]) / 20
    return {
        "airframe": af.name,
        "rotors": af.n_rotors,
        "physics": f"{sim.integrator} {1e3 * sim.dt:g} ms",
        "control_hz": 1.0 / ctrl.period,
        "steps": n,
        "bare_mj_step_steps_s": n / tb,
        "closed_loop_steps_s": n / tc,
        "ratio": tb / tc,
        "controller_call_us": 1e6 * t_call,
        "batch_call_us_per_vehicle_b1024": 1e6 * t_batch / B,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--airframe", nargs="+", default=["x4", "h6", "x8"])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rows = [bench(mjrotor.load_airframe(name), args.seconds, args.repeat) for name in args.airframe]
    if args.json:
        print(json.dumps({"target_ratio": TARGET, "results": rows}, indent=2))
        return 0
    print(f"closed loop (500 Hz control, 1 kHz RK4, hover_hold) vs bare mj_step loop, same model; target >= {TARGET}x")
    for r in rows:
        print(
            f"  {r['airframe']:<10} N={r['rotors']}  bare {r['bare_mj_step_steps_s']:>9,.0f} steps/s   closed loop "
            f"{r['closed_loop_steps_s']:>9,.0f} steps/s   {verdict(r['ratio'], TARGET)}   controller call "
            f"{r['controller_call_us']:.1f} us, batched {r['batch_call_us_per_vehicle_b1024']:.2f} us/vehicle (B=1024)"
        )
    print(load_average())
    return 0


if __name__ == "__main__":
    sys.exit(main())
