"""A sweep: layouts x propellers x arm lengths, every run headless and cross-checked, then its table.

    python examples/sweep_and_table.py           # 3 layouts x 2 propellers x 2 arm lengths: a climb, a figure-eight
    python examples/sweep_and_table.py --quick   # (or MJROTOR_QUICK=1) 2 x 1 x 2, shorter flights

The arm length moves the rotors out: the same thrust buys more roll and pitch torque (the margins
at hover grow), while the climb, the power and - the controller's gains being derived from each
airframe - the unsaturated tracking stay as they were.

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
propellers: {["5030_2"] if QUICK else ["5030_2", "5040_2"]}   # sets propulsion.propeller on each airframe
fields:                                            # any airframe field, by its path
  arm_length: {[0.12, 0.16]}
scenarios:
  - {{name: climb_max, duration: {0.3 if QUICK else 1.0}}}   # every rotor at omega_max (the paper's Fig. 7)
  - {{name: figure8, duration: {1.0 if QUICK else 8.0}}}      # closed loop: what the flight asks of the rotors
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

    # ...and every run is a row of results.parquet / results.csv, inputs and outputs side by side:
    # the design analyses (analysis.*) and each flight's metrics (metric.*), here one line per design
    rows = rows_of(report.table)
    designs = sorted({(r["airframe"], r["propeller"], r["field.arm_length"]) for r in rows})
    print("\nairframe  propeller  arm [m]  roll margin [N m]  climb [m]  figure-8: error [mm]  peak w/w_max  "
          "energy [J]")
    for design in designs:
        runs = {r["scenario"]: r for r in rows if (r["airframe"], r["propeller"], r["field.arm_length"]) == design}
        failed = [r for r in runs.values() if r.get("status") != "ok"]
        if failed:  # a failed run has no metrics: its row says why
            print(f"{design[0]:9s} {design[1]:10s} {design[2]:7.2f}  failed: {failed[0].get('error', '')}")
            continue
        climb, fig = runs["climb_max"], runs["figure8"]
        print(f"{design[0]:9s} {design[1]:10s} {design[2]:7.2f}  {climb['analysis.hover_roll_margin_nm']:17.3f}  "
              f"{climb['metric.climb_height_m']:9.3f}  {1000 * fig['metric.max_position_error_m']:20.2f}  "
              f"{fig['metric.peak_rotor_speed_fraction']:12.3f}  {fig['metric.energy_j']:10.0f}")


if __name__ == "__main__":
    main()
