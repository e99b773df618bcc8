"""ArduPilot motor factors of an airframe, and a Lua script that sets them up as a custom frame.

ArduPilot's multicopter mixer (``AP_MotorsMatrix``) gives each motor a roll, pitch, yaw and
throttle factor. Its conventions (libraries/AP_Motors/AP_MotorsMatrix.cpp and AP_MotorsMatrix.h):

* body frame FRD; ``add_motor(n, angle, yaw_factor, order)`` takes the azimuth clockwise from the
  nose and sets roll = cos(angle + 90°) = −sin(angle), pitch = cos(angle): a positive roll (right
  wing down) needs more thrust on the left, a positive pitch (nose up) more thrust at the front;
* yaw factor +1 for a CCW rotor, −1 for CW (``AP_MOTORS_MATRIX_YAW_FACTOR_CCW/CW``): a CCW rotor's
  drag turns the body clockwise seen from above, a positive (nose-right) yaw;
* ``normalise_rpy_factors()`` scales each of roll, pitch and yaw so that its largest magnitude is 0.5,
  and throttle so that its largest value is 1; the built-in frames and ``MotorsMatrix:init(n)`` of a
  scripted frame both call it;
* motor numbers are 0-based outputs (``AP_MOTORS_MOT_1`` = 0); the testing order runs clockwise
  from the nose.

Here the factors are the rows of E = Γ_B · diag(ω_max²) — each motor's torque and thrust at full
output — in ArduPilot's axes: roll = Tφ, pitch = −Tθ, yaw = −Tψ (FLU → FRD), throttle = Fz; then
normalised as ArduPilot normalises them. For identical rotors on a symmetric frame this is
ArduPilot's own table (tests/test_interop_ardupilot.py checks quad X/+, hexa X/+, octa X/+, Y6B and
octa-quad X against ``setup_*_matrix``); where rotors differ (a coaxial bottom rotor in its top
rotor's wake) the factors keep the difference, as ArduPilot's X8-corotating example scales a layer.
A tilted rotor's lateral force has no place in ArduPilot's mixer: only its torques and vertical
thrust are kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._version import __version__
from ..model.airframe import Airframe
from ..model.cas import cas_columns, cas_matrix
from ..model.layouts import LAYOUTS
from ..util.errors import InputError
from .parameter_files import display_path

# ArduPilot's FRAME_CLASS / FRAME_TYPE for the named layouts whose motor order and spins are ArduPilot's
# (AP_Motors_Class.h: motor_frame_class, motor_frame_type; px4_layouts: PX4 hex_cox = ArduPilot Y6B)
BUILTIN_FRAMES: dict[str, tuple[int, str, int, str]] = {
    "quad_plus": (1, "QUAD", 0, "PLUS"),
    "quad_x": (1, "QUAD", 1, "X"),
    "hex_plus": (2, "HEXA", 0, "PLUS"),
    "hex_x": (2, "HEXA", 1, "X"),
    "octa_plus": (3, "OCTA", 0, "PLUS"),
    "octa_x": (3, "OCTA", 1, "X"),
    "octa_cox": (4, "OCTAQUAD", 1, "X"),
    "hex_cox": (5, "Y6", 10, "Y6B"),
}
SCRIPTING_MATRIX = 15  # FRAME_CLASS of a frame set up by MotorsMatrix in a Lua script
MAX_MOTORS = 32  # AP_MOTORS_MAX_NUM_MOTORS with scripting enabled (AP_Motors_config.h), at most the servo channels
SAME_FACTORS = 1e-9  # factors this close are the same frame
ZERO_AXIS = 1e-12  # an axis whose largest effect is below this fraction of the largest is zero


@dataclass(frozen=True)
class MotorFactors:
    """ArduPilot's per-motor factors, normalised as AP_MotorsMatrix normalises them."""

    roll: np.ndarray  # (N,) largest |.| 0.5; > 0 raises a motor for a right roll
    pitch: np.ndarray  # (N,) largest |.| 0.5; > 0 for nose up
    yaw: np.ndarray  # (N,) largest |.| 0.5; > 0 for nose right (CCW rotors)
    throttle: np.ndarray  # (N,) largest 1
    testing_order: np.ndarray  # (N,) 1-based, clockwise from the nose

    def stacked(self) -> np.ndarray:
        return np.stack([self.roll, self.pitch, self.yaw, self.throttle])


@dataclass(frozen=True)
class FrameMatch:
    """An ArduPilot built-in frame with the airframe's motor order and spins."""

    layout: str  # mjrotor layout name
    frame_class: int
    class_name: str
    frame_type: int
    type_name: str
    same_factors: bool  # the built-in frame's factors are this airframe's
    max_difference: float  # largest |factor difference| otherwise


