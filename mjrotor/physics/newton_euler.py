"""The analytic model's equations, written once: the derivative and its integrators (eqs. 1-11).

This is the text :class:`mjrotor.physics.analytic.AnalyticModel` integrates and the learning
environments' fast engine (:mod:`mjrotor.envs`) runs: module-level functions of scalars,
loops and indexing only, so that numba compiles them (:mod:`mjrotor.util.jit`; cached machine
code) and plain Python runs them unchanged on floats and lists when numba is absent.

Parameters travel as one flat row of floats per vehicle (:func:`mjrotor.physics.analytic.parameter_row`
writes it): a header (``P_*``) and one block of ``ROTOR`` entries per rotor (``K_*``), so that
each vehicle of a batch can have its own mass, inertia, b, d and motor constants.

Two state representations share the forces (:func:`wrench`: rotors, air, drag):

* Euler angles (the paper's; the cross-check oracle): y = [xi(3) eta(3) v^B(3) omega^B(3) rotor(N)],
  kinematics eqs. (1) and (6), dynamics (7)-(8) in the body frame; classical RK4 or explicit Euler
  (:func:`rk4_euler_angles`, :func:`euler_euler_angles`). It is singular at |theta| = 90 deg.
* quaternion (the environments'): y = [xi(3) q(4, w x y z) xi_dot(3, E-frame) omega^B(3) rotor(N)],
  Newton's law in the E-frame and Euler's in the body frame, q_dot = q (0, omega^B) / 2; classical
  RK4 on all components, the quaternion normalised after each step (:func:`rk4_quaternion`: agrees
  with MuJoCo's RK4 to ~2e-11 m over 2 s at 2 ms, where the Euler-angle form is ~1e-9 m away), or
  MuJoCo's own semi-implicit Euler (:func:`semi_implicit_euler_quaternion`). No singularity at any
  attitude. (RK4 on the tangent space, q0 * exp(h sum_j b_j omega_j / 2), was tried: second order
  in the orientation, 7e-6 m from MuJoCo at 2 ms.)

Rotor states: w_i (motor on w: spin-up/down constants, idle speed, slew limit, free-wheeling
when off), Omega_i = w_i^2 (the paper's lag on w^2), or none (the command acts at once).
"""

from __future__ import annotations

import math

import numpy as np

from ..util.jit import njit, njit_inline, njit_parallel, prange

# --- a vehicle's parameter row: the header -----------------------------------------------------
P_MASS = 0  # kg
P_GRAVITY = 1  # m/s^2
P_INERTIA = 2  # 9: I, kg m^2, row-major
P_INVERSE_INERTIA = 11  # 9: I^-1, row-major
P_N_ROTORS = 20
P_ROTOR_STATE = 21  # STATE_*
P_FLAGS = 22  # F_* bits of the terms that are on
P_GROUND = 23  # m, height of the ground plane (ground effect, shear)
P_DRAG_LINEAR = 24  # 3: N s/m, body frame
P_DRAG_ANGULAR = 27  # 3: N m s/rad
P_DRAG_QUADRATIC = 30  # 3: c_Dx, c_Dy, c_Dz, N s^2/m^2
P_SHEAR_EXPONENT = 33  # power-law wind shear (0: uniform)
P_SHEAR_HEIGHT = 34  # m, the height at which the wind is given
P_MIN_COS_THETA = 35  # the Euler-angle representation refuses |cos theta| below this
HEADER = 36
# --- then per rotor i, at HEADER + i * ROTOR ------------------------------------------------------
K_GAMMA = 0  # 6: the CAS column of Gamma_B (eq. 16): thrust and torque per Omega_i
K_POSITION = 6  # 3: r_i, m, body frame
K_FRAME = 9  # 9: the rotor frame's e_x, e_y, e_z (body frame), e_z along the axis
K_AXIS = 18  # 3: a_i, unit thrust axis
K_SPIN = 21  # P_i, +1 CW seen from above
K_J = 22  # J_i, rotor inertia, kg m^2
K_D = 23  # d_i, N m s^2 (free-wheeling drag of a motor switched off)
K_KD = 24  # rotor drag, N s^2/m
K_KZ = 25  # induced-inflow drag, N s^2/m
K_KH = 26  # translational lift, N s^2/m^2
K_KFLAP = 27  # flapping moment, N m s^2/m
K_RADIUS = 28  # propeller radius, m (ground effect)
K_B = 29  # b_i, N s^2 (ground effect)
K_OMEGA_MIN = 30  # rad/s, idle speed
K_OMEGA_MAX = 31  # rad/s
K_TAU_UP = 32  # s, spin-up time constant (motor on w)
K_TAU_DOWN = 33  # s, spin-down time constant
K_SLEW = 34  # rad/s^2, 0: no limit
K_TAU = 35  # s, the paper's lag on w^2 (0: none)
ROTOR = 36

