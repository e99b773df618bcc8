"""Loading and MJCF generation of an airframe with many rotors: 10,000 rotors in under 5 s (issue 17).

Loads (``parse_airframe_text``: the YAML, the schema, the geometry checks) and writes the MJCF of
airframes with 1,000 and 10,000 rotors in a ring, best of ``--repeat``, and prints the times, their
ratio (linear work: ~10x) and the verdict against the 5 s target, with the machine's load.

    python scripts/bench_rotors.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchutil import best_of, load_average  # noqa: E402

from mjrotor.model.airframe import parse_airframe_text  # noqa: E402
from mjrotor.model.mjcf import to_mjcf  # noqa: E402

TARGET_S = 5.0


def many_rotors(n: int) -> str:
    """An airframe of ``n`` rotors on a ring, arms of seven lengths, spins alternating."""
    rows = "".join(
        f"  - {{angle_deg: {360.0 * i / n!r}, arm: {1.0 + (i % 7) * 0.1}, spin: {'cw' if i % 2 else 'ccw'}}}\n"
        for i in range(n)
    )
    return ("name: big\nmass: 50.0\ninertia: [20.0, 20.0, 40.0]\npropulsion: {b: 1.0e-6, d: 1.0e-8, omega_max: 2000}\n"
            f"rotors:\n{rows}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    os.environ["MJROTOR_MAX_ROTORS"] = "10000"
    times = {}
    for n in (1_000, 10_000):
        text = many_rotors(n)
        times[n] = best_of(args.repeat, lambda text=text: to_mjcf(parse_airframe_text(text, source="big.yaml")))
        print(f"{n:>6} rotors: load + MJCF {times[n]:.3f} s")
    ratio = times[10_000] / times[1_000]
    met = "met" if times[10_000] < TARGET_S else "not met"
    print(f"10x the rotors: {ratio:.1f}x the time (linear: ~10x); 10,000 rotors in {times[10_000]:.2f} s, "
          f"target < {TARGET_S:g} s: {met} ({load_average()})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