def normalise(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray, throttle: np.ndarray) -> tuple[np.ndarray, ...]:
    """AP_MotorsMatrix::normalise_rpy_factors: roll, pitch, yaw to largest magnitude 0.5, throttle to
    largest value 1 (negative throttle factors become 0). An axis that is all zero stays zero."""
    scale = max(float(np.max(np.abs(np.concatenate([roll, pitch, yaw, throttle])))), 0.0)
    out = []
    for f in (roll, pitch, yaw):
        m = float(np.max(np.abs(f)))
        out.append(0.5 * f / m if m > ZERO_AXIS * scale else np.zeros_like(f))
    t = float(np.max(np.clip(throttle, 0.0, None)))
    out.append(np.clip(throttle / t, 0.0, None) if t > ZERO_AXIS * scale else np.zeros_like(throttle))
    return tuple(x + 0.0 for x in out)  # no -0.0


def testing_order(positions: np.ndarray) -> np.ndarray:
    """1-based order clockwise from the nose (FRD azimuth 0 … 360°), the upper of a coaxial pair first."""
    azimuth = np.round(np.degrees(np.arctan2(-positions[:, 1], positions[:, 0])) % 360.0, 9) % 360.0
    keys = sorted(range(len(positions)), key=lambda i: (azimuth[i], -positions[i, 2], i))
    order = np.empty(len(positions), dtype=int)
    order[keys] = np.arange(1, len(positions) + 1)
    return order


def factors_from_effect(effect: np.ndarray, positions: np.ndarray) -> MotorFactors:
    """Factors from E (6 x N, mjrotor's rows Fx Fy Fz Tphi Ttheta Tpsi, FLU) and FLU positions."""
    roll, pitch, yaw, throttle = normalise(effect[3], -effect[4], -effect[5], effect[2])
    return MotorFactors(roll, pitch, yaw, throttle, testing_order(positions))


def motor_factors(airframe: Airframe) -> MotorFactors:
    """ArduPilot's factors for the airframe: E = Gamma_B diag(omega_max^2) in FRD, normalised."""
    effect = cas_matrix(airframe) * airframe.omega_max**2
    return factors_from_effect(effect, airframe.positions)


def layout_factors(layout: str) -> MotorFactors:
    """Factors of a named layout with identical rotors (unit arm, coaxial pairs 0.1 apart)."""
    lrotors = LAYOUTS[layout]
    z = {"top": 0.05, "bottom": -0.05, "mid": 0.0}
    pos = np.array([[*lr.unit_xy(), z[lr.level]] for lr in lrotors])
    spins = np.array([1.0 if lr.spin == "cw" else -1.0 for lr in lrotors])
    axes = np.tile([0.0, 0.0, 1.0], (len(lrotors), 1))
    return factors_from_effect(cas_columns(pos, axes, spins, np.ones(len(lrotors)), 0.05 * np.ones(len(lrotors))), pos)


def builtin_frame(airframe: Airframe, factors: MotorFactors | None = None) -> FrameMatch | None:
    """The ArduPilot built-in frame this airframe is, if any: the same factors (any size, any b, d),
    or the same motor order, spins and azimuth slots (each rotor nearer its own slot than half the
    slots' spacing) with other factors."""
    f = motor_factors(airframe) if factors is None else factors
    pos = airframe.positions
    azimuth = np.degrees(np.arctan2(-pos[:, 1], pos[:, 0]))
    for layout, (cls, cname, typ, tname) in BUILTIN_FRAMES.items():
        lrotors = LAYOUTS[layout]
        if len(lrotors) != airframe.n_rotors:
            continue
        ref = layout_factors(layout)
        diff = float(np.max(np.abs(ref.stacked() - f.stacked())))
        same = diff <= SAME_FACTORS and bool(np.all(ref.testing_order == f.testing_order))
        spins = [1 if lr.spin == "cw" else -1 for lr in lrotors]
        slots = np.array([lr.angle_frd_deg for lr in lrotors])
        distinct = np.unique(np.round(slots % 360.0, 6))
        spacing = 360.0 / len(distinct)
        off = np.abs((azimuth - slots + 180.0) % 360.0 - 180.0)
        levels_ok = all(
            pos[i, 2] > pos[j, 2]
            for i, a in enumerate(lrotors)
            for j, b in enumerate(lrotors)
            if a.level == "top" and b.level == "bottom" and a.angle_frd_deg == b.angle_frd_deg
        )
        similar = list(airframe.spins.astype(int)) == spins and bool(np.all(off < spacing / 2)) and levels_ok
        if same or similar:
            return FrameMatch(layout, cls, cname, typ, tname, same, 0.0 if same else diff)
    return None


