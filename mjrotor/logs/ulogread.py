"""Read a PX4 ULog into a :class:`~mjrotor.types.telemetry.FlightLog`, in mjrotor's frames.

Topics (PX4 v1.13+): ``vehicle_local_position`` (x, y, z, vx, vy, vz; NED), ``vehicle_attitude``
(q: FRD body -> NED, w first), ``vehicle_angular_velocity`` (FRD), ``sensor_combined`` (the raw
IMU: gyro and accelerometer, FRD), ``actuator_motors`` (normalised motor commands; else
``actuator_outputs`` is not used: its PWM values need the ESC's calibration), ``esc_status``
(rpm), ``battery_status`` (V), ``vehicle_status`` (arming and navigation state, as events) and
the log's messages (as events).

Frames: NED and FRD turn into mjrotor's z-up world and FLU body by S = diag(1, -1, -1) (a
rotation by pi about x, the one ``mjrotor import px4`` applies to the geometry): vectors become
(x, -y, -z) and a quaternion (w, x, y, z) becomes (w, x, -y, -z). The world frame is then x
north, y west, z up.

Everything is carried onto one time axis, the raw IMU's (``sensor_combined``) where the log has
it, else the attitude's: states interpolate, commands and rotor speeds are held from their last
sample. Time is in s from the log's start. The rotor geometry of the log's ``CA_ROTOR*``
parameters is in ``meta["px4_parameters"]`` (a ParameterSet for :mod:`mjrotor.interop.px4`).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..interop.parameter_files import ParameterSet
from ..interop.ulogfile import open_ulog
from ..types.telemetry import FlightLog, LogEvent
from ..util.errors import InputError
from .resample import hold, increasing, interpolate, interpolate_quaternions

TOPICS = ("vehicle_local_position", "vehicle_attitude", "vehicle_angular_velocity", "sensor_combined",
          "actuator_motors", "esc_status", "battery_status", "vehicle_status")  # fmt: skip
FRD = np.array([1.0, -1.0, -1.0])  # S: NED -> z-up world and FRD -> FLU
ARMING_STATES = {1: "disarmed", 2: "armed"}
NAV_STATES = {0: "manual", 1: "altitude", 2: "position", 3: "mission", 4: "loiter", 5: "return", 10: "acro",
              12: "descend", 13: "termination", 14: "offboard", 15: "stabilized", 17: "takeoff", 18: "land",
              19: "follow target", 20: "precision land", 21: "orbit"}  # fmt: skip
MAX_ROTORS = 12


def _topic(ulog: Any, name: str) -> dict[str, np.ndarray] | None:
    """The first instance of topic ``name`` (None when the log does not hold it)."""
    found = [d for d in ulog.data_list if d.name == name]
    if not found:
        return None
    return min(found, key=lambda d: d.multi_id).data


def _fields(data: dict[str, np.ndarray], names: list[str]) -> np.ndarray | None:
    if not all(n in data for n in names):
        return None
    return np.column_stack([np.asarray(data[n], dtype=float) for n in names])


def _series(data: dict[str, np.ndarray] | None, names: list[str], t0: int,
            valid: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """(time s, values) of ``names`` in a topic: rows that are finite, valid and in time order."""
    if data is None or "timestamp" not in data:
        return None
    values = _fields(data, names)
    if values is None:
        return None
    t = (np.asarray(data["timestamp"], dtype=np.int64) - t0) * 1e-6
    keep = np.all(np.isfinite(values), axis=1)
    if valid is not None:
        keep &= valid
    t, values = increasing(t[keep], values[keep])
    return (t, values) if len(t) >= 2 else None


def _rate(t: np.ndarray) -> float:
    """A topic's own sample rate, Hz (its median step's inverse)."""
    return float(1.0 / np.median(np.diff(t))) if len(t) > 1 else 0.0


def _events(ulog: Any, t0: int, status: dict[str, np.ndarray] | None) -> list[LogEvent]:
    out = []
    for m in getattr(ulog, "logged_messages", [])[:10_000]:
        text = "".join(ch for ch in str(m.message) if ch.isprintable() or ch == " ")
        text = text.replace("[0m", "").replace("[32m", "").replace("[33m", "").replace("[31m", "").strip()
        level = {0: "error", 1: "error", 2: "error", 3: "error", 4: "warn"}.get(int(getattr(m, "log_level", 6)), "info")
        out.append(LogEvent((int(m.timestamp) - t0) * 1e-6, text[:200], level))
    if status is not None and "timestamp" in status:
        t = (np.asarray(status["timestamp"], dtype=np.int64) - t0) * 1e-6
        for key, names, what in (("arming_state", ARMING_STATES, "arming"), ("nav_state", NAV_STATES, "mode")):
            if key not in status:
                continue
            v = np.asarray(status[key])
            change = np.flatnonzero(np.concatenate([[True], v[1:] != v[:-1]]))
            for i in change[:1000]:
                label = names.get(int(v[i]), f"state {int(v[i])}")
                out.append(LogEvent(float(t[i]), f"{what}: {label}"))
    return sorted(out, key=lambda e: e.time)


def read_ulog_log(path: str | os.PathLike) -> FlightLog:
    """The FlightLog of a PX4 ULog (see the module's docstring). InputError, one line naming the
    file and the topic, for a log without a vehicle state."""
    source = str(path)
    ulog = open_ulog(path, message_names=list(TOPICS))
    t0 = int(ulog.start_timestamp)
    topic = {name: _topic(ulog, name) for name in TOPICS}
    lp = topic["vehicle_local_position"]
    valid = None
    if lp is not None and all(k in lp for k in ("xy_valid", "z_valid")):
        valid = (np.asarray(lp["xy_valid"]) != 0) & (np.asarray(lp["z_valid"]) != 0)
    pos = _series(lp, ["x", "y", "z"], t0, valid)
    vel = _series(lp, ["vx", "vy", "vz"], t0, valid)
    att = _series(topic["vehicle_attitude"], [f"q[{i}]" for i in range(4)], t0)
    rates = _series(topic["vehicle_angular_velocity"], [f"xyz[{i}]" for i in range(3)], t0)
    imu = _series(topic["sensor_combined"], [f"gyro_rad[{i}]" for i in range(3)]
                  + [f"accelerometer_m_s2[{i}]" for i in range(3)], t0)
    if att is None:
        raise InputError(f"{source}: no usable vehicle_attitude topic; a flight log needs the vehicle's attitude")
    base = imu[0] if imu is not None else att[0]
    spans = [s[0] for s in (pos, vel, att) if s is not None]
    lo, hi = max(s[0] for s in spans), min(s[-1] for s in spans)
    t = base[(base >= lo) & (base <= hi)]
    if len(t) < 2:
        raise InputError(f"{source}: the attitude and the local position do not overlap in time; nothing to read")
    out: dict[str, np.ndarray | None] = {}
    if pos is not None:
        out["position"] = interpolate(pos[0], pos[1], t) * FRD
    if vel is not None:
        out["velocity"] = interpolate(vel[0], vel[1], t) * FRD
    q = interpolate_quaternions(att[0], att[1], t)
    out["quaternion"] = q * np.array([1.0, 1.0, -1.0, -1.0])
    if imu is not None:
        out["omega_body"] = interpolate(imu[0], imu[1][:, :3], t) * FRD
        out["accel"] = interpolate(imu[0], imu[1][:, 3:], t) * FRD
    elif rates is not None:
        out["omega_body"] = interpolate(rates[0], rates[1], t) * FRD
    params = ParameterSet({str(k): v for k, v in ulog.initial_parameters.items()
                           if isinstance(v, (int, float)) and math.isfinite(v)}, source, "ULog initial parameters")
    n = int(params.values.get("CA_ROTOR_COUNT", 0) or 0)
    meta: dict[str, Any] = {"format": "ulog", "px4_parameters": params, "time_axis":
                            "sensor_combined" if imu is not None else "vehicle_attitude"}
    topic_rates: dict[str, float] = {"time_axis": _rate(t)}
    if 1 <= n <= MAX_ROTORS:
        motors = _series(topic["actuator_motors"], [f"control[{i}]" for i in range(n)], t0)
        if motors is not None:
            out["rotor_command"] = np.clip(hold(motors[0], motors[1], t), 0.0, 1.0)
            topic_rates["rotor_command"] = _rate(motors[0])
        esc = topic["esc_status"]
        rpm = _series(esc, [f"esc[{i}].esc_rpm" for i in range(n)], t0)
        if rpm is not None and esc is not None and np.any(rpm[1] != 0):
            out["rotor_speed"] = np.abs(hold(rpm[0], rpm[1], t)) * (2.0 * math.pi / 60.0)
            topic_rates["rotor_speed"] = _rate(rpm[0])
    meta["rates_hz"] = topic_rates
    battery = _series(topic["battery_status"], ["voltage_v"], t0)
    if battery is not None and np.any(battery[1] > 0):
        out["voltage"] = hold(battery[0], battery[1][:, 0], t)
    events = _events(ulog, t0, topic["vehicle_status"])
    return FlightLog(time=t, events=events, source=source, meta=meta, **out)
