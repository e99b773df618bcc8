"""Estimation errors of a flight: the estimate at each control tick against the truth at that time."""

from __future__ import annotations

import numpy as np

from ..types.trajectory import Trajectory
from ..util.rotations import rotation_angle_between


def truth_at(traj: Trajectory, times: np.ndarray) -> np.ndarray:
    """Indices of the trajectory's samples at ``times`` (the nearest sample)."""
    i = np.clip(np.searchsorted(traj.time, times - 1e-9), 0, traj.n_samples - 1)
    return i


def estimation_errors(traj: Trajectory, since: float = 0.0) -> dict[str, float]:
    """RMS errors of ``traj.streams``' estimate from ``since`` on: attitude (deg, the rotation angle
    between the estimated and the true attitude), position (3-D and horizontal, m), velocity (m/s)."""
    s = traj.streams
    t = s["estimate.time"]
    keep = t >= since
    i = truth_at(traj, t[keep])
    dp = s["estimate.position"][keep] - traj.position[i]
    dv = s["estimate.velocity"][keep] - traj.velocity[i]
    ang = np.degrees(rotation_angle_between(s["estimate.quaternion"][keep], traj.quaternion[i]))
    rms = lambda x: float(np.sqrt(np.mean(x)))  # noqa: E731
    return {
        "est_attitude_rmse_deg": rms(ang**2),
        "est_position_rmse_m": rms(np.sum(dp**2, axis=1)),
        "est_horizontal_rmse_m": rms(np.sum(dp[:, :2] ** 2, axis=1)),
        "est_velocity_rmse_m_s": rms(np.sum(dv**2, axis=1)),
        "est_max_position_error_m": float(np.linalg.norm(dp, axis=1).max()),
    }
