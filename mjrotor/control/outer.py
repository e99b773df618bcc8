"""The cascade's outer loops and the whole cascade for one vehicle, compiled: state and reference -> rotor commands.

Steps 1-4 of :mod:`mjrotor.control.position_cascade` (position -> velocity setpoint, velocity ->
acceleration and desired force, desired attitude, attitude error -> body-rate setpoint) and the
step to the torque, written in numba's nopython subset (:mod:`mjrotor.util.jit`) like the inner
loops of :mod:`mjrotor.control.inner` (steps 5-8), so that one text serves every caller: the
controller's one-vehicle call, its batch call (:func:`cascade_commands_batch`, vehicles on
numba's threads) and the closed loop flown inside the engine's compiled stepping
(:mod:`mjrotor.control.loop`). The numbers come from the controller's packed row
(:func:`mjrotor.control.inner.constants`).

Inputs of :func:`cascade_command`: the state ``s`` = [position (3), quaternion w x y z (4),
velocity (3), body rates (3)], the measured Omega ``oa`` (N) and the reference sample ``ref`` =
[p (3), v (3), a (3), yaw, yaw rate] (E-frame, SI; :class:`~mjrotor.control.reference.ReferenceSample`'s
order). Every operation is the one the controller has always used, in its order.
"""

from __future__ import annotations

import math

from ..util.jit import njit, njit_inline, njit_parallel, prange
from .inner import (
    C_ACC_DOWN,
    C_ACC_UP,
    C_ACC_XY,
    C_FLAGS,
    C_GRAVITY,
    C_LAW_ATT,
    C_LAW_XY,
    C_LAW_Z,
    C_MASS,
    C_TAN_TILT,
    C_VEL_GAIN_XY,
    C_VEL_GAIN_Z,
    CF_FULL,
    O_DEAD,
    rate_torque,
    rotor_commands,
    rotor_momentum,
)

EPS = 1e-12
LAW = 5  # a square-root law's constants: gain, linear, 2 a, linear / 2, cap (position_cascade.SqrtLaw)


@njit_inline
def sqrt_law(ctl, at, x):
    """sign(x) min(k |x| if |x| <= linear else sqrt(2 a (|x| - linear / 2)), cap), the law's constants at ``at``."""
    a = x if x >= 0.0 else -x
    v = ctl[at] * a if a <= ctl[at + 1] else math.sqrt(ctl[at + 2] * (a - ctl[at + 3]))
    if v > ctl[at + 4]:
        v = ctl[at + 4]
    return v if x >= 0.0 else -v


@njit_inline
def rotation(qw, qx, qy, qz):
    """R (body -> E-frame, row-major) from the quaternion (w, x, y, z)."""
    xx, yy, zz = qx * qx, qy * qy, qz * qz
    xy, xz, yz, wxq, wyq, wzq = qx * qy, qx * qz, qy * qz, qw * qx, qw * qy, qw * qz
    return (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wzq), 2.0 * (xz + wyq),
            2.0 * (xy + wzq), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wxq),
            2.0 * (xz - wyq), 2.0 * (yz + wxq), 1.0 - 2.0 * (xx + yy))  # fmt: skip


@njit_inline
def rate_setpoint(ctl, R00, R01, R02, R10, R11, R12, R20, R21, R22,
                  b1x, b1y, b1z, b2x, b2y, b2z, b3x, b3y, b3z, yaw_rate):
    """Step 4: the body-rate setpoint from the attitude R and the desired attitude R_d (columns
    b1, b2, b3): the rotation vector of M = R_d^T R through each axis's square-root law, plus the
    yaw-rate reference."""
    M00 = b1x * R00 + b1y * R10 + b1z * R20
    M01 = b1x * R01 + b1y * R11 + b1z * R21
    M02 = b1x * R02 + b1y * R12 + b1z * R22
    M10 = b2x * R00 + b2y * R10 + b2z * R20
    M11 = b2x * R01 + b2y * R11 + b2z * R21
    M12 = b2x * R02 + b2y * R12 + b2z * R22
    M20 = b3x * R00 + b3y * R10 + b3z * R20
    M21 = b3x * R01 + b3y * R11 + b3z * R21
    M22 = b3x * R02 + b3y * R12 + b3z * R22
    e0, e1, e2 = 0.5 * (M21 - M12), 0.5 * (M02 - M20), 0.5 * (M10 - M01)
    sn = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    ratio = math.atan2(sn, 0.5 * (M00 + M11 + M22 - 1.0)) / max(sn, EPS)
    if not sn > 1e-9:
        ratio = 1.0
    e0, e1, e2 = e0 * ratio, e1 * ratio, e2 * ratio
    w0 = yaw_rate * R20 - sqrt_law(ctl, C_LAW_ATT, e0)
    w1 = yaw_rate * R21 - sqrt_law(ctl, C_LAW_ATT + LAW, e1)
    w2 = yaw_rate * R22 - sqrt_law(ctl, C_LAW_ATT + 2 * LAW, e2)
    return w0, w1, w2


