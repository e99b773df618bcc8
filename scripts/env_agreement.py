"""The learning environments' physics against the MuJoCo engine in free flight, every shipped airframe.

    python scripts/env_agreement.py                 # RK4 at 2 ms (the environments' default: 500 Hz)
    python scripts/env_agreement.py --integrator euler --dt 0.001

MuJoCo (mjrotor's engine, the force model at every stage) flies 2 s of closed-loop flight from a
tilted, moving, spinning start (the cascade at 100 Hz holding (0, 0, 1) m); the environments'
engine (:mod:`mjrotor.physics.newton_euler`, quaternion representation, a block of one) replays
MuJoCo's commands step by step from the same start. Printed: the largest position and attitude
differences over the flight, and for comparison the analytic model's Euler-angle form (the
cross-check oracle, classical RK4) on the same commands.
"""

from __future__ import annotations

import argparse

import numpy as np

import mjrotor
from mjrotor.control import CascadeController, Hold
from mjrotor.physics import newton_euler as ne
from mjrotor.physics.analytic import AnalyticModel, parameter_row
from mjrotor.physics.crosscheck import compare
from mjrotor.physics.engine import Simulator
from mjrotor.types.state import VehicleState
from mjrotor.util.rotations import rotation_angle_between

SHIPPED = ["x4", "h6", "o8", "y6", "x8", "quad_plus", "hex_plus", "octa_plus", "hex_tilted"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--integrator", choices=["rk4", "euler"], default="rk4")
    ap.add_argument("--dt", type=float, default=0.002)
    ap.add_argument("--duration", type=float, default=2.0)
    args = ap.parse_args()
    print(f"{'airframe':<11} {'env pos m':>10} {'env att rad':>12} {'oracle pos m':>13}  max tilt, speed")
    for name in SHIPPED:
        af = mjrotor.load_airframe(name)
        hover = mjrotor.hover_allocation(af).omega2
        init = VehicleState.at_rest(af.n_rotors, position=(0.4, -0.3, 0.7), euler=(0.3, -0.25, 0.5),
                                    velocity=(0.8, 0.3, -0.4), omega_body=(1.5, -1.0, 0.8), rotor_omega2=hover)
        traj = Simulator(af, timestep=args.dt, integrator=args.integrator).run(
            CascadeController(af, Hold((0.0, 0.0, 1.0)), period=0.01), args.duration, init)
        model = AnalyticModel(af, args.dt, integrator=args.integrator)
        cmd = model.clamp(traj.omega2_cmd)
        y = np.concatenate([traj.position[0], traj.quaternion[0], traj.velocity[0], traj.omega_body[0],
                            traj.omega[0]])[None].copy()  # fmt: skip
        prm = parameter_row(af)[None]
        pos = att = 0.0
        for i in range(traj.n_samples - 1):
            ne.advance_rows(y, np.ascontiguousarray(cmd[i][None]), np.zeros((1, 3)), prm, args.dt, 1,
                            args.integrator == "rk4")
            pos = max(pos, float(np.linalg.norm(y[0, :3] - traj.position[i + 1])))
            att = max(att, float(rotation_angle_between(y[0, 3:7], traj.quaternion[i + 1])))
        states = model.simulate(init, cmd[:-1])
        oracle = compare(traj, model.trajectory(states, cmd[None], None, traj.time).vehicle(0))
        R = mjrotor.util.rotations.quat_to_matrix(traj.quaternion)
        tilt = np.degrees(np.arccos(np.clip(R[:, 2, 2], -1, 1))).max()
        speed = np.linalg.norm(traj.velocity, axis=1).max()
        print(f"{name:<11} {pos:>10.2e} {att:>12.2e} {oracle.max_position_error_m:>13.2e}  {tilt:.0f} deg, "
              f"{speed:.1f} m/s")


if __name__ == "__main__":
    main()
