"""The force model's parameters for MuJoCo's engines: which terms an airframe has, and where they travel.

The force model itself is :mod:`mjrotor.physics.forces` (MuJoCo's physics callbacks, compiled):
the motor model on w, the rotors' gyroscopic and reaction torque, rotor aerodynamics, ground
effect, body drag and the wind, evaluated at every integrator stage. What it reads is laid out
here, once: one custom numeric ``mjrotor`` of the compiled model holds the block
:func:`parameter_block` writes (a header, then per vehicle its header and one row per rotor, at
the indices below), each rotor actuator's ``dynprm`` holds its motor constants
(:data:`mjrotor.model.spec.MOTOR_DYNPRM`, marked by ``MAGIC``), and the wind at the three RK4 stage
times of the current step (start, middle, end) travels in each MjData's ``userdata``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.airframe import Airframe
from ..model.geometry import rotor_disc_radius
from ..model.mjcf import MAGIC, MOTOR_DYNPRM
from ..model.mjcf import NUMERIC_NAME as NUMERIC_NAME  # the block's numeric, named in the model layer
from ..propulsion.database import get_propeller

# --- the layout of the parameter block and the userdata (physics/forces.py reads them) -------------------
BLOCK_HEADER = 4  # magic, n_vehicles, has_ground, ground_z
VEH_HEADER = 20
ROTOR_SIZE = 14
MOTOR_PRM_MAGIC = MOTOR_DYNPRM.index("magic")  # index in an actuator's dynprm of the mark of an mjrotor motor
USERDATA_T0 = 0  # userdata[0]: the time at which the current step starts
WIND_VALUES = 9  # per vehicle: wind (E-frame, m/s) at the step's start, middle and end

V_QPOSADR, V_DOFADR, V_NROTOR, V_ACT0, V_WIND, V_MODE = 0, 1, 2, 3, 4, 5
V_CLIN, V_CANG, V_CQUAD, V_FLAGS, V_SHEAR, V_SHEAR_Z = 6, 9, 12, 15, 16, 17
R_POS, R_AXIS, R_SPIN, R_J, R_B, R_KD, R_KZ, R_KH, R_KFLAP, R_RADIUS = 0, 3, 6, 7, 8, 9, 10, 11, 12, 13

MODE_DIRECT, MODE_OMEGA2_FILTER, MODE_OMEGA = 0, 1, 2
F_GYRO, F_REACTION, F_AERO, F_GROUND, F_DRAG = 1, 2, 4, 8, 16

# motor constants in an actuator's dynprm (mjrotor.mjcf writes them)
M_TAU_UP, M_TAU_DOWN, M_SLEW, M_OMEGA_MIN, M_OMEGA_MAX, M_DRAG_PER_J = (
    MOTOR_DYNPRM.index(k) for k in ("tau_up", "tau_down", "slew_rate", "omega_min", "omega_max", "drag_per_inertia")
)


@dataclass(frozen=True)
class RotorForces:
    """Per-rotor constants of the force model (body frame, SI)."""

    position: np.ndarray  # (N, 3) r_i relative to the COG, m
    axis: np.ndarray  # (N, 3) unit thrust axes a_i
    spin: np.ndarray  # (N,) P_i, +1 CW seen from above
    inertia: np.ndarray  # (N,) J_i, kg m^2
    b: np.ndarray  # (N,) thrust coefficient, N s^2
    k_d: np.ndarray  # (N,) rotor drag, N s^2 / m (per rad/s, per m/s)
    k_z: np.ndarray  # (N,) induced-inflow (axial) drag, N s^2 / m
    k_h: np.ndarray  # (N,) translational lift, N s^2 / m^2
    k_flap: np.ndarray  # (N,) flapping moment, N m s^2 / m
    radius: np.ndarray  # (N,) propeller radius, m (ground effect)


@dataclass(frozen=True)
class VehicleForces:
    """Everything the force model needs of one vehicle."""

    mode: int  # MODE_DIRECT (no lag), MODE_OMEGA2_FILTER (the paper's lag on w^2), MODE_OMEGA
    flags: int  # F_* bits of the terms that are on
    rotors: RotorForces
    drag_linear: np.ndarray  # (3,) N s/m, body frame
    drag_angular: np.ndarray  # (3,) N m s/rad
    drag_quadratic: np.ndarray  # (3,) c_Dx, c_Dy, c_Dz, N s^2/m^2
    shear_exponent: float = 0.0
    shear_reference_height: float = 10.0

    @property
    def n_rotors(self) -> int:
        return int(self.rotors.b.shape[0])

    @property
    def block_size(self) -> int:
        return VEH_HEADER + ROTOR_SIZE * self.n_rotors


@dataclass(frozen=True)
class Placement:
    """Where a vehicle sits in a compiled model: its free joint and its first rotor actuator."""

    qposadr: int
    dofadr: int
    first_actuator: int
    wind_adr: int  # userdata address of its wind values, 0 when the world has no wind


@dataclass(frozen=True)
class Effects:
    """Which state-dependent terms an engine applies (each also needs its coefficients non-zero)."""

    gyroscopic: bool = True
    rotor_reaction: bool = True
    rotor_aero: bool = True
    ground_effect: bool = True
    body_drag: bool = True


ALL_EFFECTS = Effects()


def rotor_radii(airframe: Airframe) -> np.ndarray:
    """Propeller radius per rotor: given, else the named propeller's, else the drawn disc's."""
    fallback = None
    out = []
    for r in airframe.rotors:
        p = r.propulsion
        if p.radius is not None:
            out.append(p.radius)
        elif p.propeller is not None:
            out.append(0.5 * get_propeller(p.propeller).diameter)
        else:
            fallback = rotor_disc_radius(airframe) if fallback is None else fallback
            out.append(fallback)
    return np.asarray(out, dtype=float)


def motor_mode(airframe: Airframe) -> int:
    """How the compiled model holds the rotor speed (see mjrotor.mjcf)."""
    lagged = any(r.propulsion.tau_up > 0 or r.propulsion.tau_down > 0 for r in airframe.rotors)
    if airframe.motor_model == "omega2":
        return MODE_OMEGA2_FILTER if np.any(airframe.time_constants > 0) else MODE_DIRECT
    return MODE_OMEGA if lagged else MODE_DIRECT


def vehicle_forces(airframe: Airframe, effects: Effects = ALL_EFFECTS) -> VehicleForces:
    """The force model's constants of an airframe, with the terms ``effects`` asks for."""
    props = [r.propulsion for r in airframe.rotors]
    col = lambda name: np.array([getattr(p, name) for p in props], dtype=float)  # noqa: E731
    rotors = RotorForces(
        position=airframe.positions.copy(),
        axis=airframe.axes.copy(),
        spin=airframe.spins.copy(),
        inertia=airframe.rotor_inertias.copy(),
        b=airframe.b.copy(),
        k_d=col("k_d"),
        k_z=col("k_z"),
        k_h=col("k_h"),
        k_flap=col("k_flap"),
        radius=rotor_radii(airframe),
    )
    mode = motor_mode(airframe)
    flags = 0
    has_j = bool(np.any(rotors.inertia))
    if effects.gyroscopic and has_j:
        flags |= F_GYRO
    if effects.rotor_reaction and has_j and mode == MODE_OMEGA:
        flags |= F_REACTION
    if effects.rotor_aero and any(np.any(getattr(rotors, k)) for k in ("k_d", "k_z", "k_h", "k_flap")):
        flags |= F_AERO
    if effects.ground_effect and airframe.model != "paper":  # the paper's model has no ground effect
        flags |= F_GROUND
    drag = airframe.drag
    if effects.body_drag and drag.active:
        flags |= F_DRAG
    return VehicleForces(
        mode=mode,
        flags=flags,
        rotors=rotors,
        drag_linear=np.asarray(drag.linear, dtype=float),
        drag_angular=np.asarray(drag.angular, dtype=float),
        drag_quadratic=np.asarray(drag.quadratic, dtype=float),
    )


