"""RotorPy parameters in: a RotorPy ``quad_params`` dict as an mjrotor airframe.

RotorPy (``rotorpy/vehicles/*_params.py``) describes a multirotor by a dict. The mapping:

=========================  ======================================================================
RotorPy                    mjrotor
=========================  ======================================================================
mass, Ixx..Izz, Ixy..      mass, inertia (3x3 about the COM, body frame FLU in both)
rotor_pos {r1: [x,y,z]..}  rotors[i].position (same frame, same order)
rotor_directions[i]        rotors[i].spin: +1 -> cw, -1 -> ccw. In RotorPy +1 gives a yaw moment
                           +k_m w^2 about +z; in mjrotor a CW rotor's drag reaction is +d e3: the
                           same sign, so P_i = rotor_directions[i]
k_eta, k_m                 propulsion b, d (T = b w^2, Q = d w^2)
tau_m                      motor_time_constant (RotorPy lags w: motor_model "omega")
rotor_speed_min/max        omega_min (idle) / omega_max
k_d, k_z, k_h, k_flap      the same names and units (rotor drag, induced inflow, translational
                           lift, flapping moment)
c_Dx, c_Dy, c_Dz           drag c_Dx, c_Dy, c_Dz (parasitic drag, body frame)
quaternion [x, y, z, w]    mjrotor's quaternions are [w, x, y, z] (MuJoCo's order)
=========================  ======================================================================

RotorPy's rotors all thrust along body +z; it has no rotor inertia (no gyroscopic torque).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..model.airframe import Airframe, parse_airframe
from ..util.errors import AirframeError

SOURCE = "<rotorpy>"


def _number(params: Mapping[str, Any], key: str, default: float | None = None) -> float:
    if key not in params:
        if default is None:
            raise AirframeError(f"RotorPy parameter {key!r} is missing", source=SOURCE, path=key)
        return default
    try:
        value = float(params[key])
    except (TypeError, ValueError):
        raise AirframeError(f"expected a number, got {params[key]!r}", source=SOURCE, path=key) from None
    if not np.isfinite(value):
        raise AirframeError(f"expected a finite number, got {value!r}", source=SOURCE, path=key)
    return value


def rotorpy_inertia(params: Mapping[str, Any]) -> np.ndarray:
    keys = (("Ixx", "Ixy", "Ixz"), ("Ixy", "Iyy", "Iyz"), ("Ixz", "Iyz", "Izz"))
    return np.array([[_number(params, k, 0.0 if k[1] != k[2] else None) for k in row] for row in keys])


def from_rotorpy(params: Mapping[str, Any], *, name: str = "rotorpy", fix_inertia: bool = False) -> Airframe:
    """An :class:`~mjrotor.airframe.Airframe` from a RotorPy ``quad_params`` dict (module doc).

    RotorPy's own Crazyflie parameters have Ixx + Iyy < Izz, which no rigid body has (MuJoCo
    refuses it): that is an error naming the fields, unless ``fix_inertia`` raises Ixx and Iyy
    (keeping their ratio) just enough that Ixx + Iyy = Izz, and says so in the description."""
    inertia = rotorpy_inertia(params)
    description = "imported from RotorPy parameters"
    moments = np.linalg.eigvalsh(inertia)
    if moments[0] + moments[1] < moments[2] * (1 - 1e-12):
        if not fix_inertia:
            raise AirframeError(
                f"Ixx + Iyy < Izz ({inertia[0, 0]:.6g} + {inertia[1, 1]:.6g} < {inertia[2, 2]:.6g} kg m^2): no rigid "
                "body has such an inertia; pass fix_inertia=True to raise Ixx and Iyy until Ixx + Iyy = Izz",
                source=SOURCE,
                path="Ixx, Iyy, Izz",
            )
        if np.any(inertia - np.diag(np.diag(inertia))):
            raise AirframeError("fix_inertia handles a diagonal inertia only", source=SOURCE, path="Ixy, Ixz, Iyz")
        scale = inertia[2, 2] / (inertia[0, 0] + inertia[1, 1]) * (1 + 1e-9)  # MuJoCo checks A + B >= C exactly
        old = np.diag(inertia).copy()
        inertia = np.diag([old[0] * scale, old[1] * scale, old[2]])
        description += (
            f"; Ixx, Iyy raised from {old[0]:.6g}, {old[1]:.6g} to {inertia[0, 0]:.6g}, {inertia[1, 1]:.6g} kg m^2 "
            "so that Ixx + Iyy = Izz (fix_inertia)"
        )
    positions = params.get("rotor_pos")
    if not isinstance(positions, Mapping) or not positions:
        raise AirframeError("expected a mapping of rotor names to positions", source=SOURCE, path="rotor_pos")
    directions = np.asarray(params.get("rotor_directions", []), dtype=float).ravel()
    if directions.size != len(positions) or not np.all(np.isin(directions, (-1.0, 1.0))):
        raise AirframeError(
            f"expected one +1/-1 per rotor ({len(positions)} rotors), got {params.get('rotor_directions')!r}",
            source=SOURCE,
            path="rotor_directions",
        )
    if "num_rotors" in params and int(params["num_rotors"]) != len(positions):
        raise AirframeError(
            f"num_rotors is {params['num_rotors']} but rotor_pos has {len(positions)} rotors",
            source=SOURCE,
            path="num_rotors",
        )
    propulsion = {
        "b": _number(params, "k_eta"),
        "d": _number(params, "k_m"),
        "omega_max": _number(params, "rotor_speed_max"),
        "omega_min": _number(params, "rotor_speed_min", 0.0),
        "motor_model": "omega",
        "motor_time_constant": _number(params, "tau_m", 0.0),
        **{k: _number(params, k, 0.0) for k in ("k_d", "k_z", "k_h", "k_flap")},
    }
    rotors = []
    for (key, pos), direction in zip(positions.items(), directions, strict=True):
        p = np.asarray(pos, dtype=float).ravel()
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise AirframeError(f"expected [x, y, z] in m, got {pos!r}", source=SOURCE, path=f"rotor_pos.{key}")
        rotors.append({"name": str(key), "position": p.tolist(), "spin": "cw" if direction > 0 else "ccw"})
    spec = {
        "name": name,
        "description": description,
        "mass": _number(params, "mass"),
        "inertia": inertia.tolist(),
        "rotors": rotors,
        "propulsion": propulsion,
        "drag": {k: _number(params, k, 0.0) for k in ("c_Dx", "c_Dy", "c_Dz")},
    }
    return parse_airframe(spec, source=SOURCE)
