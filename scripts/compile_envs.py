"""Cold numba compile time of the learning environments' kernels: the first step (compiles) and
the second (compiled) of each path, on an empty numba cache.

    python scripts/compile_envs.py                 # a fresh cache directory, removed afterwards
    python scripts/compile_envs.py --cache DIR     # that cache (run twice: the second run loads it)

Paths, in order (x4 hover): B = 1 and B = 2 worlds (serial and parallel fused step; rotors, then
ctbr and Euler, which add nothing: one compilation serves every mode and integrator), then the
``cta`` mode (the attitude loop in numpy: the controller's batch inner loops and the batch
integrator). A clean clone (CI) pays this once per test run; numba then caches the machine code.
On a fresh cache it then prints, for the physics' block functions, how many double-precision
arithmetic instructions of their machine code are packed (SIMD across the block's worlds: ``pd``
on ymm/zmm registers) and how many scalar (``sd``: the lane loops' remainders, the shear's power,
the fall-back sine): the check that LLVM vectorised the lane loops.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
import tempfile
import time

PATHS = [(1, "rotors", "rk4"), (2, "rotors", "rk4"), (2, "ctbr", "rk4"), (1, "ctbr", "euler"), (2, "cta", "rk4"),
         (1, "cta", "rk4")]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", help="numba cache directory (default: a fresh temporary one)")
    args = ap.parse_args()
    if "numba" in sys.modules:
        raise SystemExit("compile_envs: numba was imported before the cache directory was set")
    cache = args.cache or tempfile.mkdtemp(prefix="mjrotor-numba-")
    os.environ["NUMBA_CACHE_DIR"] = cache  # read when numba is imported, below
    import numpy as np

    from mjrotor.envs.fleet import Fleet

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from benchutil import load_average

    cpu0, wall0, total = time.process_time(), time.perf_counter(), 0.0
    print(f"numba cache {cache}{' (fresh)' if not args.cache else ''}")
    for B, action, integrator in PATHS:
        f = Fleet(B, "x4", action=action, integrator=integrator, autoreset=True)
        f.seed(0)
        f.reset_worlds(np.arange(B))
        a = f.check_action(np.zeros((B, f.action_size)))
        t, c = time.perf_counter(), time.process_time()
        f.step(a)
        f.observe()
        first, first_cpu = time.perf_counter() - t, time.process_time() - c
        t = time.perf_counter()
        f.step(a)
        second = time.perf_counter() - t
        total += first
        print(f"B={B} {action:>6} {integrator:>5}: first step {first:7.2f} s ({first_cpu:6.2f} s CPU), second "
              f"{second * 1e3:7.3f} ms")
    print(f"first steps {total:.1f} s wall; everything (resets too) {time.perf_counter() - wall0:.1f} s wall, "
          f"{time.process_time() - cpu0:.1f} s CPU; {load_average()}")
    from mjrotor.physics import newton_euler as ne

    for fn in (ne.wrench, ne.derivative_quaternion, ne.rk4_quaternion, ne.semi_implicit_euler_quaternion):
        for asm in fn.inspect_asm().values():  # empty when the machine code came from the cache
            ops = re.findall(r"^\s+v(?:add|sub|mul|div|sqrt|max|min)(pd|sd)\s+(%[xyz]mm)?", asm, re.M)
            packed = [r for kind, r in ops if kind == "pd"]
            widest = "zmm (8 lanes)" if "%zmm" in packed else "ymm (4 lanes)" if "%ymm" in packed else "xmm"
            print(f"{fn.__name__}: {len(packed)} packed double ops (widest {widest}), "
                  f"{sum(kind == 'sd' for kind, _ in ops)} scalar")
    if not args.cache:
        shutil.rmtree(cache, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
