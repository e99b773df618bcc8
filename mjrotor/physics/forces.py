"""mjrotor's force model for MuJoCo: MuJoCo's physics callbacks, compiled by numba into C functions.

MuJoCo integrates the rigid body, the rotor speeds (actuator ``act``) and the thrust and yaw drag
of Gamma_B (actuator ``gear`` = CAS column). What depends on the state beyond that is evaluated
here, where MuJoCo evaluates the dynamics -- at every stage of RK4 -- so that RK4 keeps its order:

* ``act_dyn`` (actuators with dyntype="user"): the motor model on w, d w/dt = (w_c - w) / tau with
  tau = tau_up spinning up and tau_down spinning down, idle speed w_min, w_max, an optional slew
  limit; a command < 0 switches the motor off and the rotor free-wheels against its own drag,
  d w/dt = -(d / J) w |w|;
* ``act_gain`` (gaintype="user"): gain = w, so the actuator force is w^2 and qfrc_actuator =
  Gamma_B column * w^2 (gear = CAS column, eq. 16);
* ``passive``, per vehicle, added to qfrc_passive: the rotors' gyroscopic torque, eq. (10) for any
  axis, tau = -omega^B x sum_i J_i s_i w_i a_i with s_i = -P_i; the reaction torque of a rotor spun
  up or down by its motor, + P_i J_i w_dot_i a_i; rotor aerodynamics from each hub's air-relative
  velocity v_i = R^T (xi_dot - w) + omega^B x r_i: rotor drag H_i = -w_i diag(k_d, k_d, k_z) v_i in
  the rotor's frame (k_z: induced-inflow thrust loss), translational lift k_h |v_i,perp|^2 along the
  axis and the blade-flapping moment -k_flap w_i (v_i x a_i) (RotorPy's names and units); ground
  effect (Cheeseman-Bennett) T/T_inf = 1 / (1 - (R/4z)^2), z the hub's height above the ground,
  bounded at z = R/2 (factor 4/3); body drag against the air -(c_lin + |v_a| c_D) v_a and
  -c_ang omega^B (body frame); the wind at the RK4 stage time, scaled by height with the shear law.

The parameters live in the model (the custom numeric ``mjrotor`` that
:func:`mjrotor.physics.forcemodel.parameter_block` writes, each rotor actuator's ``dynprm``); the
wind at the three RK4 stage times of the current step lives in each MjData's ``userdata``. The
functions read mjModel and mjData at byte offsets found at run time (:mod:`mjrotor.physics.mjstruct`)
and are pure functions of (model, data): C function pointers that the engine's stepping and
``mujoco.rollout`` run on their threads. The offsets and the layout constants are the closure of
:func:`_compile`, so that numba's disk cache keys the machine code on them (a cached copy built
for another MuJoCo's struct layout, or another parameter layout, is never loaded). Models without
mjrotor's parameters are left alone.

The callbacks are global to the process: installing them is refused if another library has
installed its own (mjrotor would silently replace them otherwise).
"""

from __future__ import annotations

import math
import threading

import mujoco
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ..util import jit
from . import forcemodel as fm
from .mjstruct import data_offsets, model_offsets

DATA_FIELDS = ("time", "qpos", "qvel", "act", "ctrl", "userdata", "qfrc_passive")
MODEL_FIELDS = ("nnumeric", "nuserdata", "opt.timestep", "names", "name_numericadr", "numeric_adr", "numeric_size",
                "numeric_data", "actuator_dynprm", "actuator_actadr")
PASSIVE = types.void(types.voidptr, types.voidptr)  # mjfGeneric: void (const mjModel*, mjData*)
# mjfAct: mjtNum (const mjModel*, const mjData*, int id)
ACTUATOR = types.float64(types.voidptr, types.voidptr, types.int32)


# --- memory access: a pointer argument as an address, an address as a typed C pointer ----------------
@intrinsic
def _address(typingctx, pointer):
    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], ir.IntType(64))

    return types.int64(types.voidptr), codegen


def _pointer_intrinsic(element: types.Type, llvm_type: ir.Type):
    @intrinsic
    def typed_pointer(typingctx, address):
        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], llvm_type.as_pointer())

        return types.CPointer(element)(types.int64), codegen

    return typed_pointer


