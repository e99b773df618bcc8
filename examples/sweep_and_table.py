"""A sweep: layouts x propellers x arm lengths, every run headless and cross-checked, then its table.

    python examples/sweep_and_table.py           # 3 layouts x 2 propellers x 2 arm lengths, 1 s climbs
    python examples/sweep_and_table.py --quick   # (or MJROTOR_QUICK=1) 2 x 2 x 1, shorter climbs

The same file runs from the command line: ``mjrotor sweep SPEC.yaml`` (all cores, resumable;
``--executor ray`` for a cluster). The paper's whole analysis is ``scripts/sweeps/paper.yaml``.
"""

import os
import sys
import tempfile
from pathlib import Path

from mjrotor.sweep import run_sweep
from mjrotor.sweep.report import summary_text
from mjrotor.sweep.tables import rows_of

QUICK = "--quick" in sys.argv or bool(os.environ.get("MJROTOR_QUICK"))

SPEC = f"""
name: example
airframes: [x4, h6{", o8" if not QUICK else ""}]   # shipped names, or paths relative to this file
propellers: ["5030_2", "5040_2"]                   # sets propulsion.propeller on each airframe
fields:                                            # any airframe field, by its path
  arm_length: {[0.14] if QUICK else [0.12, 0.16]}
scenarios:
  - {{name: climb_max, duration: {0.3 if QUICK else 1.0}}}   # every rotor at omega_max (the paper's Fig. 7)
"""


def main() -> None:
    # the sweep's workers are separate processes that import this file again as they start:
    # the call that starts the sweep belongs under ``if __name__ == "__main__":``
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "example.yaml"
        spec.write_text(SPEC)
        out = Path("runs/examples/sweep_quick" if QUICK else "runs/examples/sweep")  # rerun: resumes
        report = run_sweep(spec, out, jobs=2 if QUICK else None, progress=not QUICK, plot=False)

    # The summary pivots hover autonomy, thrust-to-weight and climb height by airframe x propeller...
    print(summary_text(report))

    # ...and every run is a row of results.parquet / results.csv, inputs and outputs side by side.
    print("\nairframe  propeller  arm [m]  climb after the run [m]  cross-check [m]")
    for row in sorted(rows_of(report.table), key=lambda r: (r["airframe"], r["propeller"], r["field.arm_length"])):
        if row.get("status") != "ok":  # a failed run has no metrics: its row says why
            print(f"{row['airframe']:9s} {row['propeller']:10s} {row['field.arm_length']:7.2f}  "
                  f"failed: {row.get('error', '')}")
            continue
        print(f"{row['airframe']:9s} {row['propeller']:10s} {row['field.arm_length']:7.2f}  "
              f"{row['metric.climb_height_m']:23.3f}  {row['crosscheck.max_position_error_m']:.1e}")


if __name__ == "__main__":
    main()
