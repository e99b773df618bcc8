"""A flown mjrotor flight as a flight log (``mjrotor run ... --log FILE.csv``): a simulated log that
goes through the same door as a real one.

Rows are the IMU's samples (at their stamps) when the airframe has an IMU (``sensors: imu``),
else every kept sample of the trajectory, with an IMU without noise added for the flight
(:func:`with_log_imu`) so that the specific force is MuJoCo's own accelerometer reading (every
force of the force model in it). The columns:

* ``ax..az``, ``wx..wz``: the IMU's samples (its noise, biases, scale errors when the airframe's
  sensors have ``noise: true``);
* ``x, y, z``, ``qw..qz``: the motion capture's last sample when the airframe has one, else the
  GPS's position, else the truth; ``vx..vz``: the GPS's velocity when it has one, else the truth;
* ``omega_i``: the rotor speeds (rad/s), ``u_i`` = omega_cmd / omega_max (the command of the
  step starting at the row; 0 for a motor switched off), ``thrust`` = sum b_i omega_i^2 (N);
* ``voltage``: the battery's, when the battery flew in the loop.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..model.airframe import Airframe
from ..model.schema.sensors import SensorsSection
from ..types.telemetry import FlightLog
from ..types.trajectory import Trajectory
from .csvwrite import write_csv_log
from .resample import hold, interpolate, interpolate_quaternions


def with_log_imu(airframe: Airframe, period: float) -> Airframe:
    """``airframe`` as it flies for a log: unchanged when it has an IMU; else with an IMU sampling
    every ``period`` s (the trajectory's kept samples), without noise when it has no sensors (a
    log of the exact specific force) and with its sensors' noise setting when it has some."""
    spec = airframe.sensors
    if spec is not None and spec.imu is not None:
        return airframe
    rate = 1.0 / period
    if spec is None:
        section = SensorsSection.model_validate({"noise": False, "imu": {"rate": rate}})
    else:
        data = spec.model_dump()
        data["imu"] = {"rate": rate}
        section = SensorsSection.model_validate(data)
    return replace(airframe, sensors=section)


def _held_stream(traj: Trajectory, kind: str, field: str, t: np.ndarray) -> np.ndarray | None:
    stamps = traj.streams.get(f"{kind}.time")
    values = traj.streams.get(f"{kind}.{field}")
    if stamps is None or values is None or len(stamps) == 0:
        return None
    return hold(np.asarray(stamps), np.asarray(values), t)


def flight_log(airframe: Airframe, traj: Trajectory, battery_log: Sequence[tuple] | None = None,
               source: str = "<mjrotor run>") -> FlightLog:
    """The FlightLog of one vehicle's flown trajectory (see the module's docstring)."""
    t_traj = traj.time
    stamps = traj.streams.get("imu.time")
    if stamps is not None and len(stamps):
        inside = (stamps >= t_traj[0] - 1e-12) & (stamps <= t_traj[-1] + 1e-12)
        t = np.asarray(stamps)[inside]
        accel = np.asarray(traj.streams["imu.accel"])[inside]
        gyro = np.asarray(traj.streams["imu.gyro"])[inside]
    else:
        t, accel, gyro = t_traj, None, traj.omega_body
    position = _held_stream(traj, "mocap", "position", t)
    quaternion = _held_stream(traj, "mocap", "quaternion", t)
    if position is None:
        position = _held_stream(traj, "gps", "position", t)
    velocity = _held_stream(traj, "gps", "velocity", t)
    if position is None:
        position = interpolate(t_traj, traj.position, t)
    if quaternion is None:
        quaternion = interpolate_quaternions(t_traj, traj.quaternion, t)
    else:
        quaternion = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
    if velocity is None:
        velocity = interpolate(t_traj, traj.velocity, t)
    omega = interpolate(t_traj, traj.omega, t)
    cmd = hold(t_traj, traj.omega_cmd, t)
    u = np.clip(np.where(cmd < 0.0, 0.0, cmd) / airframe.omega_max, 0.0, 1.0)
    thrust = (omega**2) @ airframe.b
    voltage = None
    if battery_log:
        bl = np.asarray(battery_log, dtype=float)
        voltage = hold(bl[:, 0], bl[:, 3], t)
    return FlightLog(
        time=np.asarray(t, dtype=float), position=position, quaternion=quaternion, velocity=velocity,
        omega_body=np.asarray(gyro, dtype=float), accel=accel, thrust=thrust, rotor_speed=omega, rotor_command=u,
        voltage=voltage, source=source,
    )


def write_flight_log(path: str | os.PathLike, airframe: Airframe, traj: Trajectory,
                     battery_log: Sequence[tuple] | None = None, comments: Sequence[str] = ()) -> FlightLog:
    """Write the flight's log to ``path`` (the neutral CSV, atomically); returns the log."""
    log = flight_log(airframe, traj, battery_log, source=str(path))
    sensors = airframe.sensors.kinds() if airframe.sensors is not None else []
    noise = bool(airframe.sensors.noise) if airframe.sensors is not None else False
    rows = "the IMU's samples" if "imu" in sensors else "every kept sample"
    lines = [f"airframe: {airframe.name} ({airframe.source}); {airframe.n_rotors} rotors; mass {airframe.mass:g} kg",
             f"rows: {rows}; sensors: {', '.join(sensors) or 'none'} (noise {'on' if noise else 'off'})",
             *comments]
    write_csv_log(path, log, lines)
    return log