_doubles = _pointer_intrinsic(types.float64, ir.DoubleType())
_ints = _pointer_intrinsic(types.int32, ir.IntType(32))
_words = _pointer_intrinsic(types.int64, ir.IntType(64))
_chars = _pointer_intrinsic(types.uint8, ir.IntType(8))


@jit.njit_inline
def _pointer(base: int, offset: int) -> int:
    """The pointer stored at ``base + offset`` (a struct's pointer field), as an address."""
    return _words(base + offset)[0]


# --- the model's terms that need no struct access --------------------------------------------------
@jit.njit_inline
def motor_rate(tau_up: float, tau_down: float, slew: float, omega_min: float, omega_max: float,
               drag_per_inertia: float, omega: float, ctrl: float) -> float:
    """d w / dt of the motor model on w (``ctrl`` = w_c^2; 0 brakes the motor to a stop with
    tau_down; < 0 switches it off: the rotor free-wheels, d w/dt = -(d / J) w |w|, or stops with
    tau_down when the rotor has no inertia)."""
    if ctrl < 0:
        if drag_per_inertia > 0:
            return -drag_per_inertia * omega * (omega if omega > 0 else -omega)
        return -omega / tau_down
    wc = math.sqrt(ctrl) if ctrl > 0 else 0.0
    if wc > 0 and wc < omega_min:
        wc = omega_min
    if wc > omega_max:
        wc = omega_max
    tau = tau_up if wc >= omega else tau_down
    rate = (wc - omega) / tau
    if slew > 0:
        if rate > slew:
            rate = slew
        if rate < -slew:
            rate = -slew
    return rate


@jit.njit_inline
def quat_to_matrix(w: float, x: float, y: float, z: float):
    """R (row-major 9-tuple) of a quaternion w, x, y, z, normalised on the way (eq. 5's R)."""
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n if n > 0 else 0.0
    return (1.0 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y),
            s * (x * y + w * z), 1.0 - s * (x * x + z * z), s * (y * z - w * x),
            s * (x * z - w * y), s * (y * z + w * x), 1.0 - s * (x * x + y * y))


@jit.njit_inline
def cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


