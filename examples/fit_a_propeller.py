"""Fit a propeller's thrust coefficient from thrust-stand data, then fly an airframe with it.

    python examples/fit_a_propeller.py           # tests/data/thrust_stand_5in.csv
    python examples/fit_a_propeller.py FILE.csv  # your own: a rpm (or rad/s) column and a thrust column

The data: 5-inch propellers on 13 motors (StrawsonDesign/motor_propeller_testing, MIT licence;
tests/data/README.md). The command line does the same: ``mjrotor props fit FILE.csv``.
"""

import os
import sys
from pathlib import Path

import mjrotor
from mjrotor.performance.design import analyze
from mjrotor.propulsion.fitting import fit_series
from mjrotor.propulsion.standdata import read_stand_csv

QUICK = "--quick" in sys.argv or bool(os.environ.get("MJROTOR_QUICK"))  # nothing here is slow
ROOT = Path(__file__).resolve().parents[1]
args = [a for a in sys.argv[1:] if not a.startswith("--")]
csv = Path(args[0]) if args else ROOT / "tests" / "data" / "thrust_stand_5in.csv"

# One series per propeller (the file's `prop` column); T = b w^2 (eq. 13) fitted through the origin.
fits = [fit_series(series) for series in read_stand_csv(csv)]
for fit in fits:
    print(f"{fit.prop:16s} b = {fit.b:.4e} N s^2   R^2 {fit.r2:.4f}   ({fit.n_points} points)")

# Put the best-fitting propeller on x4: an explicit b overrides the database propeller's (d stays the
# database's: the stand measured no torque).
best = max(fits, key=lambda f: f.r2)
x4 = mjrotor.load_airframe("x4")
spec = dict(x4.spec, name=f"x4_{best.prop.split()[-1].lower()}")
spec["propulsion"] = dict(spec["propulsion"], b=best.b)
fitted = mjrotor.parse_airframe(spec, source=f"<x4 with b fitted to {best.prop}>")

# ...and see what it changes: hover speed, thrust-to-weight, and a short hover in MuJoCo.
for af in (x4, fitted):
    a = analyze(af)
    hover = mjrotor.fly(af, "hover", duration=0.5 if QUICK else 2.0)
    print(f"{af.name:16s} b {af.b[0]:.3e}: hover at {a.hover.omega[0]:.0f} rad/s, T/W {a.thrust_to_weight:.2f}, "
          f"hover drift {hover.metrics['max_drift_m']:.1e} m in {hover.trajectory.duration:g} s")
