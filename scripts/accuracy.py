"""Accuracy of the MuJoCo engine, and its agreement with the analytic model, measured.

1. Order of RK4 with the state-dependent terms on (gyroscopic torque, the motor's reaction torque):
   h6, uneven rotor commands (+-5 %), initial rates (3, -2, 1) rad/s, 1 s; the error of the final
   pose against a 0.05 ms reference, at 2, 1 and 0.5 ms, and the ratio per halving (16 for 4th order).
2. Agreement of MuJoCo and the analytic model with every term on (rotor aerodynamics, the motor on
   w with spin-up/down constants, gyroscopic and reaction torque, body drag, ground effect, gusty
   turbulent wind), 2 s of a fast closed-loop figure-eight, on every shipped airframe, at 1 ms and
   0.25 ms. The two integrate different attitude representations (quaternion, Euler angles), so
   they agree to their truncation errors: consistency, which falls 16x per halving of the step.

    python scripts/accuracy.py [--airframes h6 x4 ...]
"""

from __future__ import annotations

import argparse
import copy
import math
import sys

import numpy as np

import mjrotor
from mjrotor.control.position_cascade import CascadeController
from mjrotor.control.reference import FigureEight
from mjrotor.physics.crosscheck import StreamingCrossCheck
from mjrotor.physics.engine import Simulator
from mjrotor.physics.wind import Dryden, Gust, Ramp, Step, Wind
from mjrotor.scenarios.registry import hover_start
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.rotations import rotation_angle_between


def order_of_rk4() -> None:
    af = mjrotor.load_airframe("h6")
    w = math.sqrt(af.weight / af.b.sum())
    init = VehicleState.at_rest(af.n_rotors, omega_body=(3.0, -2.0, 1.0), rotor_omega2=np.full(af.n_rotors, w**2))
    cmd = (w * (1.0 + 0.05 * np.sin(np.arange(af.n_rotors) * 1.7))) ** 2

    def final(dt):
        tr = Simulator(af, timestep=dt).run(HeldCommands.constant(cmd, 1.0), 1.0, init, record_every=None)
        return tr.position[-1], tr.quaternion[-1]

    ref_p, ref_q = final(0.00005)
    print("1. RK4 with the gyroscopic and reaction torques at every stage (h6, 1 s, against 0.05 ms):")
    prev = None
    for dt in (0.002, 0.001, 0.0005):
        p, q = final(dt)
        e = float(np.linalg.norm(p - ref_p))
        a = float(rotation_angle_between(q, ref_q))
        ratio = f", {prev / e:.1f}x less than at {2 * dt * 1e3:g} ms" if prev else ""
        print(f"   dt {dt * 1e3:g} ms: position error {e:.2e} m, attitude error {a:.2e} rad{ratio}")
        prev = e


def everything_on(name: str) -> mjrotor.Airframe:
    spec = copy.deepcopy(mjrotor.load_airframe(name).spec)
    spec["propulsion"].update(k_d=2e-5, k_z=1.5e-5, k_h=2e-3, k_flap=1e-6, motor_time_constant_up=0.025,
                              motor_time_constant_down=0.04, omega_min=150.0)
    spec["propulsion"].setdefault("rotor_inertia", 5e-6)
    spec["drag"] = {"linear": [0.05, 0.05, 0.08], "angular": [1e-4, 1e-4, 2e-4], "c_Dx": 0.02, "c_Dy": 0.02,
                    "c_Dz": 0.04}
    return mjrotor.parse_airframe(spec, source=f"<{name}, every term on>")


def agreement(names: list[str]) -> None:
    wind = Wind(mean=[2.0, -1.0, 0.2], steps=[Step(0.5, np.array([0.0, 1.5, 0.0]))],
                ramps=[Ramp(0.2, 1.0, np.array([1.0, 0.0, 0.0]))], gusts=[Gust(1.0, 0.6, np.array([0.0, 0.0, 1.5]))],
                turbulence=Dryden("light", altitude=5.0, seed=3))
    print("2. MuJoCo against the analytic model, every term on, 2 s fast figure-eight near the ground in gusty "
          "turbulent wind (max position / attitude difference):")
    for name in names:
        af = everything_on(name)
        row = []
        for dt in (0.001, 0.00025):
            sim = Simulator(af, ground=0.0, timestep=dt)
            init = hover_start(af, 0.4)
            check = StreamingCrossCheck(sim, init)
            ref = FigureEight((0.0, 0.0, 0.4), size=1.5, period=2.5, laps=1.0, ramp=0.5)
            sim.run(CascadeController(af, ref), 2.0, init, wind=wind, observers=[check])
            r = check.result()
            row.append(f"{dt * 1e3:g} ms: {r.max_position_error_m:.1e} m / {r.max_attitude_error_rad:.1e} rad")
        print(f"   {name:11s} " + ";  ".join(row))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--airframes", nargs="+", default=sorted(mjrotor.shipped_airframes()))
    args = ap.parse_args()
    order_of_rk4()
    agreement(args.airframes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