def _compile(data: tuple[int, ...], model: tuple[int, ...]):
    """The three callbacks for struct offsets ``data`` (DATA_FIELDS) and ``model`` (MODEL_FIELDS)."""
    D_TIME, D_QPOS, D_QVEL, D_ACT, D_CTRL, D_USERDATA, D_QFRC_PASSIVE = data
    (M_NNUMERIC, M_NUSERDATA, M_TIMESTEP, M_NAMES, M_NAME_NUMERICADR, M_NUMERIC_ADR, M_NUMERIC_SIZE,
     M_NUMERIC_DATA, M_DYNPRM, M_ACTADR) = model
    # every number the callbacks read besides their own text, as closure cells (numba's cache key)
    NDYN = int(mujoco.mjNDYN)
    NAME = tuple(fm.NUMERIC_NAME.encode()) + (0,)  # compared with strcmp's semantics
    MAGIC, BLOCK_HEADER, VEH_HEADER, ROTOR_SIZE = fm.MAGIC, fm.BLOCK_HEADER, fm.VEH_HEADER, fm.ROTOR_SIZE
    USERDATA_T0 = fm.USERDATA_T0
    V_QPOSADR, V_DOFADR, V_NROTOR, V_ACT0, V_WIND, V_MODE = (fm.V_QPOSADR, fm.V_DOFADR, fm.V_NROTOR, fm.V_ACT0,
                                                             fm.V_WIND, fm.V_MODE)
    V_CLIN, V_CANG, V_CQUAD, V_FLAGS, V_SHEAR, V_SHEAR_Z = (fm.V_CLIN, fm.V_CANG, fm.V_CQUAD, fm.V_FLAGS,
                                                            fm.V_SHEAR, fm.V_SHEAR_Z)
    R_POS, R_AXIS, R_SPIN, R_J, R_B = fm.R_POS, fm.R_AXIS, fm.R_SPIN, fm.R_J, fm.R_B
    R_KD, R_KZ, R_KH, R_KFLAP, R_RADIUS = fm.R_KD, fm.R_KZ, fm.R_KH, fm.R_KFLAP, fm.R_RADIUS
    MODE_DIRECT, MODE_OMEGA = fm.MODE_DIRECT, fm.MODE_OMEGA
    F_GYRO, F_REACTION, F_AERO, F_GROUND, F_DRAG = fm.F_GYRO, fm.F_REACTION, fm.F_AERO, fm.F_GROUND, fm.F_DRAG
    P_TAU_UP, P_TAU_DOWN, P_SLEW, P_OMEGA_MIN = fm.M_TAU_UP, fm.M_TAU_DOWN, fm.M_SLEW, fm.M_OMEGA_MIN
    P_OMEGA_MAX, P_DRAG_PER_J, P_MAGIC = fm.M_OMEGA_MAX, fm.M_DRAG_PER_J, fm.MOTOR_PRM_MAGIC

    @jit.cfunc(ACTUATOR)
    def act_dyn(m_ptr, d_ptr, i):
        m, d = _address(m_ptr), _address(d_ptr)
        prm = _doubles(_pointer(m, M_DYNPRM) + 8 * i * NDYN)
        if prm[P_MAGIC] != MAGIC:
            return 0.0
        omega = _doubles(_pointer(d, D_ACT))[_ints(_pointer(m, M_ACTADR))[i]]
        return motor_rate(prm[P_TAU_UP], prm[P_TAU_DOWN], prm[P_SLEW], prm[P_OMEGA_MIN], prm[P_OMEGA_MAX],
                          prm[P_DRAG_PER_J], omega, _doubles(_pointer(d, D_CTRL))[i])

    @jit.cfunc(ACTUATOR)
    def act_gain(m_ptr, d_ptr, i):
        m, d = _address(m_ptr), _address(d_ptr)
        adr = _ints(_pointer(m, M_ACTADR))[i]
        return _doubles(_pointer(d, D_ACT))[adr] if adr >= 0 else 0.0

    @jit.cfunc(PASSIVE)
    def passive(m_ptr, d_ptr):
        m, d = _address(m_ptr), _address(d_ptr)
        # the parameter block: the first numeric named ``mjrotor`` (strcmp), if it has the magic
        at = 0
        names = _chars(_pointer(m, M_NAMES))
        name_adr = _ints(_pointer(m, M_NAME_NUMERICADR))
        for k in range(_ints(m + M_NNUMERIC)[0]):
            same = True
            for j in range(len(NAME)):
                if names[name_adr[k] + j] != NAME[j]:
                    same = False
                    break
            if same:
                here = _pointer(m, M_NUMERIC_DATA) + 8 * _ints(_pointer(m, M_NUMERIC_ADR))[k]
                if _ints(_pointer(m, M_NUMERIC_SIZE))[k] >= BLOCK_HEADER and _doubles(here)[0] == MAGIC:
                    at = here
                break
        if at == 0:
            return
        blk = _doubles(at)
        nveh = int(blk[1])
        has_ground = blk[2] != 0
        ground_z = blk[3]
        # the RK4 stage, 0, 1, 2: the step's start, middle and end, from the step start time in userdata[0]
        stage = 0
        h = _doubles(m + M_TIMESTEP)[0]
        if _ints(m + M_NUSERDATA)[0] >= 1 and h > 0:
            s = math.floor((_doubles(d + D_TIME)[0] - _doubles(_pointer(d, D_USERDATA))[USERDATA_T0]) / (0.5 * h)
                           + 0.5)
            stage = 2 if s > 2 else (int(s) if s >= 0 else 0)
        qpos_all, qvel_all = _doubles(_pointer(d, D_QPOS)), _doubles(_pointer(d, D_QVEL))
        act, ctrl = _doubles(_pointer(d, D_ACT)), _doubles(_pointer(d, D_CTRL))
        userdata, out = _doubles(_pointer(d, D_USERDATA)), _doubles(_pointer(d, D_QFRC_PASSIVE))
        actadr = _ints(_pointer(m, M_ACTADR))
        v0 = BLOCK_HEADER
        for _ in range(nveh):
            v = _doubles(at + 8 * v0)
            nrot, act0, wadr = int(v[V_NROTOR]), int(v[V_ACT0]), int(v[V_WIND])
            mode, flags = int(v[V_MODE]), int(v[V_FLAGS])
            qadr, dof = int(v[V_QPOSADR]), int(v[V_DOFADR])
            qz = qpos_all[qadr + 2]
            vx, vy, vz = qvel_all[dof], qvel_all[dof + 1], qvel_all[dof + 2]
            wbx, wby, wbz = qvel_all[dof + 3], qvel_all[dof + 4], qvel_all[dof + 5]  # omega^B
            R0, R1, R2, R3, R4, R5, R6, R7, R8 = quat_to_matrix(qpos_all[qadr + 3], qpos_all[qadr + 4],
                                                                qpos_all[qadr + 5], qpos_all[qadr + 6])
            # the air's velocity at the vehicle (E-frame), shear scaled by height
            wx = wy = wz = 0.0
            if wadr > 0:
                w = wadr + 3 * stage
                scale = 1.0
                if v[V_SHEAR] != 0:
                    z = qz - (ground_z if has_ground else 0.0)
                    zmin = 0.01 * v[V_SHEAR_Z]
                    scale = ((z if z > zmin else zmin) / v[V_SHEAR_Z]) ** v[V_SHEAR]
                wx, wy, wz = scale * userdata[w], scale * userdata[w + 1], scale * userdata[w + 2]
            rx, ry, rz = vx - wx, vy - wy, vz - wz
            # the air-relative velocity of the COG, body frame: R^T (xi_dot - w)
            vax = R0 * rx + R3 * ry + R6 * rz
            vay = R1 * rx + R4 * ry + R7 * rz
            vaz = R2 * rx + R5 * ry + R8 * rz
            Fx = Fy = Fz = Tx = Ty = Tz = Hx = Hy = Hz = 0.0
            r0 = v0 + VEH_HEADER
            for i in range(nrot):
                r = _doubles(at + 8 * (r0 + i * ROTOR_SIZE))
                aid = act0 + i
                wdot = 0.0
                if mode == MODE_DIRECT:
                    w2 = ctrl[aid] if ctrl[aid] > 0 else 0.0
                    om = math.sqrt(w2)
                elif mode == MODE_OMEGA:
                    a = act[actadr[aid]]
                    om = a if a > 0 else 0.0
                    w2 = om * om
                    prm = _doubles(_pointer(m, M_DYNPRM) + 8 * aid * NDYN)
                    wdot = motor_rate(prm[P_TAU_UP], prm[P_TAU_DOWN], prm[P_SLEW], prm[P_OMEGA_MIN],
                                      prm[P_OMEGA_MAX], prm[P_DRAG_PER_J], a, ctrl[aid])
                else:
                    a = act[actadr[aid]]
                    w2 = a if a > 0 else 0.0
                    om = math.sqrt(w2)
                px, py, pz = r[R_POS], r[R_POS + 1], r[R_POS + 2]
                ax, ay, az = r[R_AXIS], r[R_AXIS + 1], r[R_AXIS + 2]
                P, J = r[R_SPIN], r[R_J]
                if flags & F_GYRO:  # angular momentum of the rotor, J s w a with s = -P (eq. 10)
                    Hx -= P * J * om * ax
                    Hy -= P * J * om * ay
                    Hz -= P * J * om * az
                if flags & F_REACTION:  # reaction of the torque that spins the rotor up: +P J w_dot a
                    Tx += P * J * wdot * ax
                    Ty += P * J * wdot * ay
                    Tz += P * J * wdot * az
                fx = fy = fz = mx = my = mz = 0.0
                if flags & F_AERO:
                    sx, sy, sz = cross(wbx, wby, wbz, px, py, pz)  # hub velocity v_i = v_a + omega^B x r_i
                    vix, viy, viz = vax + sx, vay + sy, vaz + sz
                    axial = vix * ax + viy * ay + viz * az
                    vpx, vpy, vpz = vix - axial * ax, viy - axial * ay, viz - axial * az
                    vp2 = vpx * vpx + vpy * vpy + vpz * vpz
                    kd, kz, kh, kflap = r[R_KD], r[R_KZ], r[R_KH], r[R_KFLAP]
                    # H = -w diag(k_d, k_d, k_z) v (rotor frame); lift k_h |v_perp|^2 along the axis
                    fx += -om * (kd * vpx + kz * axial * ax) + kh * vp2 * ax
                    fy += -om * (kd * vpy + kz * axial * ay) + kh * vp2 * ay
                    fz += -om * (kd * vpz + kz * axial * az) + kh * vp2 * az
                    cx, cy, cz = cross(vix, viy, viz, ax, ay, az)  # flapping moment -k_flap w (v_i x a_i)
                    mx, my, mz = -kflap * om * cx, -kflap * om * cy, -kflap * om * cz
                if flags & F_GROUND and has_ground:  # Cheeseman-Bennett T/T_inf = 1/(1 - (R/4z)^2)
                    radius = r[R_RADIUS]
                    z = qz + R6 * px + R7 * py + R8 * pz - ground_z
                    zmin = 0.5 * radius  # bounded: at most 4/3 at z <= R/2
                    if z < zmin:
                        z = zmin
                    ratio = radius / (4.0 * z)
                    extra = r[R_B] * w2 * (1.0 / (1.0 - ratio * ratio) - 1.0)
                    fx += extra * ax
                    fy += extra * ay
                    fz += extra * az
                qx, qy, qz_ = cross(px, py, pz, fx, fy, fz)
                Fx += fx
                Fy += fy
                Fz += fz
                Tx += qx + mx
                Ty += qy + my
                Tz += qz_ + mz
            if flags & F_GYRO:  # tau = -omega^B x H (eq. 10)
                gx, gy, gz = cross(wbx, wby, wbz, Hx, Hy, Hz)
                Tx -= gx
                Ty -= gy
                Tz -= gz
            if flags & F_DRAG:
                speed = math.sqrt(vax * vax + vay * vay + vaz * vaz)
                Fx -= (v[V_CLIN] + speed * v[V_CQUAD]) * vax
                Fy -= (v[V_CLIN + 1] + speed * v[V_CQUAD + 1]) * vay
                Fz -= (v[V_CLIN + 2] + speed * v[V_CQUAD + 2]) * vaz
                Tx -= v[V_CANG] * wbx
                Ty -= v[V_CANG + 1] * wby
                Tz -= v[V_CANG + 2] * wbz
            out[dof] += R0 * Fx + R1 * Fy + R2 * Fz
            out[dof + 1] += R3 * Fx + R4 * Fy + R5 * Fz
            out[dof + 2] += R6 * Fx + R7 * Fy + R8 * Fz
            out[dof + 3] += Tx
            out[dof + 4] += Ty
            out[dof + 5] += Tz
            v0 = r0 + nrot * ROTOR_SIZE

    return passive, act_dyn, act_gain