def block_size(vehicles: list[VehicleForces]) -> int:
    return BLOCK_HEADER + sum(v.block_size for v in vehicles)


def userdata_size(n_vehicles: int) -> int:
    return 1 + WIND_VALUES * n_vehicles


def parameter_block(
    vehicles: list[VehicleForces], placements: list[Placement], ground_height: float | None
) -> np.ndarray:
    """The custom numeric ``mjrotor`` of a compiled world."""
    out = [MAGIC, float(len(vehicles)), 0.0 if ground_height is None else 1.0, float(ground_height or 0.0)]
    for v, p in zip(vehicles, placements, strict=True):
        head = np.zeros(VEH_HEADER)
        head[V_QPOSADR], head[V_DOFADR], head[V_NROTOR] = p.qposadr, p.dofadr, v.n_rotors
        head[V_ACT0], head[V_WIND], head[V_MODE], head[V_FLAGS] = p.first_actuator, p.wind_adr, v.mode, v.flags
        head[V_CLIN : V_CLIN + 3] = v.drag_linear
        head[V_CANG : V_CANG + 3] = v.drag_angular
        head[V_CQUAD : V_CQUAD + 3] = v.drag_quadratic
        head[V_SHEAR], head[V_SHEAR_Z] = v.shear_exponent, v.shear_reference_height
        r = v.rotors
        rows = np.zeros((v.n_rotors, ROTOR_SIZE))
        rows[:, R_POS : R_POS + 3] = r.position
        rows[:, R_AXIS : R_AXIS + 3] = r.axis
        rows[:, R_SPIN], rows[:, R_J], rows[:, R_B] = r.spin, r.inertia, r.b
        rows[:, R_KD], rows[:, R_KZ], rows[:, R_KH], rows[:, R_KFLAP] = r.k_d, r.k_z, r.k_h, r.k_flap
        rows[:, R_RADIUS] = r.radius
        out.extend(head.tolist())
        out.extend(rows.ravel().tolist())
    return np.asarray(out, dtype=float)