STATE_NONE, STATE_OMEGA, STATE_OMEGA2 = 0, 1, 2
F_GYRO, F_REACTION, F_AERO, F_GROUND, F_DRAG = 1, 2, 4, 8, 16

EULER_STATE = 12  # xi, eta, v^B, omega^B before the rotors
QUAT_STATE = 13  # xi, q, xi_dot, omega^B before the rotors
TANGENT = 12  # the quaternion representation's derivative: xi_dot, omega^B, accelerations, then rotors

OK, SINGULAR = 0, 1  # what a derivative returns


@njit_inline
def motor_rate(w, cmd, prm, k):
    """d w/dt of rotor k's motor on w (``cmd`` = w_c^2; 0 brakes the motor to a stop): first order
    toward the command with the spin-up or spin-down constant, idle speed, w_max, slew limit; below
    0 the motor is off and the rotor free-wheels against its drag, d w/dt = -(d/J) w |w|, or decays
    with tau_down without rotor inertia."""
    if cmd < 0.0:
        J = prm[k + K_J]
        if J > 0.0:
            return -(prm[k + K_D] / J) * w * abs(w)
        return -w / prm[k + K_TAU_DOWN]
    wc = math.sqrt(cmd)
    wmin = prm[k + K_OMEGA_MIN]
    if wmin > 0.0 and 0.0 < wc < wmin:
        wc = wmin
    wc = min(wc, prm[k + K_OMEGA_MAX])
    tau = prm[k + K_TAU_UP] if wc >= w else prm[k + K_TAU_DOWN]  # a select, not a branch
    rate = (wc - w) / tau
    slew = prm[k + K_SLEW]
    if slew > 0.0:
        rate = min(max(rate, -slew), slew)
    return rate


