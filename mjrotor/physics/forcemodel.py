"""The state-dependent forces of a multirotor, for MuJoCo's engines: parameters and the Python form.

MuJoCo integrates the rigid body, the rotor speeds (actuator ``act``) and the rotor thrust and yaw
drag of Gamma_B (actuator ``gear`` = CAS column, force = w^2). What depends on the state beyond
that is evaluated by mjrotor's physics callbacks at every integrator stage (RK4: four times a
step), so that RK4 keeps its order:

* the rotors' gyroscopic torque, eq. (10) for any axis: tau = -omega^B x sum_i J_i s_i w_i a_i
  with s_i = -P_i the spin about the rotor axis;
* the reaction torque of a rotor spun up or down by its motor, + P_i J_i w_dot_i a_i
  (motor model on w only; the paper's lag on w^2 has no such term);
* rotor aerodynamics from each hub's air-relative velocity v_i = R^T (xi_dot - w) + omega^B x r_i:
  rotor drag H_i = -w_i diag(k_d, k_d, k_z) v_i in the rotor's frame (k_z: induced-inflow thrust
  loss), translational lift k_h |v_i,perp|^2 along the axis, and the blade-flapping moment
  -k_flap w_i (v_i x a_i) (RotorPy's names and units);
* ground effect (Cheeseman-Bennett): T/T_inf = 1 / (1 - (R/4z)^2), z the hub's height above the
  ground, bounded at z = R/2 (factor 4/3);
* body drag against the air: -(c_lin + |v_a| c_D) v_a and -c_ang omega^B (body frame).

The callbacks are C (``forces.c``, compiled at first use by :mod:`mjrotor.physics.native`); the
functions here are the same model in Python, used when no C compiler is present (the callbacks
then run as Python, slower) and tested equal to the C form. Parameters travel in the compiled
model: one custom numeric ``mjrotor`` holds the block :func:`parameter_block` writes, and each
rotor actuator's ``dynprm`` holds its motor constants. The wind at the three RK4 stage times of
the current step (start, middle, end) travels in each MjData's ``userdata``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..model.airframe import Airframe
from ..model.geometry import rotor_disc_radius
from ..model.mjcf import MAGIC, MOTOR_DYNPRM
from ..propulsion.database import get_propeller

# --- the layout shared with forces.c (tests/test_forcemodel.py checks the C side agrees) -------
LAYOUT_VERSION = 1
BLOCK_HEADER = 4  # magic, n_vehicles, has_ground, ground_z
VEH_HEADER = 20
ROTOR_SIZE = 14
MOTOR_PRM_MAGIC = MOTOR_DYNPRM.index("magic")  # index in an actuator's dynprm of the mark of an mjrotor motor
NUMERIC_NAME = "mjrotor"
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
    def needs_callbacks(self) -> bool:
        return self.mode == MODE_OMEGA or self.flags != 0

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


def motor_parameters(tau_up: float, tau_down: float, slew: float, omega_min: float, omega_max: float) -> list[float]:
    """An mjrotor motor's ``dynprm`` (the rest of MuJoCo's 10 entries stay 0)."""
    prm = [0.0] * 10
    prm[M_TAU_UP], prm[M_TAU_DOWN], prm[M_SLEW] = tau_up, tau_down, slew
    prm[M_OMEGA_MIN], prm[M_OMEGA_MAX], prm[MOTOR_PRM_MAGIC] = omega_min, omega_max, MAGIC
    return prm


# --- the same model in Python (the fallback of forces.c) ------------------------------------


def motor_rate(prm: np.ndarray, omega: float, ctrl: float) -> float:
    """d omega / dt of the motor model on w: first order toward the command, spin-up and spin-down
    constants, idle speed, w_max, slew limit (``ctrl`` = w_c^2; 0 brakes the motor to a stop); a
    command < 0 switches the motor off and the rotor free-wheels: d w/dt = -(d / J) w^2."""
    if ctrl < 0:
        if prm[M_DRAG_PER_J] > 0:
            return -prm[M_DRAG_PER_J] * omega * abs(omega)
        return -omega / prm[M_TAU_DOWN]
    wc = math.sqrt(ctrl) if ctrl > 0 else 0.0
    if 0 < wc < prm[M_OMEGA_MIN]:
        wc = prm[M_OMEGA_MIN]
    wc = min(wc, prm[M_OMEGA_MAX])
    tau = prm[M_TAU_UP] if wc >= omega else prm[M_TAU_DOWN]
    rate = (wc - omega) / tau
    slew = prm[M_SLEW]
    if slew > 0:
        rate = min(max(rate, -slew), slew)
    return rate


def python_act_dyn(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
    prm = m.actuator_dynprm[i]
    if prm[MOTOR_PRM_MAGIC] != MAGIC:
        return 0.0
    return motor_rate(prm, float(d.act[m.actuator_actadr[i]]), float(d.ctrl[i]))


def python_act_gain(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
    adr = m.actuator_actadr[i]
    return float(d.act[adr]) if adr >= 0 else 0.0


def _block(m: mujoco.MjModel) -> np.ndarray | None:
    try:
        numeric = m.numeric(NUMERIC_NAME)
    except KeyError:
        return None
    data = numeric.data
    if data.size < BLOCK_HEADER or data[0] != MAGIC:
        return None
    return data


def _stage(m: mujoco.MjModel, d: mujoco.MjData) -> int:
    h = m.opt.timestep
    if m.nuserdata < 1 or not h > 0:
        return 0
    s = math.floor((d.time - d.userdata[USERDATA_T0]) / (0.5 * h) + 0.5)
    return min(max(int(s), 0), 2)


def python_passive(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """mjrotor_passive of forces.c in Python: adds the force model to qfrc_passive."""
    blk = _block(m)
    if blk is None:
        return
    has_ground, ground_z = blk[2] != 0, float(blk[3])
    stage = _stage(m, d)
    at = BLOCK_HEADER
    for _ in range(int(blk[1])):
        v = blk[at : at + VEH_HEADER]
        n = int(v[V_NROTOR])
        rotors = blk[at + VEH_HEADER : at + VEH_HEADER + n * ROTOR_SIZE].reshape(n, ROTOR_SIZE)
        at += VEH_HEADER + n * ROTOR_SIZE
        qpos = d.qpos[int(v[V_QPOSADR]) : int(v[V_QPOSADR]) + 7]
        dof = int(v[V_DOFADR])
        qvel = d.qvel[dof : dof + 6]
        wb = qvel[3:6]
        flat = np.empty(9)
        q = qpos[3:7]
        mujoco.mju_quat2Mat(flat, q / np.linalg.norm(q))
        R = flat.reshape(3, 3)
        wind = np.zeros(3)
        wadr = int(v[V_WIND])
        if wadr > 0:
            wind = d.userdata[wadr + 3 * stage : wadr + 3 * stage + 3].copy()
            if v[V_SHEAR] != 0:
                z = qpos[2] - (ground_z if has_ground else 0.0)
                zmin = 0.01 * v[V_SHEAR_Z]
                wind *= (max(z, zmin) / v[V_SHEAR_Z]) ** v[V_SHEAR]
        va = R.T @ (qvel[0:3] - wind)
        mode, flags = int(v[V_MODE]), int(v[V_FLAGS])
        F, T, H = np.zeros(3), np.zeros(3), np.zeros(3)
        for i in range(n):
            r = rotors[i]
            aid = int(v[V_ACT0]) + i
            wdot = 0.0
            if mode == MODE_DIRECT:
                w2 = max(float(d.ctrl[aid]), 0.0)
                w = math.sqrt(w2)
            elif mode == MODE_OMEGA:
                a = float(d.act[m.actuator_actadr[aid]])
                w = max(a, 0.0)
                w2 = w * w
                wdot = motor_rate(m.actuator_dynprm[aid], a, float(d.ctrl[aid]))
            else:
                w2 = max(float(d.act[m.actuator_actadr[aid]]), 0.0)
                w = math.sqrt(w2)
            pos, ax, P, J = r[R_POS : R_POS + 3], r[R_AXIS : R_AXIS + 3], r[R_SPIN], r[R_J]
            if flags & F_GYRO:
                H -= P * J * w * ax
            if flags & F_REACTION:
                T += P * J * wdot * ax
            f, mflap = np.zeros(3), np.zeros(3)
            if flags & F_AERO:
                vi = va + np.cross(wb, pos)
                axial = float(vi @ ax)
                vp = vi - axial * ax
                f += -w * (r[R_KD] * vp + r[R_KZ] * axial * ax) + r[R_KH] * float(vp @ vp) * ax
                mflap = -r[R_KFLAP] * w * np.cross(vi, ax)
            if flags & F_GROUND and has_ground:
                radius = r[R_RADIUS]
                z = max(float(qpos[2] + R[2] @ pos - ground_z), 0.5 * radius)
                ratio = radius / (4.0 * z)
                f += r[R_B] * w2 * (1.0 / (1.0 - ratio * ratio) - 1.0) * ax
            F += f
            T += np.cross(pos, f) + mflap
        if flags & F_GYRO:
            T -= np.cross(wb, H)
        if flags & F_DRAG:
            speed = float(np.linalg.norm(va))
            F -= (v[V_CLIN : V_CLIN + 3] + speed * v[V_CQUAD : V_CQUAD + 3]) * va
            T -= v[V_CANG : V_CANG + 3] * wb
        d.qfrc_passive[dof : dof + 3] += R @ F
        d.qfrc_passive[dof + 3 : dof + 6] += T
