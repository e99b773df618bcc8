"""Time series of a flight: state, rotor speeds, body force and torque, power, cross-check error.

Every series is logged as float64 ``Scalars`` straight from the trajectory's own arrays (SI
units, angles in rad), so a reader gets back exactly what was flown. Names and colours are
static ``SeriesLines`` on the same entity.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from ..model.airframe import Airframe
from ..physics.trajectory import Trajectory
from ..util.rotations import rotation_angle_between
from . import entities as E
from .blocks import send_scalars

XYZ_COLORS = ([230, 60, 60], [60, 180, 75], [60, 110, 230])  # x red, y green, z blue
TARGET_COLORS = ([255, 170, 170], [170, 235, 180], [170, 195, 255])  # the same, paler


def _log_lines(rec: rr.RecordingStream, entity: str, names: list[str], colors: list | tuple | None = None) -> None:
    """Static series names (and colours) of a multi-column Scalars entity."""
    rec.log(entity, rr.SeriesLines(names=names, colors=list(colors) if colors is not None else None), static=True)


def rotor_colors(airframe: Airframe, shade: float) -> list[list[int]]:
    """One colour per rotor, spread around the hue circle, dimmed by ``shade`` (0..1]."""
    import colorsys

    n = airframe.n_rotors
    return [[int(255 * shade * c) for c in colorsys.hsv_to_rgb(i / max(n, 1), 0.75, 0.95)] for i in range(n)]


def crosscheck_errors(traj: Trajectory, analytic: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(T,) position error |xi - xi_analytic| (m) and attitude error angle (rad) against the
    analytic model's trajectory on the same commands."""
    if analytic.n_samples != traj.n_samples:
        raise ValueError(f"the analytic trajectory has {analytic.n_samples} samples, the flight {traj.n_samples}")
    pos = np.linalg.norm(traj.position - analytic.position, axis=1)
    att = rotation_angle_between(traj.quaternion, analytic.quaternion)
    return pos, att


def shaft_power(airframe: Airframe, traj: Trajectory) -> np.ndarray:
    """(T,) total shaft power sum_i d_i w_i^3 (W): Q = d w^2 (eq. 14) times w."""
    return np.sum(airframe.d[None, :] * np.abs(traj.omega) ** 3, axis=1)


def send_state(rec: rr.RecordingStream, traj: Trajectory) -> None:
    t = traj.time
    for entity, values, names in (
        (E.POSITION, traj.position, ["x [m]", "y [m]", "z [m]"]),
        (E.EULER, traj.euler, ["phi [rad]", "theta [rad]", "psi [rad]"]),
        (E.VELOCITY, traj.velocity, ["vx [m/s]", "vy [m/s]", "vz [m/s]"]),
        (E.VELOCITY_BODY, traj.velocity_body, ["u [m/s]", "v [m/s]", "w [m/s]"]),
        (E.RATES, traj.omega_body, ["p [rad/s]", "q [rad/s]", "r [rad/s]"]),
        (E.FORCE, traj.force_body, ["Fx [N]", "Fy [N]", "Fz [N]"]),
        (E.TORQUE, traj.torque_body, ["Tphi [N m]", "Ttheta [N m]", "Tpsi [N m]"]),
    ):
        _log_lines(rec, entity, names, XYZ_COLORS)
        send_scalars(rec, entity, t, values)
    if np.any(traj.disturbance):
        names = ["dFx [N]", "dFy [N]", "dFz [N]", "dTx [N m]", "dTy [N m]", "dTz [N m]"]
        _log_lines(rec, E.DISTURBANCE, names)
        send_scalars(rec, E.DISTURBANCE, t, traj.disturbance)


def send_rotors(rec: rr.RecordingStream, airframe: Airframe, traj: Trajectory) -> None:
    n = airframe.n_rotors
    _log_lines(rec, E.ROTOR_CMD, [f"w{i + 1} cmd [rad/s]" for i in range(n)], rotor_colors(airframe, 0.6))
    _log_lines(rec, E.ROTOR_ACTUAL, [f"w{i + 1} [rad/s]" for i in range(n)], rotor_colors(airframe, 1.0))
    send_scalars(rec, E.ROTOR_CMD, traj.time, traj.omega_cmd)
    send_scalars(rec, E.ROTOR_ACTUAL, traj.time, traj.omega)


def send_power(rec: rr.RecordingStream, airframe: Airframe, traj: Trajectory, electrical: np.ndarray | None) -> None:
    _log_lines(rec, E.SHAFT_POWER, ["shaft power [W]"], [[200, 160, 40]])
    send_scalars(rec, E.SHAFT_POWER, traj.time, shaft_power(airframe, traj))
    if electrical is not None:
        _log_lines(rec, E.ELECTRICAL_POWER, ["electrical power [W]"], [[230, 90, 30]])
        send_scalars(rec, E.ELECTRICAL_POWER, traj.time, electrical)


def send_crosscheck(rec: rr.RecordingStream, traj: Trajectory, analytic: Trajectory) -> None:
    pos, att = crosscheck_errors(traj, analytic)
    _log_lines(rec, E.POSITION_ERROR, ["position error [m]"], [[200, 60, 200]])
    _log_lines(rec, E.ATTITUDE_ERROR, ["attitude error [rad]"], [[60, 200, 200]])
    send_scalars(rec, E.POSITION_ERROR, traj.time, pos)
    send_scalars(rec, E.ATTITUDE_ERROR, traj.time, att)


def send_series(
    rec: rr.RecordingStream,
    airframe: Airframe,
    traj: Trajectory,
    *,
    analytic: Trajectory | None = None,
    electrical_power: np.ndarray | None = None,
    target_position: np.ndarray | None = None,
) -> None:
    """All time series; the cross-check error only with the analytic trajectory, the target
    position only when a controller flew to one."""
    send_state(rec, traj)
    if target_position is not None:
        _log_lines(rec, E.POSITION_TARGET, ["x target [m]", "y target [m]", "z target [m]"], TARGET_COLORS)
        send_scalars(rec, E.POSITION_TARGET, traj.time, target_position)
    send_rotors(rec, airframe, traj)
    send_power(rec, airframe, traj, electrical_power)
    if analytic is not None:
        send_crosscheck(rec, traj, analytic)