def _num(x: float) -> str:
    text = f"{x:.9g}"
    return "0" if float(text) == 0.0 else text


def to_ardupilot_lua(airframe: Airframe) -> str:
    """A Lua script for ArduPilot's scripting (FRAME_CLASS 15): ``MotorsMatrix:add_motor_raw`` for every
    motor, ``set_throttle_factor`` where rotors differ, then ``MotorsMatrix:init(n)``."""
    n = airframe.n_rotors
    if n > MAX_MOTORS:
        raise InputError(f"{airframe.source}: {n} rotors; ArduPilot's motor matrix takes at most {MAX_MOTORS}")
    f = motor_factors(airframe)
    match = builtin_frame(airframe, f)
    pos = airframe.positions
    azimuth = np.degrees(np.arctan2(-pos[:, 1], pos[:, 0])) % 360.0
    azimuth = np.where(azimuth > 180.0, azimuth - 360.0, azimuth)  # (-180, 180], as ArduPilot's tables write it
    where = f"mjrotor airframe {airframe.name}" + (f" ({display_path(airframe.source)})" if airframe.source else "")
    lines = [
        f"-- {where} as an ArduPilot scripted frame,",
        f"-- written by `mjrotor export ardupilot` (mjrotor {__version__}).",
        "--",
    ]
    if match is not None and match.same_factors:
        lines += [
            f"-- ArduPilot has this frame built in: set FRAME_CLASS {match.frame_class} ({match.class_name}) and",
            f"-- FRAME_TYPE {match.frame_type} ({match.type_name}) instead of running this script:",
            "-- its factors are the ones below.",
        ]
    elif match is not None:
        lines += [
            f"-- Motor order and spins are ArduPilot's built-in FRAME_CLASS {match.frame_class} ({match.class_name}),",
            f"-- FRAME_TYPE {match.frame_type} ({match.type_name}), whose factors assume a symmetric frame of",
            f"-- identical rotors and differ from this airframe's by up to {match.max_difference:.3g}:",
            "-- this script keeps the airframe's own factors; the built-in frame would ignore the difference.",
        ]
    lines += [
        f"-- To fly it: SCR_ENABLE 1, FRAME_CLASS {SCRIPTING_MATRIX} (Q_FRAME_CLASS on a QuadPlane),",
        "-- copy this file to the SD card's APM/scripts/ folder and reboot.",
        "--",
        "-- Factors: each motor's roll, pitch, yaw torque at full output (Gamma_B diag(omega_max^2) of the",
        "-- airframe) in ArduPilot's FRD axes (roll > 0 right wing down, pitch > 0 nose up, yaw > 0 nose right,",
        "-- so yaw > 0 for a CCW rotor), each axis scaled to largest magnitude 0.5 as",
        "-- AP_MotorsMatrix::normalise_rpy_factors() does; throttle = vertical thrust at full output, largest 1.",
        "-- Motor n-1 here is ArduPilot output n = PX4/mjrotor motor n; testing order clockwise from the nose.",
    ]
    if not airframe.is_flat:
        lines.append(
            "-- Tilted rotors: ArduPilot's mixer has no lateral force; only torques and vertical thrust are kept."
        )
    if n > 12:
        lines.append(
            f"-- {n} motors: ArduPilot takes up to {MAX_MOTORS} with scripting, and no more than the board's"
            " servo outputs."
        )
    lines += ["", "--                          motor  roll         pitch        yaw          testing order"]
    for i in range(n):
        r = airframe.rotors[i]
        args = ", ".join(
            [f"{i:2d}", *(f"{_num(v):>11}" for v in (f.roll[i], f.pitch[i], f.yaw[i])), f"{f.testing_order[i]:2d}"]
        )
        spin = "CW" if r.spin > 0 else "CCW"
        level = f" {r.level}" if r.level != "mid" else ""
        lines.append(f"MotorsMatrix:add_motor_raw({args})  -- {r.name}: {azimuth[i]:.6g} deg,{level} {spin}")
    if np.any(np.abs(f.throttle - 1.0) > SAME_FACTORS):
        lines.append("")
        lines.append("-- the rotors' full thrust differs: throttle factors (largest 1)")
        for i in range(n):
            lines.append(
                f"assert(MotorsMatrix:set_throttle_factor({i}, {_num(f.throttle[i])}),"
                f' "set_throttle_factor({i}) failed")'
            )
    lines += [
        "",
        f'assert(MotorsMatrix:init({n}), "{airframe.name}: MotorsMatrix:init({n}) failed;'
        f' is FRAME_CLASS {SCRIPTING_MATRIX}?")',
    ]
    return "\n".join(lines) + "\n"
