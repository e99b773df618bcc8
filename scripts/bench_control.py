"""Closed-loop flight speed: a hover_hold flown by mjrotor's engine against one ``mujoco.rollout`` call
of the same compiled model, timed interleaved in this process (A, B, A, B, ...), best of ``--repeat``.

Closed loop: the ``hover_hold`` scenario as :func:`mjrotor.fly` flies it -- the cascade controller at
500 Hz with the battery in the loop, the airframe's 1 kHz RK4 physics with the full force model
(motor lag, gyroscopic and reaction torques; rotor aerodynamics and drag where the airframe has
coefficients), the gust as a disturbance, every step recorded, no cross-check -- through the
engine's run (``flight``) and as the whole ``fly()`` call (``fly``: the scenario built, the metrics
computed). Baseline: one ``mujoco.rollout.rollout`` call of the engine's own compiled model (the
force model's callbacks installed) with constant hover commands over the same number of steps,
recording the state after each step. Also: the cross-check's share of a flight (the same flight
with it on), and the cost of one controller call.

    python scripts/bench_control.py [--airframe x4 h6 x8] [--seconds 5] [--repeat 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

import mjrotor
from mjrotor.control.battery import BatteryInLoop
from mjrotor.physics.engine import Simulator
from mjrotor.scenarios import get_scenario
from mjrotor.scenarios.flight import fly

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import load_average, verdict  # noqa: E402

TARGET = 0.8  # the closed-loop flight against one rollout call of the same model
CROSSCHECK_TARGET = 1.25  # a flight with the cross-check against the same without


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def bench(af: mjrotor.Airframe, seconds: float, repeat: int) -> dict:
    sim = Simulator(af)
    m = sim.model
    n = int(round(seconds / sim.dt))
    sc = get_scenario("hover_hold")
    setup = sc.build(af, sc.params(), seconds)
    hover = mjrotor.hover_allocation(af).omega2
    d = mujoco.MjData(m)
    d.qpos[:3], d.qpos[3:7] = setup.initial.position, setup.initial.quaternion
    d.act[:] = np.sqrt(hover)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start = np.empty(mujoco.mj_stateSize(m, full))
    mujoco.mj_getState(m, d, start, full)
    ctrl = np.broadcast_to(hover, (1, n, af.n_rotors)).copy()
    state = np.empty((1, n, start.size))

    def bare():
        rollout.rollout(m, d, start[None], ctrl, state=state)

    def flight():  # the engine's run of what fly() flies: the controller with the battery in the loop
        s = sc.build(af, sc.params(), seconds)
        policy = BatteryInLoop(s.commands, af)
        t0 = time.perf_counter()
        sim.run(policy, seconds, s.initial, s.disturbance)
        return time.perf_counter() - t0

    def whole(crosscheck: bool):
        return lambda: fly(af, "hover_hold", duration=seconds, with_crosscheck=crosscheck, simulator=sim)

    bare(), flight(), whole(True)()  # warm: the thread pool, first calls
    t_bare, t_flight, t_fly, t_cc = [], [], [], []
    for _ in range(repeat):  # interleaved: a busy spell of the machine hits every variant
        t_bare.append(timed(bare))
        t_flight.append(flight())
        t_fly.append(timed(whole(False)))
        t_cc.append(timed(whole(True)))
    tb, tf, tw, tc = min(t_bare), min(t_flight), min(t_fly), min(t_cc)
    ctl = setup.commands
    ref = ctl.reference.evaluate(0.0)
    calls = 20000
    t0 = time.perf_counter()
    for _ in range(calls):
        ctl.command(setup.initial, ref)
    t_call = (time.perf_counter() - t0) / calls
    return {
        "airframe": af.name,
        "rotors": af.n_rotors,
        "physics": f"{sim.integrator} {1e3 * sim.dt:g} ms",
        "control_hz": 1.0 / ctl.period,
        "steps": n,
        "rollout_steps_s": n / tb,
        "flight_steps_s": n / tf,
        "fly_steps_s": n / tw,
        "ratio_flight": tb / tf,
        "ratio_fly": tb / tw,
        "crosscheck_factor": tc / tw,
        "controller_call_us": 1e6 * t_call,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--airframe", nargs="+", default=["x4", "h6", "x8"])
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    before = load_average()
    rows = [bench(mjrotor.load_airframe(name), args.seconds, args.repeat) for name in args.airframe]
    after = load_average()
    if args.json:
        print(json.dumps({"target_ratio": TARGET, "results": rows, "load_before": before, "load_after": after},
                         indent=2))
        return 0
    print(f"hover_hold {args.seconds:g} s (500 Hz control, battery in the loop, 1 kHz RK4, full force model) against "
          f"one mujoco.rollout call of the same model; best of {args.repeat}, interleaved; {before}")
    for r in rows:
        print(f"  {r['airframe']:<4} N={r['rotors']}  rollout {r['rollout_steps_s']:>8,.0f} steps/s   engine run "
              f"{r['flight_steps_s']:>8,.0f} steps/s ({verdict(r['ratio_flight'], TARGET)})   whole fly() "
              f"{r['fly_steps_s']:>8,.0f} steps/s ({r['ratio_fly']:.2f}x)   cross-check on: "
              f"{verdict(r['crosscheck_factor'], CROSSCHECK_TARGET, at_most=True)}   controller call "
              f"{r['controller_call_us']:.1f} us")
    print(f"after: {after}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
