"""A closed-loop mission on a hexarotor that loses a rotor half way, recorded with its events.

    python examples/rotor_failure.py             # h6: waypoints, rotor 6 fails at 3 s
    python examples/rotor_failure.py --quick     # (or MJROTOR_QUICK=1) a shorter flight

Built from the parts the scenarios use: a reference, the cascaded controller, the failure wrapper
and the simulator. ``mjrotor run h6 --scenario motor_failure`` is the ready-made version.
"""

import os
import sys

import numpy as np

import mjrotor
from mjrotor.control import CascadeController, Waypoint, Waypoints
from mjrotor.control.failure import RotorFailure
from mjrotor.control.metrics import tracking
from mjrotor.recording import write_recording
from mjrotor.recording.events import failure_events, reference_events
from mjrotor.scenarios import hover_start
from mjrotor.util.progress import progress_bar

QUICK = "--quick" in sys.argv or bool(os.environ.get("MJROTOR_QUICK"))
af = mjrotor.load_airframe("h6")

# Where to fly: minimum-jerk segments between waypoints (x, y, z in m, world frame Z up).
start = (0.0, 0.0, 1.0)
ref = Waypoints(start, [Waypoint((1.0, 0.0, 1.5), duration=2.0), Waypoint((1.0, 1.0, 1.5), duration=2.0),
                        Waypoint((0.0, 0.0, 1.0), duration=2.5, hold=1.0)])
# One controller for every airframe: gains from its mass, inertia and control authority, 500 Hz.
ctrl = CascadeController(af, ref)
# Rotor 6 (index 5) fails at fail_time: its motor is switched off in the plant and the rotor
# free-wheels down; 50 ms later the controller is told and reallocates over the five rotors left.
fail_time, duration = (1.0, 2.0) if QUICK else (3.0, ref.duration)
policy = RotorFailure(ctrl, rotor=5, time=fail_time, detect_delay=0.05)

with progress_bar("flying", unit="step") as report:  # a tqdm bar on stderr: progress(done, total) in steps
    traj = mjrotor.Simulator(af).run(policy, duration, hover_start(af, 1.0), progress=report)

m = tracking(traj, ref)
after = tracking(traj, ref, since=fail_time)
yaw = np.degrees(np.unwrap(traj.euler[:, 2]))
print(f"{af.name}: largest tracking error {1000 * m['max_position_error_m']:.0f} mm "
      f"({1000 * after['max_position_error_m']:.0f} mm after the failure), RMS {1000 * m['rmse_position_m']:.0f} mm")
print(f"after the failure the heading drifts {abs(yaw[-1] - yaw[0]):.0f} deg (a hexarotor with a rotor out yields yaw)")

# Record it: the events pane lists the phases, the failure, its detection and the saturation.
target, _ = ref.sample(traj.time)
events = reference_events(ref, traj) + failure_events(policy, traj)
out = write_recording("runs/examples/h6_rotor_failure.rrd", af, traj, target_position=target, events=events,
                      controller_text=ctrl.gains.describe(), run_info={"example": "rotor_failure", "quick": QUICK})
print(f"recorded {out}; open it with: rerun {out}")
