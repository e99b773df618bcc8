"""The whole ``mjrotor run`` command, timed as a user meets it: a fresh process each time.

    python scripts/bench_run.py                  # h6, the default flight (the 14 s mission), best of 5
    python scripts/bench_run.py x4 --repeats 9 --fresh

Each repeat runs, one after the other in new processes: ``mjrotor run AIRFRAME`` (the cross-check
on, the recording written, the summary printed: everything a user waits for, the interpreter's
start included) and, as a measure of how busy the machine is, ``python -c "import mjrotor, mujoco,
numpy, rerun"``. The best of each is printed with the machine's load (other work on a shared
machine slows every figure; best-of-N is the least disturbed). ``--fresh`` also times the first run
after an install: numba's cache (``NUMBA_CACHE_DIR``) and mjrotor's (``MJROTOR_CACHE``) in new empty
folders, so that everything compiles.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import load_average  # noqa: E402

TARGET_WARM_S = 2.0
TARGET_FRESH_S = 30.0
IMPORTS = "import mjrotor, mujoco, numpy, rerun"


CPU: list[float] = []  # the CPU seconds (user + system) of each timed process, in order


def timed(cmd: list[str], env: dict[str, str] | None = None) -> float:
    """Wall seconds of ``cmd`` in a new process (its CPU seconds appended to CPU)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()[-500:]}")
    return wall


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("airframe", nargs="?", default="h6")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--fresh", action="store_true", help="also time a first run with empty compilation caches")
    args = p.parse_args(argv)
    exe = Path(sys.executable).with_name("mjrotor")
    command = [str(exe) if exe.exists() else sys.executable, *([] if exe.exists() else ["-m", "mjrotor"])]
    with tempfile.TemporaryDirectory() as out:
        run = [*command, "run", args.airframe, "--out", out]
        print(f"{' '.join(run[len(command) - 1:])}: before {load_average()}")
        if args.fresh:
            with tempfile.TemporaryDirectory() as cache:
                env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(cache) / "numba"),
                       "MJROTOR_CACHE": str(Path(cache) / "mjrotor")}
                fresh = timed(run, env)
            met = "met" if fresh <= TARGET_FRESH_S else "not met here"
            print(f"first run with empty caches (everything compiled): {fresh:.2f} s, CPU {CPU[-1]:.2f} s: "
                  f"target <= {TARGET_FRESH_S:g} s {met}")
        timed(run)  # warm: caches filled, files read once
        runs, imports, run_cpu = [], [], []
        for _ in range(args.repeats):  # interleaved: a busy spell of the machine hits both
            runs.append(timed(run))
            run_cpu.append(CPU[-1])
            imports.append(timed([sys.executable, "-c", IMPORTS]))
    best = min(runs)
    met = "met" if best <= TARGET_WARM_S else "not met here"
    print(f"whole command, warm: best {best:.2f} s of {args.repeats} (median {sorted(runs)[len(runs) // 2]:.2f} s; "
          f"CPU time best {min(run_cpu):.2f} s): target <= {TARGET_WARM_S:g} s {met}")
    print(f'python -c "{IMPORTS}": best {min(imports):.2f} s (how busy the machine is)')
    print(f"after: {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
