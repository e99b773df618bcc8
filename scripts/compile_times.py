"""Cold compile time of mjrotor's entry points: each command run twice in a fresh process with an empty
numba cache (the first run compiles, the second loads the cache), and the difference.

    python scripts/compile_times.py [--only run|env]

Entry points: ``mjrotor run h6 --no-record`` (the force model, the controller, the analytic
cross-check) and ``gymnasium.make("mjrotor/Hover-v0")`` with a reset and a step (the learning
environment). What each prints on stderr on its first run is shown (the first-use line), and that
the second run prints none. Compiling is one thread's work: its CPU seconds are what a quiet
machine's wall time would be, and are what ``mjrotor.util.jit.FIRST_USE`` announces.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import load_average  # noqa: E402

ENV = ("import gymnasium, mjrotor.envs\n"
       "env = gymnasium.make('mjrotor/Hover-v0')\n"
       "env.reset(seed=0)\n"
       "env.step(env.action_space.sample())\n")
COMMANDS = {
    "run": [sys.executable, "-m", "mjrotor", "run", "h6", "--no-record"],
    "env": [sys.executable, "-c", ENV],
}


def timed(cmd: list[str], cache: str) -> tuple[float, float, str]:
    """Wall and CPU seconds (the child's user + system time: compiling is one thread's work, so
    this is what a quiet machine's wall time would be) of one run, and its first-use line."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run(cmd, env={**os.environ, "NUMBA_CACHE_DIR": cache}, capture_output=True, text=True,
                          check=False)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stderr}")
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    lines = [line for line in done.stderr.splitlines() if line.startswith("mjrotor: compiling")]
    return wall, cpu, " / ".join(lines) or "(nothing)"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(COMMANDS))
    args = ap.parse_args()
    print(load_average())
    for name, cmd in COMMANDS.items():
        if args.only and name != args.only:
            continue
        cache = tempfile.mkdtemp(prefix="mjrotor-numba-")
        try:
            cold, cold_cpu, said = timed(cmd, cache)
            warm, warm_cpu, again = timed(cmd, cache)
        finally:
            shutil.rmtree(cache, ignore_errors=True)
        print(f"{name}: cold {cold:.1f} s ({cold_cpu:.1f} s CPU), warm {warm:.1f} s ({warm_cpu:.1f} s CPU): "
              f"compiling {cold - warm:.1f} s ({cold_cpu - warm_cpu:.1f} s CPU); first run said: {said}; "
              f"second run said: {again}")
    print(load_average())
    return 0


if __name__ == "__main__":
    sys.exit(main())
