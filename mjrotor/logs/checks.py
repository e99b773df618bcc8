"""Checks on a flight log's frames and contents that no single row can show.

* gravity's sign: where the vehicle is at rest or hovering (body rates small, the specific force
  about g in size and steady), a z-up log's IMU reads about +g along body z and, turned into the
  world by the quaternion, about +g along world z. A log whose IMU reads -g there is in FRD, and
  one whose world z reads -g is in NED: both are refused with the reason, as is a log whose
  velocity disagrees in sign with the change of its position;
* what a step needs: the columns a replay or an identification cannot go without.
"""

from __future__ import annotations

import numpy as np

from ..types.telemetry import FlightLog
from ..util.constants import GRAVITY
from ..util.errors import InputError
from ..util.rotations import quat_to_matrix

STILL_RATE = 0.5  # rad/s: body rates below this, with ...
STILL_ACCEL = 0.25  # ... |specific force| within this fraction of g: at rest or hovering
MIN_STILL = 10  # samples of that before gravity's sign is judged
COLUMNS = {  # FlightLog series -> the CSV columns that hold it (for messages)
    "position": "x, y, z", "quaternion": "qw, qx, qy, qz", "velocity": "vx, vy, vz", "omega_body": "wx, wy, wz",
    "accel": "ax, ay, az", "thrust": "thrust", "rotor_speed": "omega_0 .. omega_{N-1}",
    "rotor_command": "u_0 .. u_{N-1}", "voltage": "voltage",
}  # fmt: skip


def _still(log: FlightLog) -> np.ndarray:
    assert log.accel is not None
    size = np.linalg.norm(log.accel, axis=1)
    still = np.abs(size - GRAVITY) < STILL_ACCEL * GRAVITY
    if log.omega_body is not None:
        still &= np.linalg.norm(log.omega_body, axis=1) < STILL_RATE
    return still


def check_frames(log: FlightLog) -> None:
    """InputError, one line with the reason, when the data say the log is not in mjrotor's
    frames (world z up, body FLU)."""
    src = log.source
    if log.accel is not None:
        still = _still(log)
        if np.count_nonzero(still) >= MIN_STILL:
            fz = float(np.median(log.accel[still, 2]))
            if fz < -0.5 * GRAVITY:
                raise InputError(
                    f"{src}: columns ax, ay, az: at rest or hovering ({np.count_nonzero(still)} rows) the IMU reads "
                    f"az = {fz:.3g} m/s^2; expected about +{GRAVITY:.2f} in body FLU (z up): this looks like an FRD "
                    "(z down) log; turn body vectors into FLU as (x, -y, -z)"
                )
            if log.quaternion is not None:
                world = np.einsum("tij,tj->ti", quat_to_matrix(log.quaternion[still]), log.accel[still])
                wz = float(np.median(world[:, 2]))
                if wz < -0.5 * GRAVITY:
                    raise InputError(
                        f"{src}: columns qw, qx, qy, qz: at rest or hovering the quaternion turns the IMU's specific "
                        f"force to world z = {wz:.3g} m/s^2; expected about +{GRAVITY:.2f} in a z-up world: this looks "
                        "like an NED (z down) attitude; turn it into z up as (w, x, -y, -z) with the positions and "
                        "velocities as (x, -y, -z)"
                    )
    if log.position is not None and log.velocity is not None and log.n_samples >= 3:
        dp = np.gradient(log.position, log.time, axis=0)
        for i, axis in enumerate("xyz"):
            v, d = log.velocity[:, i], dp[:, i]
            if np.sqrt(np.mean(d * d)) < 0.05:  # too little motion along this axis to tell
                continue
            corr = float(np.mean(v * d) / (np.sqrt(np.mean(v * v) * np.mean(d * d)) + 1e-300))
            if corr < -0.5:
                raise InputError(
                    f"{src}: column v{axis}: the velocity has the opposite sign of the change of {axis} (correlation "
                    f"{corr:.2f}); expected both in one world frame (z up): mixed frames"
                )


def require(log: FlightLog, needs: dict[str, str], step: str) -> None:
    """InputError naming the missing columns when ``log`` lacks a series ``needs`` names
    (series -> why it is needed)."""
    missing = [name for name in needs if getattr(log, name) is None]
    if missing:
        what = "; ".join(f"{COLUMNS[m]} ({needs[m]})" for m in missing)
        have = ", ".join(COLUMNS[p] for p in log.present()) or "only t"
        raise InputError(f"{log.source}: {step} needs columns {what}; the log has {have}")


def require_actuation(log: FlightLog, step: str) -> None:
    if log.actuation is None:
        have = ", ".join(COLUMNS[p] for p in log.present()) or "only t"
        raise InputError(
            f"{log.source}: {step} needs the actuation: columns thrust (N), or omega_0 .. omega_{{N-1}} (rad/s), or "
            f"u_0 .. u_{{N-1}} (0..1); the log has {have}"
        )
