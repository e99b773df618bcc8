"""A hover with contacts on and a ground present against the same hover with contacts off (issue 13):
target >= 0.8x.

The airframe hovers 2 m above the ground for ``--seconds`` of flight on its rotors' hover
command (open loop, the MuJoCo engine only: the part contacts change), best of ``--repeat``:

* ``contacts on``: a world with the ground at z = 0 and contacts on, as a flight on the ground
  flies it (``Simulator(af, ground=0.0)``), with the contact-event observer that ``fly`` adds
  (touch-down, lift-off, crash);
* ``contacts off``: the same ground (drawn, and its ground effect) with contacts off
  (``Simulator(af, ground=0.0, contacts=False)``): the literal "same hover with contacts off";
* ``free flight``: no ground at all, the paper's world (``Simulator(af)``).

It prints the three times, the ratios of speed (contacts on against each of the other two) and
the verdict against the target, with the machine's load.

    python scripts/bench_contacts.py [--airframe h6] [--seconds 10] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchutil import best_of, load_average, verdict  # noqa: E402

import mjrotor  # noqa: E402
from mjrotor.model.cas import hover_allocation  # noqa: E402
from mjrotor.physics.contacts import ContactEvents  # noqa: E402
from mjrotor.physics.engine import Simulator  # noqa: E402
from mjrotor.types.commands import HeldCommands  # noqa: E402
from mjrotor.types.state import VehicleState  # noqa: E402

TARGET = 0.8
HEIGHT_M = 2.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--airframe", default="h6")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    af = mjrotor.load_airframe(args.airframe)
    w2 = hover_allocation(af).omega2
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, HEIGHT_M), rotor_omega2=w2)
    commands = HeldCommands.constant(w2, args.seconds)

    def fly(sim: Simulator, events: bool) -> None:
        observers = [ContactEvents(sim, init)] if events else []
        traj = sim.run(commands, args.seconds, init, record_every=1, observers=observers)
        assert abs(traj.position[-1, 2] - HEIGHT_M) < 0.5, "the hover did not hold"
        if events:
            assert observers[0].events == [], "the hover touched something"

    worlds = {
        "contacts on": (Simulator(af, ground=0.0), True),
        "contacts off": (Simulator(af, ground=0.0, contacts=False), False),
        "free flight": (Simulator(af), False),
    }
    steps = round(args.seconds / worlds["free flight"][0].dt)
    times = {}
    for name, (sim, events) in worlds.items():
        fly(sim, events)  # warm up (compiled callbacks, first allocations)
        times[name] = best_of(args.repeat, lambda sim=sim, events=events: fly(sim, events))
        print(f"{name:>12}: {times[name]:.3f} s for {steps:,} steps ({steps / times[name]:,.0f} steps/s)")
    on = times["contacts on"]
    print(f"contacts on vs free flight: {times['free flight'] / on:.2f}x the speed")
    print(f"{af.name}, {args.seconds:g} s hover {HEIGHT_M:g} m above the ground, contacts on vs contacts off: "
          + verdict(times["contacts off"] / on, TARGET))
    print(load_average())
    return 0


if __name__ == "__main__":
    sys.exit(main())
