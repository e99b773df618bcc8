"""Many vehicles in one world: 16 vehicles flown together vs 16 separate single-vehicle runs (issue 13).

Flies ``--scenario`` (closed loop, default hover_hold) for ``--duration`` s three ways, best of
``--repeat`` each, in this one process, and prints the wall times and the ratios
(separate runs' time / one world's time; >= 1 means the world is faster):

* **world**: ``--vehicles`` h6 on a grid in one MuJoCo world (:func:`fly_in_world`, the empty
  world with contacts on; every vehicle collides with every other), each with its own controller;
* **separate, free flight**: the same number of :func:`mjrotor.scenarios.flight.fly` runs one
  after the other (the one-vehicle engine, no contacts) - the baseline of the issue's target;
* **separate, each alone in a world**: ``fly_in_world`` with one vehicle, as many times.

The cross-check is off everywhere (it is the same work per vehicle either way). The target is a
world at least 0.5x as fast as the separate runs.

    python scripts/bench_world.py [--vehicles 16] [--duration 2.0] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchutil import best_of, load_average, verdict  # noqa: E402

from mjrotor.model.airframe import load_airframe  # noqa: E402
from mjrotor.scenarios.flight import fly  # noqa: E402
from mjrotor.scenarios.in_world import fly_in_world, formation  # noqa: E402
from mjrotor.world.scene import Pose  # noqa: E402

TARGET = 0.5


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=16)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--scenario", default="hover_hold")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    af = load_airframe("h6")
    n, dur, sc = args.vehicles, args.duration, args.scenario
    spawns = formation(n, Pose(), af)

    def world() -> None:
        r = fly_in_world(None, [af] * n, spawns, sc, duration=dur, with_crosscheck=False)
        assert r.world is not None and not r.world.events, "the formation must not collide"

    def separate_free() -> None:
        for _ in range(n):
            fly(af, sc, duration=dur, with_crosscheck=False)

    def separate_worlds() -> None:
        for _ in range(n):
            fly_in_world(None, [af], [Pose()], sc, duration=dur, with_crosscheck=False)

    world()  # warm-up: imports, the compiled force model, first compiles
    t_world = best_of(args.repeat, world)
    t_free = best_of(args.repeat, separate_free)
    t_alone = best_of(args.repeat, separate_worlds)
    steps = int(round(dur / af.simulation.timestep))
    print(f"{n} x h6, {sc}, {dur:g} s ({steps} steps of {af.simulation.timestep:g} s), best of {args.repeat}:")
    print(f"  one world, {n} vehicles:            {t_world:.3f} s")
    print(f"  {n} separate runs, free flight:     {t_free:.3f} s")
    print(f"  {n} separate runs, each in a world: {t_alone:.3f} s")
    print(f"world vs separate free-flight runs: {verdict(t_free / t_world, TARGET)}")
    print(f"world vs separate one-vehicle worlds: ratio {t_alone / t_world:.2f}x")
    print(load_average())
    return 0


if __name__ == "__main__":
    sys.exit(main())