@njit_inline
def wrench(y, rot0, pz, R, vb, wb, cmd, wind, prm, out, out0):
    """Body-frame force and torque (fx, fy, fz, tx, ty, tz) of eq. (9) less gravity and the
    disturbance: u_B = Gamma_B Omega (11), rotor aerodynamics and ground effect in each rotor's
    frame, the gyroscopic torque (10) and the motors' reaction, body drag against the air. Writes
    the rotor states' rates into ``out[out0 + i]``. ``y[rot0 + i]`` are the rotor states, ``pz``
    the height, ``R`` = (r00 .. r22) body -> E-frame, ``vb`` and ``wb`` v^B and omega^B, ``wind``
    the E-frame wind at this stage."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    u, v, w = vb
    p, q, r = wb
    n = int(prm[P_N_ROTORS])
    state = int(prm[P_ROTOR_STATE])
    flags = int(prm[P_FLAGS])
    gyro = (flags & F_GYRO) != 0
    reaction = (flags & F_REACTION) != 0
    aero = (flags & F_AERO) != 0
    ground = (flags & F_GROUND) != 0
    # the air: body-frame air-relative velocity of the COG, v_a = v^B - R^T w
    wx, wy, wz = wind[0], wind[1], wind[2]
    alpha = prm[P_SHEAR_EXPONENT]
    if alpha != 0.0:  # power-law shear: the wind given at the reference height, scaled by (z / z_ref)^alpha
        zref = prm[P_SHEAR_HEIGHT]
        height = max(pz - prm[P_GROUND], 0.01 * zref)
        scale = (height / zref) ** alpha
        wx, wy, wz = scale * wx, scale * wy, scale * wz
    ax_ = u - (r00 * wx + r10 * wy + r20 * wz)
    ay_ = v - (r01 * wx + r11 * wy + r21 * wz)
    az_ = w - (r02 * wx + r12 * wy + r22 * wz)
    fx = fy = fz = tx = ty = tz = 0.0
    hx = hy = hz = 0.0  # the rotors' angular momentum h = sum_i J_i s_i w_i a_i, s_i = -P_i
    for i in range(n):
        k = HEADER + i * ROTOR
        x = y[rot0 + i]
        c = cmd[i]
        if state == STATE_OMEGA:
            om = max(x, 0.0)
            om2 = om * om
            rate = motor_rate(x, c, prm, k)
        elif state == STATE_OMEGA2:
            om2 = max(x, 0.0)
            om = math.sqrt(om2)
            tau = prm[k + K_TAU]
            rate = (c - x) / tau if tau > 0.0 else 0.0
        else:
            om2 = max(c, 0.0)
            om = math.sqrt(om2)
            rate = 0.0
        out[out0 + i] = rate
        # u_B = Gamma_B Omega (eq. 11)
        fx += prm[k + K_GAMMA] * om2
        fy += prm[k + K_GAMMA + 1] * om2
        fz += prm[k + K_GAMMA + 2] * om2
        tx += prm[k + K_GAMMA + 3] * om2
        ty += prm[k + K_GAMMA + 4] * om2
        tz += prm[k + K_GAMMA + 5] * om2
        rx, ry, rz = prm[k + K_POSITION], prm[k + K_POSITION + 1], prm[k + K_POSITION + 2]
        if aero or ground:
            f = k + K_FRAME
            exx, exy, exz = prm[f], prm[f + 1], prm[f + 2]
            eyx, eyy, eyz = prm[f + 3], prm[f + 4], prm[f + 5]
            ezx, ezy, ezz = prm[f + 6], prm[f + 7], prm[f + 8]
            gx = gy = gz = 0.0  # force on the hub in the rotor frame
            lx = ly = 0.0  # moment in the rotor frame
            if aero:
                # hub velocity in the body frame, then in the rotor frame
                hvx, hvy, hvz = ax_ + (q * rz - r * ry), ay_ + (r * rx - p * rz), az_ + (p * ry - q * rx)
                vx = exx * hvx + exy * hvy + exz * hvz
                vy = eyx * hvx + eyy * hvy + eyz * hvz
                vz = ezx * hvx + ezy * hvy + ezz * hvz
                kd = prm[k + K_KD]
                gx, gy = -om * kd * vx, -om * kd * vy
                gz = -om * prm[k + K_KZ] * vz + prm[k + K_KH] * (vx * vx + vy * vy)
                # flapping: -k_flap w (v x e_z) = -k_flap w (v_y, -v_x, 0) in the rotor frame
                kflap = prm[k + K_KFLAP]
                lx, ly = -kflap * om * vy, kflap * om * vx
            if ground:  # Cheeseman-Bennett T/T_inf = 1/(1 - (R/4z)^2), bounded at z = R/2
                radius = prm[k + K_RADIUS]
                hub_z = max(pz + r20 * rx + r21 * ry + r22 * rz - prm[P_GROUND], 0.5 * radius)
                ratio = radius / (4.0 * hub_z)
                gz = gz + prm[k + K_B] * om2 * (1.0 / (1.0 - ratio * ratio) - 1.0)
            # back to the body frame
            Fx = exx * gx + eyx * gy + ezx * gz
            Fy = exy * gx + eyy * gy + ezy * gz
            Fz = exz * gx + eyz * gy + ezz * gz
            fx, fy, fz = fx + Fx, fy + Fy, fz + Fz
            tx += (ry * Fz - rz * Fy) + exx * lx + eyx * ly
            ty += (rz * Fx - rx * Fz) + exy * lx + eyy * ly
            tz += (rx * Fy - ry * Fx) + exz * lx + eyz * ly
        if gyro or reaction:
            a0, a1, a2 = prm[k + K_AXIS], prm[k + K_AXIS + 1], prm[k + K_AXIS + 2]
            PJ = prm[k + K_SPIN] * prm[k + K_J]
            if gyro:
                hx, hy, hz = hx - PJ * om * a0, hy - PJ * om * a1, hz - PJ * om * a2
            if reaction:  # the reaction of the torque that spins the rotor up: + P_i J_i w_dot_i a_i
                tx, ty, tz = tx + PJ * rate * a0, ty + PJ * rate * a1, tz + PJ * rate * a2
    if gyro:  # eq. (10): -omega^B x h
        tx, ty, tz = tx - (q * hz - r * hy), ty - (r * hx - p * hz), tz - (p * hy - q * hx)
    if (flags & F_DRAG) != 0:
        speed = math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
        fx -= (prm[P_DRAG_LINEAR] + speed * prm[P_DRAG_QUADRATIC]) * ax_
        fy -= (prm[P_DRAG_LINEAR + 1] + speed * prm[P_DRAG_QUADRATIC + 1]) * ay_
        fz -= (prm[P_DRAG_LINEAR + 2] + speed * prm[P_DRAG_QUADRATIC + 2]) * az_
        tx -= prm[P_DRAG_ANGULAR] * p
        ty -= prm[P_DRAG_ANGULAR + 1] * q
        tz -= prm[P_DRAG_ANGULAR + 2] * r
    return fx, fy, fz, tx, ty, tz


@njit_inline
def angular_acceleration(wb, T, prm):
    """eq. (8): omega_dot^B = I^-1 (T - omega^B x I omega^B)."""
    p, q, r = wb
    tx, ty, tz = T
    I = P_INERTIA
    ix = prm[I] * p + prm[I + 1] * q + prm[I + 2] * r
    iy = prm[I + 3] * p + prm[I + 4] * q + prm[I + 5] * r
    iz = prm[I + 6] * p + prm[I + 7] * q + prm[I + 8] * r
    tx, ty, tz = tx - (q * iz - r * iy), ty - (r * ix - p * iz), tz - (p * iy - q * ix)
    J = P_INVERSE_INERTIA
    return (
        prm[J] * tx + prm[J + 1] * ty + prm[J + 2] * tz,
        prm[J + 3] * tx + prm[J + 4] * ty + prm[J + 5] * tz,
        prm[J + 6] * tx + prm[J + 7] * ty + prm[J + 8] * tz,
    )


# --- the Euler-angle representation (the paper's; the cross-check oracle) ------------------------


@njit
def derivative_euler_angles(y, cmd, fw, tb, wind, prm, out):
    """dy/dt of y = [xi eta v^B omega^B rotors] into ``out``; returns SINGULAR where |cos theta| is
    below the model's margin (Omega_B of eq. 6 is undefined at 90 deg), else OK."""
    phi, th, psi = y[3], y[4], y[5]
    u, v, w, p, q, r = y[6], y[7], y[8], y[9], y[10], y[11]
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th), math.cos(psi), math.sin(psi)
    if abs(ct) < prm[P_MIN_COS_THETA]:
        return SINGULAR
    # R(eta), eqs. (2)-(5): body -> E-frame
    r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
    r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
    r20, r21, r22 = -st, ct * sf, ct * cf
    R = (r00, r01, r02, r10, r11, r12, r20, r21, r22)
    fx, fy, fz, tx, ty, tz = wrench(y, EULER_STATE, y[2], R, (u, v, w), (p, q, r), cmd, wind, prm, out, EULER_STATE)
    # gravity and the E-frame disturbance force, into the body frame (eq. 9)
    gxw, gyw, gzw = fw[0], fw[1], fw[2] - prm[P_MASS] * prm[P_GRAVITY]
    fx = fx + r00 * gxw + r10 * gyw + r20 * gzw
    fy = fy + r01 * gxw + r11 * gyw + r21 * gzw
    fz = fz + r02 * gxw + r12 * gyw + r22 * gzw
    dp, dq, dr = angular_acceleration((p, q, r), (tx + tb[0], ty + tb[1], tz + tb[2]), prm)
    tt = st / ct
    inv_m = 1.0 / prm[P_MASS]
    out[0] = r00 * u + r01 * v + r02 * w  # eq. (1): xi_dot = R v^B
    out[1] = r10 * u + r11 * v + r12 * w
    out[2] = r20 * u + r21 * v + r22 * w
    out[3] = p + sf * tt * q + cf * tt * r  # eq. (6): eta_dot = Omega_B omega^B
    out[4] = cf * q - sf * r
    out[5] = (sf * q + cf * r) / ct
    out[6] = fx * inv_m - (q * w - r * v)  # eq. (7)
    out[7] = fy * inv_m - (r * u - p * w)
    out[8] = fz * inv_m - (p * v - q * u)
    out[9], out[10], out[11] = dp, dq, dr  # eq. (8)
    return OK


