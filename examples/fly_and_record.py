"""Fly an airframe and record the flight: the first thing to try.

    python examples/fly_and_record.py            # h6, the 14 s closed-loop mission
    python examples/fly_and_record.py x4 --quick # another airframe; --quick (or MJROTOR_QUICK=1): 3 s

Then open the recording: ``rerun runs/examples/h6_mission.rrd`` (``--web-viewer`` without a display).
"""

import os
import sys

import mjrotor
from mjrotor.physics.crosscheck import CrossCheck, analytic_replay
from mjrotor.recording import record_flight

QUICK = "--quick" in sys.argv or bool(os.environ.get("MJROTOR_QUICK"))
args = [a for a in sys.argv[1:] if not a.startswith("--")]
name = args[0] if args else "h6"

# A shipped airframe by name (airframes/*.yaml), or the path of your own YAML file.
af = mjrotor.load_airframe(name)
print(f"{af.name}: {af.n_rotors} rotors, {af.mass} kg; {mjrotor.summarize(af).describe().splitlines()[0]}")

# The closed-loop mission: take off to 1.5 m, fly a figure-eight, come down to 0.3 m.
# fly() builds the scenario (reference, controller with gains derived from the airframe) and runs MuJoCo.
result = mjrotor.fly(af, "mission", duration=3.0 if QUICK else None, with_crosscheck=False)
traj = result.trajectory  # numpy arrays: time, position, quaternion, euler, velocity, omega (rotor speeds) ...
print(f"flew {traj.duration:.1f} s in {result.sim_wall_time_s:.2f} s of wall time")
print("tracking:", {k: round(v, 4) for k, v in result.metrics.items()})

# The paper's Newton-Euler model, integrated on the same rotor commands, as an independent check.
analytic = analytic_replay(af, traj)
check = CrossCheck.compare(traj, analytic)
print(f"cross-check: MuJoCo and the analytic model differ by at most {check.max_position_error_m:.1e} m")

# The recording: the 3D flight, every time series, the events, the airframe and its Gamma_B.
out = record_flight(f"runs/examples/{af.name}_mission.rrd", result, analytic=analytic)
print(f"recorded {out}; open it with: rerun {out}")
