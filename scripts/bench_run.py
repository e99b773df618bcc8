"""What recording costs: one 10 s run of ``python -m mjrotor.run`` with and without the .rrd.

    python scripts/bench_run.py                   # h6, the default scenario, 10 s
    python scripts/bench_run.py x4 --repeats 5 --scenario hover

Everything runs in this one process: a warm-up run first (imports, first-call costs), then the
two variants alternated ``--repeats`` times; the median wall time of each is reported with their
ratio (the target is a ratio <= 1.20), and the time of the recording step itself (the run's own
``timings_s["recording"]``, less noisy than a difference of two wall times on a busy machine). The
same comparison without the cross-check shows the recording's cost against the bare simulation.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from mjrotor.cli.job import RunOptions, execute
from mjrotor.scenarios import default_scenario_name

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchutil import load_average, verdict  # noqa: E402

TARGET_RATIO = 1.20


def timed(options: RunOptions) -> tuple[float, float]:
    """Wall time of one run (s) and the part of it spent writing the recording (s)."""
    t0 = time.perf_counter()
    rep = execute(options, log=lambda _msg: None)
    return time.perf_counter() - t0, rep["timings_s"].get("recording", 0.0)


def compare(base: RunOptions, repeats: int) -> tuple[float, float, float]:
    """Median wall times (s) without and with the recording, alternating the two, and the median
    time of the recording step itself."""
    plain, recorded, writing = [], [], []
    for _ in range(repeats):
        plain.append(timed(replace(base, record=False))[0])
        wall, write = timed(replace(base, record=True))
        recorded.append(wall)
        writing.append(write)
    return statistics.median(plain), statistics.median(recorded), statistics.median(writing)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("airframe", nargs="?", default="h6")
    p.add_argument("--scenario", default=None, help="default: the run command's default scenario")
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args(argv)
    scenario = args.scenario or default_scenario_name()
    with tempfile.TemporaryDirectory() as tmp:
        base = RunOptions(airframe=args.airframe, scenario=scenario, duration=args.duration, out=Path(tmp))
        timed(replace(base, duration=min(args.duration, 0.5)))  # warm-up: imports, first calls
        print(f"{args.airframe}, scenario {scenario}, {args.duration:g} s, median of {args.repeats} (one process)")
        ratio_default = None
        for label, crosscheck in (("run (with cross-check, the default)", True), ("run --no-crosscheck", False)):
            plain, recorded, writing = compare(replace(base, crosscheck=crosscheck), args.repeats)
            ratio = recorded / plain
            size = (Path(tmp) / f"{args.airframe}_{scenario}.rrd").stat().st_size
            print(
                f"{label}: without recording {plain:.3f} s, with recording {recorded:.3f} s, "
                f"ratio {ratio:.3f}; writing the file {writing:.3f} s = {100 * writing / plain:.0f} % "
                f"({size / 1e6:.1f} MB)"
            )
            ratio_default = ratio if crosscheck else ratio_default
    print(f"target: recording adds <= {100 * (TARGET_RATIO - 1):.0f} % to the default run; "
          f"{verdict(ratio_default, TARGET_RATIO, at_most=True)}")
    print(load_average())
    return 0


if __name__ == "__main__":
    sys.exit(main())