@njit_inline
def _axpy(y, k, scale, out, size):
    for j in range(size):
        out[j] = y[j] + scale * k[j]


@njit
def rk4_euler_angles(y, cmd, fw, tb, winds, prm, h, out, k1, k2, k3, k4, ys):
    """One classical RK4 step of dt = h in the Euler-angle representation into ``out``; ``winds``
    = the wind at the step's start, middle and end (9 values). Returns OK or SINGULAR."""
    S = len(y)
    w0 = (winds[0], winds[1], winds[2])
    w1 = (winds[3], winds[4], winds[5])
    w2 = (winds[6], winds[7], winds[8])
    if derivative_euler_angles(y, cmd, fw, tb, w0, prm, k1) != OK:
        return SINGULAR
    _axpy(y, k1, 0.5 * h, ys, S)
    if derivative_euler_angles(ys, cmd, fw, tb, w1, prm, k2) != OK:
        return SINGULAR
    _axpy(y, k2, 0.5 * h, ys, S)
    if derivative_euler_angles(ys, cmd, fw, tb, w1, prm, k3) != OK:
        return SINGULAR
    _axpy(y, k3, h, ys, S)
    if derivative_euler_angles(ys, cmd, fw, tb, w2, prm, k4) != OK:
        return SINGULAR
    s = h / 6.0
    for j in range(S):
        out[j] = y[j] + s * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return OK


