"""The neutral flight-log CSV: its columns, units and frames, declared once.

One header line of column names, then one row per sample, comma-separated numbers (``#`` lines
are comments). The columns come in groups; a group is all there or absent:

========================  =========  ===============================================================
group (FlightLog series)   columns    meaning
========================  =========  ===============================================================
time                       t          s, strictly increasing (required)
position                   x y z      m, world frame, z up
quaternion                 qw qx qy qz  unit quaternion rotating body FLU vectors into the world
velocity                   vx vy vz   m/s, world frame
omega_body                 wx wy wz   rad/s, body rates, body FLU (a gyro)
accel                      ax ay az   m/s^2, IMU specific force, body FLU (level at rest (0, 0, +g))
thrust                     thrust     N, total rotor thrust along body +z
rotor_speed                omega_0 … omega_{N-1}  rad/s, per rotor (mjrotor's rotor order)
rotor_command              u_0 … u_{N-1}  normalised motor commands, 0 to 1
voltage                    voltage    V, battery
========================  =========  ===============================================================

The reader (:mod:`.csvread`) and the writer (:mod:`.csvwrite`) take the columns from here, and so
does the JSON Schema of one row (:func:`row_json_schema`, ``mjrotor schema flightlog``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

MAX_ROTOR_COLUMNS = 64  # omega_0 .. omega_63: more than any airframe mjrotor flies by default


@dataclass(frozen=True)
class Group:
    series: str  # the FlightLog field
    columns: tuple[str, ...]  # fixed columns; empty for a per-rotor group
    prefix: str | None  # per-rotor groups: the column prefix (omega_, u_)
    unit: str
    meaning: str
    minimum: float | None = None
    maximum: float | None = None


GROUPS: tuple[Group, ...] = (
    Group("time", ("t",), None, "s", "time, strictly increasing"),
    Group("position", ("x", "y", "z"), None, "m", "position, world frame, z up"),
    Group("quaternion", ("qw", "qx", "qy", "qz"), None, "1",
          "unit quaternion rotating body FLU vectors into the world frame, w first", -1.0, 1.0),
    Group("velocity", ("vx", "vy", "vz"), None, "m/s", "velocity, world frame"),
    Group("omega_body", ("wx", "wy", "wz"), None, "rad/s", "body rates, body FLU"),
    Group("accel", ("ax", "ay", "az"), None, "m/s^2",
          "IMU specific force, body FLU (level at rest it reads (0, 0, +9.81))"),
    Group("thrust", ("thrust",), None, "N", "total rotor thrust along body +z", 0.0),
    Group("rotor_speed", (), "omega_", "rad/s", "rotor speed, per rotor (mjrotor's rotor order)", 0.0),
    Group("rotor_command", (), "u_", "1", "normalised motor command, per rotor, 0 to 1", 0.0, 1.0),
    Group("voltage", ("voltage",), None, "V", "battery voltage", 0.0),
)  # fmt: skip
GROUP_OF = {g.series: g for g in GROUPS}
ROTOR_COLUMN = re.compile(r"(omega|u)_(\d+)\Z")


def rotor_columns(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{i}" for i in range(n))


def header_for(series: list[str], n_rotors: int | None) -> list[str]:
    """The columns of a log holding ``series`` (time first, the groups in order)."""
    out: list[str] = []
    for g in GROUPS:
        if g.series == "time" or g.series in series:
            out.extend(g.columns if g.prefix is None else rotor_columns(g.prefix, n_rotors or 0))
    return out


def row_json_schema() -> dict[str, Any]:
    """The JSON Schema of one row of the neutral CSV, as an object of its named columns (the
    header names the keys; a group's columns come together)."""
    props: dict[str, Any] = {}
    dependent: dict[str, list[str]] = {}
    for g in GROUPS:
        if g.prefix is not None:
            continue
        for c in g.columns:
            node: dict[str, Any] = {"type": "number", "description": f"{g.meaning} ({g.unit})"}
            if g.minimum is not None:
                node["minimum"] = g.minimum
            if g.maximum is not None:
                node["maximum"] = g.maximum
            props[c] = node
        if len(g.columns) > 1:
            for c in g.columns:
                dependent[c] = [o for o in g.columns if o != c]
    per_rotor = {}
    for g in GROUPS:
        if g.prefix is None:
            continue
        node = {"type": "number", "description": f"{g.meaning} ({g.unit}); {g.prefix}0 .. {g.prefix}N-1"}
        if g.minimum is not None:
            node["minimum"] = g.minimum
        if g.maximum is not None:
            node["maximum"] = g.maximum
        per_rotor[f"^{g.prefix}(0|[1-9][0-9]?)$"] = node
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "mjrotor flight log (neutral CSV): one row",
        "description": "One row of a flight-log CSV as an object of its columns (the header line names them). "
        "Frames: world z up, body FLU (x forward, y left, z up), quaternion w x y z body -> world; SI units. "
        "A group's columns (x y z, qw qx qy qz, vx vy vz, wx wy wz, ax ay az) come together; per-rotor columns "
        "omega_i (rad/s) and u_i (0..1) are numbered from 0 without gaps. Lines starting with # are comments.",
        "type": "object",
        "properties": props,
        "patternProperties": per_rotor,
        "required": ["t"],
        "dependentRequired": dependent,
        "additionalProperties": False,
    }