_lock = threading.Lock()
_installed: tuple | None = None  # the compiled callbacks, alive while installed


def compiled() -> tuple:
    """The compiled callbacks (passive, act_dyn, act_gain) for this process's MuJoCo: compiled
    on first use (announced on stderr), loaded from numba's disk cache afterwards."""
    return _compile(data_offsets(*DATA_FIELDS), model_offsets(*MODEL_FIELDS))


def _check_free(getter, ours) -> None:
    current = getter()
    if current is not None and all(current is not o and current != o for o in ours):
        raise RuntimeError(
            "another MuJoCo physics callback is installed in this process; mjrotor's force model would replace it"
        )


def install() -> None:
    """Install the force model's callbacks (once per process; compiled, or loaded from the cache, then)."""
    global _installed
    if _installed is not None:
        return
    with _lock:
        if _installed is not None:
            return
        funcs = compiled()
        pointers = tuple(f.ctypes for f in funcs)
        for getter in (mujoco.get_mjcb_passive, mujoco.get_mjcb_act_dyn, mujoco.get_mjcb_act_gain):
            _check_free(getter, pointers)
        mujoco.set_mjcb_passive(pointers[0])
        mujoco.set_mjcb_act_dyn(pointers[1])
        mujoco.set_mjcb_act_gain(pointers[2])
        _installed = (funcs, pointers)


def uninstall() -> None:
    """Remove mjrotor's callbacks (tests; a process that hands MuJoCo to other code)."""
    global _installed
    with _lock:
        mujoco.set_mjcb_passive(None)
        mujoco.set_mjcb_act_dyn(None)
        mujoco.set_mjcb_act_gain(None)
        _installed = None