@njit
def euler_euler_angles(y, cmd, fw, tb, winds, prm, h, out, k1, k2, k3, k4, ys):
    """One explicit (first-order) Euler step in the Euler-angle representation (same arguments)."""
    if derivative_euler_angles(y, cmd, fw, tb, (winds[0], winds[1], winds[2]), prm, k1) != OK:
        return SINGULAR
    _axpy(y, k1, h, out, len(y))
    return OK


@njit
def simulate_euler_angles(y0, cmds, dists, winds, prm, h, rk4, out, work):
    """Integrate per-step commands ``cmds`` (n, N), disturbances (n, 6: E-frame force, body torque)
    and stage winds (n, 9) from y0 into ``out`` (n + 1, S), ``out[0]`` = y0. ``work`` holds 5 rows
    of S. Returns (status, step): OK and n, or SINGULAR and the step that met the singularity."""
    S = len(y0)
    first = out[0]
    for j in range(S):
        first[j] = y0[j]
    k1, k2, k3, k4, ys = work[0], work[1], work[2], work[3], work[4]
    for i in range(len(cmds)):
        d = dists[i]
        fw = (d[0], d[1], d[2])
        tb = (d[3], d[4], d[5])
        if rk4:
            status = rk4_euler_angles(out[i], cmds[i], fw, tb, winds[i], prm, h, out[i + 1], k1, k2, k3, k4, ys)
        else:
            status = euler_euler_angles(out[i], cmds[i], fw, tb, winds[i], prm, h, out[i + 1], k1, k2, k3, k4, ys)
        if status != OK:
            return status, i
    return OK, len(cmds)


# --- the quaternion representation (the environments') ---------------------------------------


@njit_inline
def rotation(y):
    """R (body -> E-frame, 9 entries row-major) of the quaternion y[3:7] (w x y z, normalised here)."""
    qw, qx, qy, qz = y[3], y[4], y[5], y[6]
    s = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    return (
        1.0 - s * (qy * qy + qz * qz), s * (qx * qy - qw * qz), s * (qx * qz + qw * qy),
        s * (qx * qy + qw * qz), 1.0 - s * (qx * qx + qz * qz), s * (qy * qz - qw * qx),
        s * (qx * qz - qw * qy), s * (qy * qz + qw * qx), 1.0 - s * (qx * qx + qy * qy),
    )  # fmt: skip


