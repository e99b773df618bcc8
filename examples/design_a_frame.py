"""Design a frame in YAML and compare it with h6: hover, power, autonomy, agility and a flight.

    python examples/design_a_frame.py            # examples/my_hex.yaml against h6
    python examples/design_a_frame.py --quick    # (or MJROTOR_QUICK=1) shorter flights
"""

import os
import sys
from pathlib import Path

import mjrotor
from mjrotor.performance.design import analyze

QUICK = "--quick" in sys.argv or bool(os.environ.get("MJROTOR_QUICK"))
HERE = Path(__file__).resolve().parent

# Your airframe is a YAML file; a mistake is reported as one line naming the file, line and field.
mine = mjrotor.load_airframe(HERE / "my_hex.yaml")
h6 = mjrotor.load_airframe("h6")

# A variant without a file: change the spec (a dict) and parse it again - validated the same way.
spec = dict(mine.spec, name="my_hex_short_arms", arm_length=0.14)
variant = mjrotor.parse_airframe(spec, source="<my_hex with 0.14 m arms>")

# The paper's analyses for each: hover point, electrical power, autonomy, thrust-to-weight, agility.
rows = [("airframe", lambda a, af: af.name),
        ("mass [kg]", lambda a, af: f"{af.mass:.2f}"),
        ("hover throttle [% of omega_max]", lambda a, af: f"{100 * max(a.hover.throttle):.0f}"),
        ("hover electrical power [W]", lambda a, af: f"{a.electrical_power:.0f}"),
        ("hover autonomy [min]", lambda a, af: f"{a.autonomy.time / 60:.1f}"),
        ("thrust-to-weight", lambda a, af: f"{a.thrust_to_weight:.2f}"),
        ("payload at T/W >= 2 [kg]", lambda a, af: f"{a.payload:.2f}"),
        ("max roll acceleration [rad/s^2]", lambda a, af: f"{a.max_angular_acceleration[0]:.0f}")]
frames = [h6, mine, variant]
analyses = [analyze(af) for af in frames]
for label, value in rows:
    print(f"{label:34s}" + "".join(f"{value(a, af):>20s}" for a, af in zip(analyses, frames, strict=True)))

# The same closed-loop flight for each: a 1 m step in x, y and z; the controller's gains are
# derived from each airframe's mass, inertia and authority, so nothing is tuned by hand.
duration = 1.5 if QUICK else 3.0
print(f"\nstep_xyz, {duration:g} s:")
for af in frames:
    m = mjrotor.fly(af, "step_xyz", duration=duration, with_crosscheck=False).metrics
    print(f"  {af.name:20s} overshoot {m['overshoot_pct']:4.1f} %, rise time {m['rise_time_s']:.2f} s, "
          f"largest tilt {m['max_tilt_deg']:.0f} deg")
