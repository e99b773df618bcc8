"""Design a frame in YAML and compare it with h6: hover, power, autonomy, margins, and the same mission.

    python examples/design_a_frame.py            # examples/my_hex.yaml against h6
    python examples/design_a_frame.py --quick    # (or MJROTOR_QUICK=1) shorter flights
"""

import os
import sys
from pathlib import Path

import mjrotor
from mjrotor.model.paper import has_aerodynamics
from mjrotor.performance.design import analyze, hover_margins
from mjrotor.scenarios.closed_loop import gust_response, tracking_note

QUICK = "--quick" in sys.argv or bool(os.environ.get("MJROTOR_QUICK"))
HERE = Path(__file__).resolve().parent

# Your airframe is a YAML file; a mistake is reported as one line naming the file, line and field.
mine = mjrotor.load_airframe(HERE / "my_hex.yaml")
h6 = mjrotor.load_airframe("h6")

# A variant without a file: change the spec (a dict) and parse it again - validated the same way.
spec = dict(mine.spec, name="my_hex_short_arms", arm_length=0.14)
variant = mjrotor.parse_airframe(spec, source="<my_hex with 0.14 m arms>")
frames = [h6, mine, variant]


def table(rows, columns):
    for label, value in rows:
        print(f"{label:38s}" + "".join(f"{value(*c):>20s}" for c in columns))


# The paper's analyses for each: hover point, electrical power, autonomy, thrust-to-weight, and the
# attitude and yaw authority left at hover (what the allocator reaches before a rotor saturates).
table([("airframe", lambda a, m, af: af.name),
       ("mass [kg]", lambda a, m, af: f"{af.mass:.2f}"),
       ("hover throttle [% of omega_max]", lambda a, m, af: f"{100 * max(a.hover.throttle):.0f}"),
       ("hover electrical power [W]", lambda a, m, af: f"{a.electrical_power:.0f}"),
       ("hover autonomy [min]", lambda a, m, af: f"{a.autonomy.time / 60:.1f}"),
       ("thrust-to-weight", lambda a, m, af: f"{a.thrust_to_weight:.2f}"),
       ("roll margin at hover [rad/s^2]", lambda a, m, af: f"{m.angular_acceleration[0]:.0f}"),
       ("yaw margin at hover [rad/s^2]", lambda a, m, af: f"{m.angular_acceleration[2]:.1f}")],
      [(analyze(af), hover_margins(af), af) for af in frames])

# The same closed-loop mission for each. The controller's gains come from each airframe's own mass,
# inertia and Gamma_B, so while no rotor saturates the tracking is alike by design: what tells the
# frames apart is what the flight asks of their rotors, and how far a gust pushes them.
duration = 4.0 if QUICK else 14.0
print(f"\nmission, {duration:g} s:")
flights = [(mjrotor.fly(af, "mission", duration=duration, with_crosscheck=False), gust_response(af)) for af in frames]
table([("airframe", lambda r, g: r.airframe.name),
       ("max tracking error [mm]", lambda r, g: f"{1000 * r.metrics['max_position_error_m']:.2f}"),
       ("peak rotor speed [% of omega_max]", lambda r, g: f"{100 * r.metrics['peak_rotor_speed_fraction']:.1f}"),
       ("time saturated [s]", lambda r, g: f"{r.metrics['time_saturated_s']:.3f}"),
       ("energy [J]", lambda r, g: f"{r.metrics['energy_j']:.0f}"),
       ("peak electrical power [W]", lambda r, g: f"{r.metrics['peak_electrical_power_w']:.0f}"),
       ("error under a 1 N gust [mm]", lambda r, g: f"{1000 * g['max_position_error_m']:.1f}")], flights)
first = flights[0][0]
print(tracking_note(first.metrics, first.airframe.model, has_aerodynamics(first.airframe)))