@njit_inline
def derivative_quaternion(y, cmd, fw, tb, wind, prm, out, o):
    """dy/dt of y = [xi q xi_dot omega^B rotors] into ``out[o:o + len(y)]``: xi_dot, q_dot = q (0,
    omega^B) / 2, xi_ddot (Newton in the E-frame), omega_dot^B (eq. 8) and the rotor rates."""
    R = rotation(y)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    qw, qx, qy, qz = y[3], y[4], y[5], y[6]
    vx, vy, vz = y[7], y[8], y[9]
    p, q, r = y[10], y[11], y[12]
    vb = (r00 * vx + r10 * vy + r20 * vz, r01 * vx + r11 * vy + r21 * vz, r02 * vx + r12 * vy + r22 * vz)
    fx, fy, fz, tx, ty, tz = wrench(y, QUAT_STATE, y[2], R, vb, (p, q, r), cmd, wind, prm, out, o + QUAT_STATE)
    inv_m = 1.0 / prm[P_MASS]
    out[o], out[o + 1], out[o + 2] = vx, vy, vz
    out[o + 3] = 0.5 * (-qx * p - qy * q - qz * r)
    out[o + 4] = 0.5 * (qw * p + qy * r - qz * q)
    out[o + 5] = 0.5 * (qw * q + qz * p - qx * r)
    out[o + 6] = 0.5 * (qw * r + qx * q - qy * p)
    # Newton in the E-frame: m xi_ddot = R F + d + m g
    out[o + 7] = (r00 * fx + r01 * fy + r02 * fz + fw[0]) * inv_m
    out[o + 8] = (r10 * fx + r11 * fy + r12 * fz + fw[1]) * inv_m
    out[o + 9] = (r20 * fx + r21 * fy + r22 * fz + fw[2]) * inv_m - prm[P_GRAVITY]
    out[o + 10], out[o + 11], out[o + 12] = angular_acceleration((p, q, r), (tx + tb[0], ty + tb[1], tz + tb[2]),
                                                                 prm)
    return OK


