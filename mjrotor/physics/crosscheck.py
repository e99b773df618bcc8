"""Cross-check: the MuJoCo trajectory against the analytic model on the same commands.

The analytic model (:mod:`mjrotor.analytic`) is integrated from the trajectory's first state
with the commands and disturbance the simulator actually applied, step for step, and the two
are compared: position, attitude (the angle of the relative rotation), linear and angular
velocity, as max and RMS errors.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..model.airframe import Airframe
from ..util.errors import InputError
from ..util.rotations import rotation_angle_between
from .analytic import AnalyticModel
from .state import VehicleState
from .trajectory import Trajectory


@dataclass(frozen=True)
class CrossCheck:
    max_position_error_m: float
    rms_position_error_m: float
    max_attitude_error_rad: float
    rms_attitude_error_rad: float
    max_velocity_error_m_s: float
    rms_velocity_error_m_s: float
    max_rate_error_rad_s: float
    rms_rate_error_rad_s: float
    n_samples: int

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def compare(cls, a: Trajectory, b: Trajectory) -> CrossCheck:
        if a.n_samples != b.n_samples:
            raise InputError(f"trajectories differ in length ({a.n_samples} vs {b.n_samples})")
        pos = np.linalg.norm(a.position - b.position, axis=1)
        att = rotation_angle_between(a.quaternion, b.quaternion)
        vel = np.linalg.norm(a.velocity - b.velocity, axis=1)
        rate = np.linalg.norm(a.omega_body - b.omega_body, axis=1)

        def mx(x):
            return float(np.max(x))

        def rms(x):
            return float(np.sqrt(np.mean(x**2)))

        return cls(mx(pos), rms(pos), mx(att), rms(att), mx(vel), rms(vel), mx(rate), rms(rate), a.n_samples)


def initial_state(traj: Trajectory) -> VehicleState:
    return VehicleState(
        traj.position[0].copy(),
        traj.quaternion[0].copy(),
        traj.velocity[0].copy(),
        traj.omega_body[0].copy(),
        traj.omega[0] ** 2,
        float(traj.time[0]),
    )


def analytic_replay(
    airframe: Airframe, traj: Trajectory, *, gyroscopic: bool | None = None, drag: bool = True, progress=None
) -> Trajectory:
    """The analytic model flown on the commands and disturbance recorded in ``traj``
    (``progress(done, total)`` every 1000 steps)."""
    if traj.meta.get("record_every", 1) != 1:
        raise InputError("the cross-check needs a trajectory recorded at every physics step (record_every = 1)")
    dt = float(traj.meta.get("timestep", airframe.simulation.timestep))
    gyro = traj.meta.get("gyroscopic", True) if gyroscopic is None else gyroscopic
    model = AnalyticModel(airframe, dt, gyroscopic=gyro, drag=drag)
    cmd = traj.omega_cmd[:-1] ** 2
    dist = traj.disturbance[:-1]
    states = model.simulate(initial_state(traj), cmd, dist[None], progress=progress)[0]
    return model.trajectory(states, cmd, dist, t0=float(traj.time[0]))


def crosscheck(airframe: Airframe, traj: Trajectory, **kwargs) -> CrossCheck:
    """Max and RMS errors between a MuJoCo trajectory and the analytic model on its commands."""
    return CrossCheck.compare(traj, analytic_replay(airframe, traj, **kwargs))
