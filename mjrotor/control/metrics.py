"""Closed-loop metrics: tracking error, step response (overshoot, rise and settling time), tilt."""

from __future__ import annotations

import numpy as np

from ..types.trajectory import Trajectory
from .reference import Reference

SETTLING_BAND = 0.02  # of the step size

# why a metric can be NaN (null in JSON): by metric name, without an axis suffix (_x, _y, _z)
NULL_REASONS = {
    "rise_time_s": "the response never rose from 10 % to 90 % of the step before the end of the flight",
    "settling_time_s": "the response never settled within +-2 % of the step before the end of the flight",
    # take-off and landing (scenarios takeoff_land, mission_land)
    "liftoff_time_s": "the vehicle did not lift off before the end of the flight",
    "touchdown_time_s": "the vehicle did not touch down after its lift-off before the end of the flight",
    "touchdown_vertical_speed_m_s": "the vehicle did not touch down after its lift-off before the end of the flight",
    "landing_position_error_m": "the vehicle did not land before the end of the flight",
    "landed_detected_s": "the land detection had not fired by the end of the flight (a longer --duration lands it)",
}


def null_reason(key: str, value: float) -> str:
    """Why metric ``key`` is ``value`` (NaN or inf), in words."""
    base = key.rsplit(".", 1)[-1]
    for suffix in ("_x", "_y", "_z"):
        if base.endswith(suffix):
            base = base[: -len(suffix)]
    return NULL_REASONS.get(base, f"the value is {value!r}, not a finite number")


def tilt_deg(traj: Trajectory) -> np.ndarray:
    """Angle between the body z axis and the vertical, degrees, per sample."""
    return tilt_of(traj.quaternion)


def tilt_of(q: np.ndarray) -> np.ndarray:
    """Angle between the body z axis and the vertical, degrees, of quaternions (..., 4) w x y z."""
    r22 = 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2)
    return np.degrees(np.arccos(np.clip(r22, -1.0, 1.0)))


def tracking(traj: Trajectory, ref: Reference, since: float | None = None) -> dict:
    """Position error against the reference: max, RMS and final (from ``since`` on)."""
    keep = np.ones(traj.n_samples, bool) if since is None else traj.time >= since - 1e-12
    pos_ref, _ = ref.sample(traj.time[keep])
    err = np.linalg.norm(traj.position[keep] - pos_ref, axis=1)
    return {
        "max_position_error_m": float(err.max()),
        "rmse_position_m": float(np.sqrt(np.mean(err**2))),
        "final_position_error_m": float(err[-1]),
    }


def step_response(time: np.ndarray, value: np.ndarray, t_step: float, start: float, target: float) -> dict:
    """Overshoot (% of the step), rise time 10-90 %, settling time into +-2 % of the step, from t_step."""
    after = time >= t_step - 1e-12
    t, y = time[after] - t_step, value[after]
    size = target - start
    if size == 0:
        raise ValueError("a step of size 0 has no step response")
    x = (y - start) / size  # normalised: 0 -> 1
    overshoot = max(float(x.max()) - 1.0, 0.0) * 100.0
    i10 = np.flatnonzero(x >= 0.1)
    i90 = np.flatnonzero(x >= 0.9)
    rise = float(t[i90[0]] - t[i10[0]]) if i10.size and i90.size else float("nan")
    outside = np.flatnonzero(np.abs(x - 1.0) > SETTLING_BAND)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(x) - 1:
        settling = float("nan")  # never settled within the run
    else:
        settling = float(t[outside[-1] + 1])
    return {"overshoot_pct": overshoot, "rise_time_s": rise, "settling_time_s": settling}