@njit
def cascade_command(ctl, s, oa, ref, u, out, work):
    """Steps 1-8 for one vehicle: the state ``s`` (13), the measured Omega ``oa`` (N) and the
    reference ``ref`` (11) -> the rotor commands ``out`` (N). ``u`` (6) receives the demand
    [Fx Fy Fz Tphi Ttheta Tpsi] (less what failed rotors still give), ``work``
    (:func:`~mjrotor.control.inner.work_size`) Omega_des of the active rotors first."""
    m, g = ctl[C_MASS], ctl[C_GRAVITY]
    px, py, pz, qw, qx, qy, qz = s[0], s[1], s[2], s[3], s[4], s[5], s[6]
    vx, vy, vz, wx, wy, wz = s[7], s[8], s[9], s[10], s[11], s[12]
    hx, hy, hz = rotor_momentum(ctl, oa)  # the rotors' angular momentum
    yaw = ref[9]
    cy, sy = math.cos(yaw), math.sin(yaw)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = rotation(qw, qx, qy, qz)
    # 1. position -> velocity setpoint (square-root law, horizontal and vertical)
    ex, ey, ez = ref[0] - px, ref[1] - py, ref[2] - pz
    d = math.sqrt(ex * ex + ey * ey)
    spd = sqrt_law(ctl, C_LAW_XY, d) / max(d, EPS)
    # 2. velocity -> acceleration setpoint -> desired force
    kvxy = ctl[C_VEL_GAIN_XY]
    asx = ref[6] + kvxy * (ref[3] + spd * ex - vx)
    asy = ref[7] + kvxy * (ref[4] + spd * ey - vy)
    asz = min(max(ref[8] + ctl[C_VEL_GAIN_Z] * (ref[5] + sqrt_law(ctl, C_LAW_Z, ez) - vz), -ctl[C_ACC_DOWN]),
              ctl[C_ACC_UP])
    scale = min(ctl[C_ACC_XY] / max(math.sqrt(asx * asx + asy * asy), EPS), 1.0)
    fz = m * (asz + g)
    fx, fy = m * asx * scale, m * asy * scale
    scale = min(ctl[C_TAN_TILT] * fz / max(math.sqrt(fx * fx + fy * fy), EPS), 1.0)
    fx, fy = fx * scale, fy * scale
    # 3. desired attitude: b3 along f, b1 towards the reference heading
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    b3x, b3y, b3z = fx / fn, fy / fn, fz / fn
    c2x, c2y, c2z = -b3z * sy, b3z * cy, b3x * sy - b3y * cy  # b3 x (cos yaw, sin yaw, 0)
    n2 = math.sqrt(c2x * c2x + c2y * c2y + c2z * c2z)
    b2x, b2y, b2z = c2x / n2, c2y / n2, c2z / n2
    b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x
    # 4. attitude error -> body-rate setpoint
    w0, w1, w2 = rate_setpoint(ctl, R00, R01, R02, R10, R11, R12, R20, R21, R22,
                               b1x, b1y, b1z, b2x, b2y, b2z, b3x, b3y, b3z, ref[10])
    # 5. rate error -> torque
    tx, ty, tz = rate_torque(ctl, wx, wy, wz, w0, w1, w2, hx, hy, hz)
    if (int(ctl[C_FLAGS]) & CF_FULL) != 0:  # a fully actuated frame also gets the lateral body forces
        u[0], u[1] = fx * R00 + fy * R10 + fz * R20, fx * R01 + fy * R11 + fz * R21
    else:
        u[0], u[1] = 0.0, 0.0
    u[2], u[3], u[4], u[5] = fx * R02 + fy * R12 + fz * R22, tx, ty, tz
    at = int(ctl[O_DEAD])
    for _ in range(int(ctl[at])):  # a failed rotor still spins down: its thrust is not the allocation's
        i = int(ctl[at + 1])
        o = oa[i] if oa[i] > 0.0 else 0.0
        for k in range(6):
            u[k] = u[k] - ctl[at + 2 + k] * o
        at += 7
    # 6-8. allocation, motor-lag lead, yaw-reaction feedforward
    rotor_commands(ctl, u, oa, out, work)


@njit_parallel
def cascade_commands_batch(ctl, s, oa, ref, u, out, work):
    """:func:`cascade_command` for B vehicles on numba's threads: s (B, 13), oa (B, N), ref (B, 11)
    -> out (B, N); u (B, 6) and work (B, work_size) per vehicle."""
    for b in prange(s.shape[0]):
        cascade_command(ctl, s[b], oa[b], ref[b], u[b], out[b], work[b])


@njit
def attitude_rates_batch(ctl, q, rd, yaw_rate, out):
    """Step 4 alone for B vehicles: quaternions q (B, 4) and desired attitudes rd (B, 3, 3) (body ->
    E-frame), yaw-rate references (B,) -> body-rate setpoints ``out`` (B, 3)."""
    for b in range(q.shape[0]):
        R00, R01, R02, R10, R11, R12, R20, R21, R22 = rotation(q[b, 0], q[b, 1], q[b, 2], q[b, 3])
        w0, w1, w2 = rate_setpoint(ctl, R00, R01, R02, R10, R11, R12, R20, R21, R22,
                                   rd[b, 0, 0], rd[b, 1, 0], rd[b, 2, 0], rd[b, 0, 1], rd[b, 1, 1], rd[b, 2, 1],
                                   rd[b, 0, 2], rd[b, 1, 2], rd[b, 2, 2], yaw_rate[b])
        out[b, 0], out[b, 1], out[b, 2] = w0, w1, w2