@njit_inline
def rk4_quaternion(y, cmd, fw, tb, winds, prm, h, out, k, ys):
    """One classical RK4 step of the quaternion representation into ``out``, the quaternion
    normalised at the end of the step; ``winds`` the wind at the step's start, middle and end (9
    values), ``k`` (4 len(y)) receives k1 .. k4, ``ys`` the stage state. The four stages are one
    loop around one text of the derivative, so that compiled code holds one inlined copy of it
    and not four (numba's compile time grows with every inlined copy); each stage is the
    arithmetic of the written-out form (stage 0 evaluates a copy of y)."""
    S = len(y)
    for j in range(S):
        ys[j] = y[j]
    for m in range(4):
        a = 3 * ((m + 1) // 2)  # the wind at the step's start (k1), middle (k2, k3) and end (k4)
        derivative_quaternion(ys, cmd, fw, tb, (winds[a], winds[a + 1], winds[a + 2]), prm, k, m * S)
        if m < 3:
            scale = h if m == 2 else 0.5 * h
            o = m * S
            for j in range(S):
                ys[j] = y[j] + scale * k[o + j]
    s = h / 6.0
    for j in range(S):
        out[j] = y[j] + s * (k[j] + 2.0 * k[S + j] + 2.0 * k[2 * S + j] + k[3 * S + j])
    n = math.sqrt(out[3] * out[3] + out[4] * out[4] + out[5] * out[5] + out[6] * out[6])
    out[3], out[4], out[5], out[6] = out[3] / n, out[4] / n, out[5] / n, out[6] / n
    return OK


@njit_inline
def semi_implicit_euler_quaternion(y, cmd, fw, tb, winds, prm, h, out, k):
    """One semi-implicit Euler step of the quaternion representation (MuJoCo's ``euler``):
    velocities, rates and rotor states first, then the position with the new velocity and the
    orientation turned by exp(h omega_new / 2) (q * exp, body frame). First order; one evaluation
    (into ``k``'s first len(y)). Its own inlined derivative, apart from RK4's: one shared stage
    loop compiled ~4 s faster but ran this step ~8 % slower."""
    S = len(y)
    derivative_quaternion(y, cmd, fw, tb, (winds[0], winds[1], winds[2]), prm, k, 0)
    for j in range(7, S):
        out[j] = y[j] + h * k[j]
    for j in range(3):
        out[j] = y[j] + h * out[7 + j]
    wx, wy, wz = out[10], out[11], out[12]
    qw, qx, qy, qz = y[3], y[4], y[5], y[6]
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    speed = math.sqrt(wx * wx + wy * wy + wz * wz)
    if speed > 0.0:
        s = math.sin(0.5 * h * speed) / speed
        c = math.cos(0.5 * h * speed)
        ex, ey, ez = s * wx, s * wy, s * wz
        out[3] = qw * c - qx * ex - qy * ey - qz * ez
        out[4] = qw * ex + qx * c + qy * ez - qz * ey
        out[5] = qw * ey - qx * ez + qy * c + qz * ex
        out[6] = qw * ez + qx * ey - qy * ex + qz * c
    else:
        out[3], out[4], out[5], out[6] = qw, qx, qy, qz
    return OK


WORLD_WORK = 6  # advance_world_into's scratch, in rows of len(y): k1 .. k4, the stage state, the next state


@njit
def advance_world(y, cmd, wind, prm, h, n_steps, rk4):
    """One vehicle's state y (13 + N, quaternion representation) advanced in place by ``n_steps``
    steps of h (RK4, or MuJoCo's semi-implicit Euler when ``rk4`` is False) under a held command
    (N,) and a held wind (3,), with its parameter row ``prm``."""
    S = len(y)
    work = np.empty(WORLD_WORK * S)
    advance_world_into(y, cmd, wind, prm, h, n_steps, rk4, work[: 4 * S], work[4 * S : 5 * S], work[5 * S :])


@njit
def advance_world_into(y, cmd, wind, prm, h, n_steps, rk4, k, ys, yn):
    """:func:`advance_world` on the caller's scratch: ``k`` (4 len(y)), ``ys`` and ``yn`` (len(y)
    each); nothing allocated. One compiled function (not inlined into its callers): the fused
    step of the learning environments, :func:`advance_world` and through it :func:`advance_held`
    share its one compilation, and a call per world and control tick costs nothing beside the
    ``n_steps`` steps it runs."""
    S = len(y)
    wx, wy, wz = wind[0], wind[1], wind[2]
    stage = (wx, wy, wz, wx, wy, wz, wx, wy, wz)
    zero = (0.0, 0.0, 0.0)
    for _ in range(n_steps):
        if rk4:
            rk4_quaternion(y, cmd, zero, zero, stage, prm, h, yn, k, ys)
        else:
            semi_implicit_euler_quaternion(y, cmd, zero, zero, stage, prm, h, yn, k)
        for j in range(S):
            y[j] = yn[j]


@njit_parallel
def advance_held(states, cmds, winds, prm, h, n_steps, rk4):
    """B vehicles (the environments' kernel): ``states`` (B, 13 + N) advanced in place by
    :func:`advance_world` under held commands (B, N) and winds (B, 3), ``prm`` (B, HEADER + N ROTOR)
    each vehicle's parameters. The vehicles run in parallel (numba's threads); each is computed
    alone, so the result does not depend on B or on the threads."""
    for b in prange(states.shape[0]):
        advance_world(states[b], cmds[b], winds[b], prm[b], h, n_steps, rk4)


@njit
def advance_held_serial(states, cmds, winds, prm, h, n_steps, rk4):
    """:func:`advance_held` on one thread (no thread start: the single environment's)."""
    for b in range(states.shape[0]):
        advance_world(states[b], cmds[b], winds[b], prm[b], h, n_steps, rk4)


@njit_parallel
def simulate_euler_angles_batch(y0, cmds, dists, winds, prm, h, rk4, out, status):
    """:func:`simulate_euler_angles` for B vehicles of one parameter row, in parallel: y0 (B, S),
    cmds (B, n, N), dists (B, n, 6), winds (B, n, 9), out (B, n + 1, S); status (B, 2) gets each
    vehicle's (status, step)."""
    B, S = y0.shape
    for b in prange(B):
        work = np.empty((5, S))
        s, i = simulate_euler_angles(y0[b], cmds[b], dists[b], winds[b], prm, h, rk4, out[b], work)
        status[b, 0] = s
        status[b, 1] = i
