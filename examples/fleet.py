"""A fleet: 256 quadrotors in one batch, each from its own perturbed start, one controller call a tick.

    python examples/fleet.py             # 256 x 5 s
    python examples/fleet.py --quick     # (or MJROTOR_QUICK=1) 256 x 0.5 s

Every vehicle is a row of (B, ...) arrays: MuJoCo steps them together (mujoco.batch, every core)
and the controller takes the whole batch in one call, each vehicle saturating on its own.
"""

import os
import sys
import time

import numpy as np

import mjrotor
from mjrotor.control import CascadeController, Hold
from mjrotor.scenarios import hover_start
from mjrotor.types.state import VehicleState
from mjrotor.util.progress import progress_bar

QUICK = "--quick" in sys.argv or bool(os.environ.get("MJROTOR_QUICK"))
B, duration = 256, (0.5 if QUICK else 5.0)
af = mjrotor.load_airframe("x4")

# 256 starts around the setpoint: up to 0.3 m off and tilted, rotors at hover speed.
rng = np.random.default_rng(0)
hover = hover_start(af, 1.0).batched(B)  # one VehicleState with a vehicle axis: (B, ...) arrays
tilt = rng.uniform(-0.15, 0.15, size=(B, 2))  # rad, roll and pitch (small-angle quaternions)
quat = np.column_stack([np.ones(B), 0.5 * tilt, np.zeros(B)])
initial = VehicleState(
    position=hover.position + rng.uniform(-0.3, 0.3, size=(B, 3)),
    quaternion=quat / np.linalg.norm(quat, axis=1, keepdims=True),
    velocity=hover.velocity,
    omega_body=hover.omega_body,
    rotor_omega2=hover.rotor_omega2,
)

fleet = mjrotor.BatchSimulator(af, B)  # or a list of airframes with the same rotor count
ctrl = CascadeController(af, Hold((0.0, 0.0, 1.0)))  # one controller, batched: (B, ...) in, (B, N) out
start = time.perf_counter()
with progress_bar(f"{B} vehicles", unit="step") as report:  # a tqdm bar on stderr: progress(done, total)
    traj = fleet.run(ctrl, duration, initial, record_every=None, progress=report)
wall = time.perf_counter() - start

steps = B * round(duration / fleet.dt)
# record_every=None keeps the first and the last state of each vehicle: position is (B, 2, 3)
first, error = (np.linalg.norm(traj.position[:, k] - np.array([0.0, 0.0, 1.0]), axis=1) for k in (0, -1))
print(f"{B} x {duration:g} s ({steps} vehicle-steps) in {wall:.2f} s: {steps / wall / 1e3:.0f}k vehicle-steps/s")
print(f"distance from the setpoint: median {1000 * np.median(first):.0f} mm at the start, "
      f"{1000 * np.median(error):.1f} mm at the end (worst {1000 * error.max():.1f} mm)")
one = traj.vehicle(int(np.argmax(error)))  # any vehicle as a plain Trajectory
print(f"the worst one ended at {np.round(one.position[-1], 3).tolist()} m")
