"""The analytic model's equations, written once over blocks of vehicles: the derivative and its
integrators (eqs. 1-11).

This is the text :class:`mjrotor.physics.analytic.AnalyticModel` integrates (the cross-check
oracle) and the learning environments' fast engine (:mod:`mjrotor.envs`) runs. Every function
works on a *block* of ``LANES`` vehicles laid out as a structure of arrays: quantity ``r`` of lane
``j`` of a block sits at ``block[r * LANES + j]``, so each term is one loop over the lanes of
contiguous float64 values, without branches inside (a term that is off is skipped for the whole
block; a choice per vehicle is a select), which LLVM vectorises across vehicles (several vehicles
per SIMD instruction). ``n`` is how many lanes of a block are flown (a single vehicle is a block of
one: the cross-check; the environments fly whole blocks, the last padded). numba compiles these
functions (:mod:`mjrotor.util.jit`; cached machine code), no fast-math: each vehicle's arithmetic
is the written order of operations, whatever lane it runs in or how many run beside it.

Blocks (one row of ``LANES`` values per quantity; :func:`to_blocks` and :func:`from_blocks` turn
rows of vehicles into blocks and back):

* parameters (``P_*`` the header rows, then per rotor i the rows ``HEADER + i ROTOR + K_*``):
  :func:`mjrotor.physics.analytic.parameter_row` writes one vehicle's, so that each vehicle of a
  batch can have its own mass, inertia, b, d and motor constants;
* the state (two representations, below), the commands (N rows: Omega_c of each rotor), and the
  drive (``D_*``: the E-frame disturbance force, the body disturbance torque, the E-frame wind at
  a step's start, middle and end);
* scratch (``S_*``: a stage's intermediates, the accumulated wrench).

Two state representations share the forces (:func:`wrench`: rotors, air, drag):

* Euler angles (the paper's; the cross-check oracle): y = [xi(3) eta(3) v^B(3) omega^B(3) rotor(N)],
  kinematics eqs. (1) and (6), dynamics (7)-(8) in the body frame; classical RK4 or explicit Euler
  (:func:`simulate_euler_angles`). It is singular at |theta| = 90 deg.
* quaternion (the environments'): y = [xi(3) q(4, w x y z) xi_dot(3, E-frame) omega^B(3) rotor(N)],
  Newton's law in the E-frame and Euler's in the body frame, q_dot = q (0, omega^B) / 2; classical
  RK4 on all components, the quaternion normalised after each step (:func:`rk4_quaternion`: agrees
  with MuJoCo's RK4 to ~5e-11 m over 2 s at 2 ms, where the Euler-angle form is ~1e-9 m away), or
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

LANES = 16  # vehicles per block: a whole number of SIMD vectors (4 float64 with AVX2, 8 with AVX-512), and
# more than LLVM unrolls fully (8 lanes were unrolled into scalar code instead of vectorised)
L = LANES

# --- a vehicle's parameters: the header rows ---------------------------------------------------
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

# --- the drive: what acts on a vehicle over a step besides its commands --------------------------
D_FORCE = 0  # 3: disturbance force, E-frame, N
D_TORQUE = 3  # 3: disturbance torque, body frame, N m
D_WIND = 6  # 9: the E-frame wind at the step's start, middle and end, m/s
DRIVE = 15

# --- scratch: one stage's intermediates --------------------------------------------------------
S_R = 0  # 9: R, body -> E-frame, row-major
S_VB = 9  # 3: v^B
S_AIR = 12  # 3: the air-relative velocity of the COG, body frame
S_F = 15  # 3: body force (less gravity and the disturbance)
S_T = 18  # 3: body torque (less the disturbance)
S_H = 21  # 3: the rotors' angular momentum h = sum_i J_i s_i w_i a_i, s_i = -P_i
S_OM = 24  # this rotor's w
S_OM2 = 25  # its Omega = w^2
S_RATE = 26  # its state's rate
S_SHEAR = 27  # the wind's shear factor at the vehicle's height
S_TRIG = 28  # 4: sin phi, cos phi, sin theta, cos theta (Euler angles)
S_SINGULAR = 32  # 1.0 where |cos theta| is below the margin (Euler angles)
S_SIN = 33  # the semi-implicit Euler step's sin(a) / a and cos(a) of its half angle a
S_COS = 34
SCRATCH = 35

OK, SINGULAR = 0, 1  # a vehicle's status


# sin(a)/a and cos(a) by their Taylor series in a^2 up to a^16 for |a| <= SMALL_ANGLE: the
# truncation (< 1e-19 at a = 0.5) is below float64's rounding, and the polynomial vectorises
# where math.sin does not (no vector math library); beyond it math.sin and math.cos, vehicle by vehicle
SMALL_ANGLE = 0.5
_SINC = tuple((-1.0) ** k / math.factorial(2 * k + 1) for k in range(9))
_COS = tuple((-1.0) ** k / math.factorial(2 * k) for k in range(9))
SC0, SC1, SC2, SC3, SC4, SC5, SC6, SC7, SC8 = _SINC
CC0, CC1, CC2, CC3, CC4, CC5, CC6, CC7, CC8 = _COS


def n_blocks(count: int) -> int:
    """Blocks that hold ``count`` vehicles."""
    return max(1, -(-int(count) // LANES))


def to_blocks(rows: np.ndarray, pad: np.ndarray | None = None) -> np.ndarray:
    """Rows of vehicles (B, R) as blocks (ceil(B / LANES), R LANES); the padding lanes of the last
    block get ``pad`` (R,) (default: the first row), so that they fly something finite."""
    rows = np.asarray(rows, dtype=float)
    B, R = rows.shape
    nb = n_blocks(B)
    full = np.empty((nb * LANES, R))
    full[:B] = rows
    full[B:] = rows[0] if pad is None else pad
    return np.ascontiguousarray(full.reshape(nb, LANES, R).transpose(0, 2, 1).reshape(nb, R * LANES))


def from_blocks(blocks: np.ndarray, count: int) -> np.ndarray:
    """Blocks (nb, R LANES) back to rows (count, R)."""
    nb = blocks.shape[0]
    R = blocks.shape[1] // LANES
    return blocks.reshape(nb, R, LANES).transpose(0, 2, 1).reshape(nb * LANES, R)[:count].copy()


@njit_inline
def motor_rate(w, cmd, pk, j):
    """d w/dt of a motor on w (``cmd`` = w_c^2; 0 brakes the motor to a stop), lane j of the rotor's
    parameter rows ``pk`` (its K_* rows): first order toward the command with the spin-up or
    spin-down constant, idle speed, w_max, slew limit; below 0 the motor is off and the rotor
    free-wheels against its drag, d w/dt = -(d/J) w |w|, or decays with tau_down without rotor
    inertia. Selects, no branches."""
    J = pk[K_J * L + j]
    free = -(pk[K_D * L + j] / J) * w * abs(w) if J > 0.0 else -w / pk[K_TAU_DOWN * L + j]
    wc = math.sqrt(max(cmd, 0.0))
    wmin = pk[K_OMEGA_MIN * L + j]
    wc = wmin if (wmin > 0.0 and 0.0 < wc and wc < wmin) else wc
    wc = min(wc, pk[K_OMEGA_MAX * L + j])
    tau = pk[K_TAU_UP * L + j] if wc >= w else pk[K_TAU_DOWN * L + j]
    rate = (wc - w) / tau
    slew = pk[K_SLEW * L + j]
    rate = min(max(rate, -slew), slew) if slew > 0.0 else rate
    return free if cmd < 0.0 else rate


@njit
def wrench(yr, yw, yz, cmd, dw, prm, s, out, n):
    """Body-frame force and torque of eq. (9) less gravity and the disturbance, into ``s[S_F]``
    and ``s[S_T]``: u_B = Gamma_B Omega (11), rotor aerodynamics and ground effect in each rotor's
    frame, the gyroscopic torque (10) and the motors' reaction, body drag against the air. Writes
    the rotor states' rates into ``out``'s rows. Row views of the block (a row's lanes first):
    ``yr`` the rotor states, ``yw`` omega^B, ``yz`` the height, ``dw`` the wind at this stage;
    ``s`` holds R (body -> E-frame) and v^B. The terms that are on are the block's (every vehicle
    of a block flies one airframe's terms). (Rows are reached through views so that every index in
    a lane loop is a constant plus the lane: LLVM then loads the lanes as vectors.)"""
    N = int(prm[P_N_ROTORS * L])
    state = int(prm[P_ROTOR_STATE * L])
    flags = int(prm[P_FLAGS * L])
    gyro = (flags & F_GYRO) != 0
    reaction = (flags & F_REACTION) != 0
    aero = (flags & F_AERO) != 0
    ground = (flags & F_GROUND) != 0
    for j in range(min(n, L)):  # power-law shear: the wind given at the reference height, scaled by (z / z_ref)^alpha
        alpha = prm[P_SHEAR_EXPONENT * L + j]
        scale = 1.0
        if alpha != 0.0:
            zref = prm[P_SHEAR_HEIGHT * L + j]
            scale = (max(yz[j] - prm[P_GROUND * L + j], 0.01 * zref) / zref) ** alpha
        s[S_SHEAR * L + j] = scale
    for j in range(min(n, L)):  # the air: body-frame air-relative velocity of the COG, v_a = v^B - R^T w
        scale = s[S_SHEAR * L + j]
        wx, wy, wz = dw[j], dw[L + j], dw[2 * L + j]
        if scale != 1.0:
            wx, wy, wz = scale * wx, scale * wy, scale * wz
        r00, r01, r02 = s[S_R * L + j], s[(S_R + 1) * L + j], s[(S_R + 2) * L + j]
        r10, r11, r12 = s[(S_R + 3) * L + j], s[(S_R + 4) * L + j], s[(S_R + 5) * L + j]
        r20, r21, r22 = s[(S_R + 6) * L + j], s[(S_R + 7) * L + j], s[(S_R + 8) * L + j]
        s[S_AIR * L + j] = s[S_VB * L + j] - (r00 * wx + r10 * wy + r20 * wz)
        s[(S_AIR + 1) * L + j] = s[(S_VB + 1) * L + j] - (r01 * wx + r11 * wy + r21 * wz)
        s[(S_AIR + 2) * L + j] = s[(S_VB + 2) * L + j] - (r02 * wx + r12 * wy + r22 * wz)
        for c in range(9):
            s[(S_F + c) * L + j] = 0.0  # force, torque, the rotors' momentum h
    for i in range(N):
        pk = prm[(HEADER + i * ROTOR) * L :]  # the rotor's K_* rows
        xi, ci, oi = yr[i * L :], cmd[i * L :], out[i * L :]
        for j in range(min(n, L)):  # the rotor's state, its rate and u_B = Gamma_B Omega (eq. 11)
            x = xi[j]
            c = ci[j]
            if state == STATE_OMEGA:
                om = max(x, 0.0)
                om2 = om * om
                rate = motor_rate(x, c, pk, j)
            elif state == STATE_OMEGA2:
                om2 = max(x, 0.0)
                om = math.sqrt(om2)
                tau = pk[K_TAU * L + j]
                rate = (c - x) / tau if tau > 0.0 else 0.0
            else:
                om2 = max(c, 0.0)
                om = math.sqrt(om2)
                rate = 0.0
            oi[j] = rate
            s[S_OM * L + j], s[S_OM2 * L + j], s[S_RATE * L + j] = om, om2, rate
            for e in range(6):
                s[(S_F + e) * L + j] += pk[(K_GAMMA + e) * L + j] * om2
        if aero or ground:
            for j in range(min(n, L)):
                om, om2 = s[S_OM * L + j], s[S_OM2 * L + j]
                p, q, r = yw[j], yw[L + j], yw[2 * L + j]
                rx, ry, rz = pk[K_POSITION * L + j], pk[(K_POSITION + 1) * L + j], pk[(K_POSITION + 2) * L + j]
                exx, exy, exz = pk[K_FRAME * L + j], pk[(K_FRAME + 1) * L + j], pk[(K_FRAME + 2) * L + j]
                eyx, eyy, eyz = pk[(K_FRAME + 3) * L + j], pk[(K_FRAME + 4) * L + j], pk[(K_FRAME + 5) * L + j]
                ezx, ezy, ezz = pk[(K_FRAME + 6) * L + j], pk[(K_FRAME + 7) * L + j], pk[(K_FRAME + 8) * L + j]
                gx = gy = gz = 0.0  # force on the hub in the rotor frame
                lx = ly = 0.0  # moment in the rotor frame
                if aero:
                    # hub velocity in the body frame, then in the rotor frame
                    hvx = s[S_AIR * L + j] + (q * rz - r * ry)
                    hvy = s[(S_AIR + 1) * L + j] + (r * rx - p * rz)
                    hvz = s[(S_AIR + 2) * L + j] + (p * ry - q * rx)
                    vx = exx * hvx + exy * hvy + exz * hvz
                    vy = eyx * hvx + eyy * hvy + eyz * hvz
                    vz = ezx * hvx + ezy * hvy + ezz * hvz
                    kd = pk[K_KD * L + j]
                    gx, gy = -om * kd * vx, -om * kd * vy
                    gz = -om * pk[K_KZ * L + j] * vz + pk[K_KH * L + j] * (vx * vx + vy * vy)
                    # flapping: -k_flap w (v x e_z) = -k_flap w (v_y, -v_x, 0) in the rotor frame
                    kflap = pk[K_KFLAP * L + j]
                    lx, ly = -kflap * om * vy, kflap * om * vx
                if ground:  # Cheeseman-Bennett T/T_inf = 1/(1 - (R/4z)^2), bounded at z = R/2
                    radius = pk[K_RADIUS * L + j]
                    r20, r21, r22 = s[(S_R + 6) * L + j], s[(S_R + 7) * L + j], s[(S_R + 8) * L + j]
                    hub_z = max(yz[j] + r20 * rx + r21 * ry + r22 * rz - prm[P_GROUND * L + j], 0.5 * radius)
                    ratio = radius / (4.0 * hub_z)
                    gz = gz + pk[K_B * L + j] * om2 * (1.0 / (1.0 - ratio * ratio) - 1.0)
                # back to the body frame
                Fx = exx * gx + eyx * gy + ezx * gz
                Fy = exy * gx + eyy * gy + ezy * gz
                Fz = exz * gx + eyz * gy + ezz * gz
                s[S_F * L + j] = s[S_F * L + j] + Fx
                s[(S_F + 1) * L + j] = s[(S_F + 1) * L + j] + Fy
                s[(S_F + 2) * L + j] = s[(S_F + 2) * L + j] + Fz
                s[S_T * L + j] += (ry * Fz - rz * Fy) + exx * lx + eyx * ly
                s[(S_T + 1) * L + j] += (rz * Fx - rx * Fz) + exy * lx + eyy * ly
                s[(S_T + 2) * L + j] += (rx * Fy - ry * Fx) + exz * lx + eyz * ly
        if gyro or reaction:
            for j in range(min(n, L)):
                a0, a1, a2 = pk[K_AXIS * L + j], pk[(K_AXIS + 1) * L + j], pk[(K_AXIS + 2) * L + j]
                PJ = pk[K_SPIN * L + j] * pk[K_J * L + j]
                if gyro:
                    om = s[S_OM * L + j]
                    s[S_H * L + j] = s[S_H * L + j] - PJ * om * a0
                    s[(S_H + 1) * L + j] = s[(S_H + 1) * L + j] - PJ * om * a1
                    s[(S_H + 2) * L + j] = s[(S_H + 2) * L + j] - PJ * om * a2
                if reaction:  # the reaction of the torque that spins the rotor up: + P_i J_i w_dot_i a_i
                    rate = s[S_RATE * L + j]
                    s[S_T * L + j] = s[S_T * L + j] + PJ * rate * a0
                    s[(S_T + 1) * L + j] = s[(S_T + 1) * L + j] + PJ * rate * a1
                    s[(S_T + 2) * L + j] = s[(S_T + 2) * L + j] + PJ * rate * a2
    if gyro:  # eq. (10): -omega^B x h
        for j in range(min(n, L)):
            p, q, r = yw[j], yw[L + j], yw[2 * L + j]
            hx, hy, hz = s[S_H * L + j], s[(S_H + 1) * L + j], s[(S_H + 2) * L + j]
            s[S_T * L + j] = s[S_T * L + j] - (q * hz - r * hy)
            s[(S_T + 1) * L + j] = s[(S_T + 1) * L + j] - (r * hx - p * hz)
            s[(S_T + 2) * L + j] = s[(S_T + 2) * L + j] - (p * hy - q * hx)
    if (flags & F_DRAG) != 0:
        for j in range(min(n, L)):
            ax_, ay_, az_ = s[S_AIR * L + j], s[(S_AIR + 1) * L + j], s[(S_AIR + 2) * L + j]
            speed = math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
            s[S_F * L + j] -= (prm[P_DRAG_LINEAR * L + j] + speed * prm[P_DRAG_QUADRATIC * L + j]) * ax_
            s[(S_F + 1) * L + j] -= (prm[(P_DRAG_LINEAR + 1) * L + j] + speed * prm[
                (P_DRAG_QUADRATIC + 1) * L + j]) * ay_
            s[(S_F + 2) * L + j] -= (prm[(P_DRAG_LINEAR + 2) * L + j] + speed * prm[
                (P_DRAG_QUADRATIC + 2) * L + j]) * az_
            s[S_T * L + j] -= prm[P_DRAG_ANGULAR * L + j] * yw[j]
            s[(S_T + 1) * L + j] -= prm[(P_DRAG_ANGULAR + 1) * L + j] * yw[L + j]
            s[(S_T + 2) * L + j] -= prm[(P_DRAG_ANGULAR + 2) * L + j] * yw[2 * L + j]


@njit_inline
def angular_acceleration(p, q, r, tx, ty, tz, prm, j):
    """eq. (8): omega_dot^B = I^-1 (T - omega^B x I omega^B) of lane j."""
    I = P_INERTIA
    ix = prm[I * L + j] * p + prm[(I + 1) * L + j] * q + prm[(I + 2) * L + j] * r
    iy = prm[(I + 3) * L + j] * p + prm[(I + 4) * L + j] * q + prm[(I + 5) * L + j] * r
    iz = prm[(I + 6) * L + j] * p + prm[(I + 7) * L + j] * q + prm[(I + 8) * L + j] * r
    tx, ty, tz = tx - (q * iz - r * iy), ty - (r * ix - p * iz), tz - (p * iy - q * ix)
    J = P_INVERSE_INERTIA
    return (
        prm[J * L + j] * tx + prm[(J + 1) * L + j] * ty + prm[(J + 2) * L + j] * tz,
        prm[(J + 3) * L + j] * tx + prm[(J + 4) * L + j] * ty + prm[(J + 5) * L + j] * tz,
        prm[(J + 6) * L + j] * tx + prm[(J + 7) * L + j] * ty + prm[(J + 8) * L + j] * tz,
    )


# --- the Euler-angle representation (the paper's; the cross-check oracle) ------------------------


@njit
def derivative_euler_angles(y, cmd, drive, dw, prm, s, oo, n):
    """dy/dt of y = [xi eta v^B omega^B rotors] into ``oo``; ``dw`` the drive's rows of the wind at
    this stage; ``s[S_SINGULAR]`` is 1 where |cos theta| is below the model's margin (Omega_B of
    eq. 6 is undefined at 90 deg)."""
    for j in range(min(n, L)):  # R(eta), eqs. (2)-(5): body -> E-frame
        phi, th, psi = y[3 * L + j], y[4 * L + j], y[5 * L + j]
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
        cp, sp = math.cos(psi), math.sin(psi)
        s[S_TRIG * L + j], s[(S_TRIG + 1) * L + j], s[(S_TRIG + 2) * L + j], s[(S_TRIG + 3) * L + j] = sf, cf, st, ct
        s[S_SINGULAR * L + j] = 1.0 if abs(ct) < prm[P_MIN_COS_THETA * L + j] else 0.0
        R = (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,
             sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,
             -st, ct * sf, ct * cf)  # fmt: skip
        for c in range(9):
            s[(S_R + c) * L + j] = R[c]
        for c in range(3):
            s[(S_VB + c) * L + j] = y[(6 + c) * L + j]
    wrench(y[EULER_STATE * L :], y[9 * L :], y[2 * L :], cmd, dw, prm, s, oo[EULER_STATE * L :], n)
    for j in range(min(n, L)):
        sf, cf, st, ct = s[S_TRIG * L + j], s[(S_TRIG + 1) * L + j], s[(S_TRIG + 2) * L + j], s[(S_TRIG + 3) * L + j]
        r00, r01, r02 = s[S_R * L + j], s[(S_R + 1) * L + j], s[(S_R + 2) * L + j]
        r10, r11, r12 = s[(S_R + 3) * L + j], s[(S_R + 4) * L + j], s[(S_R + 5) * L + j]
        r20, r21, r22 = s[(S_R + 6) * L + j], s[(S_R + 7) * L + j], s[(S_R + 8) * L + j]
        u, v, w = y[6 * L + j], y[7 * L + j], y[8 * L + j]
        p, q, r = y[9 * L + j], y[10 * L + j], y[11 * L + j]
        fx, fy, fz = s[S_F * L + j], s[(S_F + 1) * L + j], s[(S_F + 2) * L + j]
        # gravity and the E-frame disturbance force, into the body frame (eq. 9)
        gxw, gyw = drive[D_FORCE * L + j], drive[(D_FORCE + 1) * L + j]
        gzw = drive[(D_FORCE + 2) * L + j] - prm[P_MASS * L + j] * prm[P_GRAVITY * L + j]
        fx = fx + r00 * gxw + r10 * gyw + r20 * gzw
        fy = fy + r01 * gxw + r11 * gyw + r21 * gzw
        fz = fz + r02 * gxw + r12 * gyw + r22 * gzw
        dp, dq, dr = angular_acceleration(p, q, r, s[S_T * L + j] + drive[D_TORQUE * L + j],
                                          s[(S_T + 1) * L + j] + drive[(D_TORQUE + 1) * L + j],
                                          s[(S_T + 2) * L + j] + drive[(D_TORQUE + 2) * L + j], prm, j)
        tt = st / ct
        inv_m = 1.0 / prm[P_MASS * L + j]
        oo[j] = r00 * u + r01 * v + r02 * w  # eq. (1): xi_dot = R v^B
        oo[1 * L + j] = r10 * u + r11 * v + r12 * w
        oo[2 * L + j] = r20 * u + r21 * v + r22 * w
        oo[3 * L + j] = p + sf * tt * q + cf * tt * r  # eq. (6): eta_dot = Omega_B omega^B
        oo[4 * L + j] = cf * q - sf * r
        oo[5 * L + j] = (sf * q + cf * r) / ct
        oo[6 * L + j] = fx * inv_m - (q * w - r * v)  # eq. (7)
        oo[7 * L + j] = fy * inv_m - (r * u - p * w)
        oo[8 * L + j] = fz * inv_m - (p * v - q * u)
        oo[9 * L + j], oo[10 * L + j], oo[11 * L + j] = dp, dq, dr  # eq. (8)


@njit
def _axpy(y, k, scale, out, size):
    """out = y + scale k over the first ``size`` values (whole blocks: every lane)."""
    for e in range(size):
        out[e] = y[e] + scale * k[e]


@njit
def _rk4_sum(y, k, sixth, out, size):
    """out = y + h/6 (k1 + 2 k2 + 2 k3 + k4) over ``size`` values, k the four derivatives' blocks."""
    k1, k2, k3, k4 = k[0:size], k[size : 2 * size], k[2 * size : 3 * size], k[3 * size : 4 * size]
    for e in range(size):
        out[e] = y[e] + sixth * (k1[e] + 2.0 * k2[e] + 2.0 * k3[e] + k4[e])


@njit
def _singular(s, singular, n):
    for j in range(min(n, L)):
        singular[j] = max(singular[j], s[S_SINGULAR * L + j])


@njit
def step_euler_angles(y, cmd, drive, prm, h, rk4, out, k, ys, s, singular, n):
    """One step of dt = h in the Euler-angle representation into ``out``: classical RK4 (the
    wind of the drive at the step's start, middle and end), or explicit Euler. ``k`` holds 4 state
    blocks, ``ys`` one; ``singular[j]`` becomes 1 where a stage met the singularity."""
    S = EULER_STATE + int(prm[P_N_ROTORS * L])
    SL = S * L
    derivative_euler_angles(y, cmd, drive, drive[D_WIND * L :], prm, s, k, n)
    _singular(s, singular, n)
    if not rk4:
        _axpy(y, k, h, out, SL)
        return
    _axpy(y, k, 0.5 * h, ys, SL)
    derivative_euler_angles(ys, cmd, drive, drive[(D_WIND + 3) * L :], prm, s, k[SL:], n)
    _singular(s, singular, n)
    _axpy(y, k[SL:], 0.5 * h, ys, SL)
    derivative_euler_angles(ys, cmd, drive, drive[(D_WIND + 3) * L :], prm, s, k[2 * SL :], n)
    _singular(s, singular, n)
    _axpy(y, k[2 * SL :], h, ys, SL)
    derivative_euler_angles(ys, cmd, drive, drive[(D_WIND + 6) * L :], prm, s, k[3 * SL :], n)
    _singular(s, singular, n)
    _rk4_sum(y, k, h / 6.0, out, SL)


@njit
def simulate_euler_angles(y0, cmds, dists, winds, prm, h, rk4, out, status, work, lo, n):
    """Vehicles lo .. lo + n - 1 (n <= LANES) as one block, from y0 (B, S) under per-step commands
    cmds (B, T, N), disturbances dists (B, T, 6: E-frame force, body torque) and stage winds
    winds (B, T, 9) into out (B, T + 1, S), ``out[:, 0]`` = y0; ``prm`` a parameter block. ``status``
    (B, 2) gets each vehicle's (OK, T) or (SINGULAR, the step that met the singularity). ``work``:
    7 state blocks (k1 .. k4, the stage, the state, the next state) and ``SCRATCH + N + DRIVE`` rows."""
    S = y0.shape[1]
    N = cmds.shape[2]
    SL = S * L
    k, ys, y, yn = work[0 : 4 * SL], work[4 * SL : 5 * SL], work[5 * SL : 6 * SL], work[6 * SL : 7 * SL]
    s = work[7 * SL : 7 * SL + SCRATCH * L]
    cmd = work[7 * SL + SCRATCH * L : 7 * SL + (SCRATCH + N) * L]
    drive = work[7 * SL + (SCRATCH + N) * L : 7 * SL + (SCRATCH + N + DRIVE) * L]
    singular = np.zeros(L)
    for j in range(min(n, L)):
        status[lo + j, 0], status[lo + j, 1] = OK, cmds.shape[1]
        for c in range(S):
            y[c * L + j] = float(y0[lo + j, c])
            out[lo + j, 0, c] = y0[lo + j, c]
    for t in range(cmds.shape[1]):
        for j in range(min(n, L)):
            b = lo + j
            for i in range(N):
                cmd[i * L + j] = float(cmds[b, t, i])
            for c in range(6):
                drive[c * L + j] = float(dists[b, t, c])
            for c in range(9):
                drive[(D_WIND + c) * L + j] = float(winds[b, t, c])
        step_euler_angles(y, cmd, drive, prm, h, rk4, yn, k, ys, s, singular, n)
        for j in range(min(n, L)):
            b = lo + j
            if singular[j] > 0.0 and status[b, 0] == OK:
                status[b, 0], status[b, 1] = SINGULAR, t
            for c in range(S):
                y[c * L + j] = yn[c * L + j]
                out[b, t + 1, c] = yn[c * L + j]


@njit_parallel
def simulate_euler_angles_batch(y0, cmds, dists, winds, prm, h, rk4, out, status):
    """:func:`simulate_euler_angles` for B vehicles of one parameter block, a block of LANES
    vehicles per task on numba's threads."""
    B, S = y0.shape
    size = (7 * S + SCRATCH + cmds.shape[2] + DRIVE) * L
    for blk in prange(n_blocks_of(B)):
        lo = np.int64(blk) * L
        simulate_euler_angles(y0, cmds, dists, winds, prm, h, rk4, out, status, np.zeros(size), lo, min(L, B - lo))


@njit_inline
def n_blocks_of(count):
    return max(1, (count + L - 1) // L)


# --- the quaternion representation (the environments') ---------------------------------------


@njit
def derivative_quaternion(y, cmd, drive, dw, prm, s, oo, n):
    """dy/dt of y = [xi q xi_dot omega^B rotors] into ``oo``: xi_dot, q_dot = q (0, omega^B) / 2,
    xi_ddot (Newton in the E-frame), omega_dot^B (eq. 8) and the rotor rates; ``dw`` the drive's
    rows of the wind at this stage. (Row views, not row numbers, as arguments: a literal row number
    would compile a second specialisation.)"""
    for j in range(min(n, L)):  # R (body -> E-frame) of the quaternion (normalised here), and v^B = R^T xi_dot
        qw, qx, qy, qz = y[3 * L + j], y[4 * L + j], y[5 * L + j], y[6 * L + j]
        a = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
        r00, r01, r02 = 1.0 - a * (qy * qy + qz * qz), a * (qx * qy - qw * qz), a * (qx * qz + qw * qy)
        r10, r11, r12 = a * (qx * qy + qw * qz), 1.0 - a * (qx * qx + qz * qz), a * (qy * qz - qw * qx)
        r20, r21, r22 = a * (qx * qz - qw * qy), a * (qy * qz + qw * qx), 1.0 - a * (qx * qx + qy * qy)
        s[S_R * L + j], s[(S_R + 1) * L + j], s[(S_R + 2) * L + j] = r00, r01, r02
        s[(S_R + 3) * L + j], s[(S_R + 4) * L + j], s[(S_R + 5) * L + j] = r10, r11, r12
        s[(S_R + 6) * L + j], s[(S_R + 7) * L + j], s[(S_R + 8) * L + j] = r20, r21, r22
        vx, vy, vz = y[7 * L + j], y[8 * L + j], y[9 * L + j]
        s[S_VB * L + j] = r00 * vx + r10 * vy + r20 * vz
        s[(S_VB + 1) * L + j] = r01 * vx + r11 * vy + r21 * vz
        s[(S_VB + 2) * L + j] = r02 * vx + r12 * vy + r22 * vz
    wrench(y[QUAT_STATE * L :], y[10 * L :], y[2 * L :], cmd, dw, prm, s, oo[QUAT_STATE * L :], n)
    for j in range(min(n, L)):
        qw, qx, qy, qz = y[3 * L + j], y[4 * L + j], y[5 * L + j], y[6 * L + j]
        p, q, r = y[10 * L + j], y[11 * L + j], y[12 * L + j]
        fx, fy, fz = s[S_F * L + j], s[(S_F + 1) * L + j], s[(S_F + 2) * L + j]
        inv_m = 1.0 / prm[P_MASS * L + j]
        oo[j], oo[1 * L + j], oo[2 * L + j] = y[7 * L + j], y[8 * L + j], y[9 * L + j]
        oo[3 * L + j] = 0.5 * (-qx * p - qy * q - qz * r)
        oo[4 * L + j] = 0.5 * (qw * p + qy * r - qz * q)
        oo[5 * L + j] = 0.5 * (qw * q + qz * p - qx * r)
        oo[6 * L + j] = 0.5 * (qw * r + qx * q - qy * p)
        # Newton in the E-frame: m xi_ddot = R F + d + m g
        r00, r01, r02 = s[S_R * L + j], s[(S_R + 1) * L + j], s[(S_R + 2) * L + j]
        r10, r11, r12 = s[(S_R + 3) * L + j], s[(S_R + 4) * L + j], s[(S_R + 5) * L + j]
        r20, r21, r22 = s[(S_R + 6) * L + j], s[(S_R + 7) * L + j], s[(S_R + 8) * L + j]
        oo[7 * L + j] = (r00 * fx + r01 * fy + r02 * fz + drive[D_FORCE * L + j]) * inv_m
        oo[8 * L + j] = (r10 * fx + r11 * fy + r12 * fz + drive[(D_FORCE + 1) * L + j]) * inv_m
        oo[9 * L + j] = (r20 * fx + r21 * fy + r22 * fz + drive[(D_FORCE + 2) * L + j]) * inv_m - prm[
            P_GRAVITY * L + j]
        dp, dq, dr = angular_acceleration(p, q, r, s[S_T * L + j] + drive[D_TORQUE * L + j],
                                          s[(S_T + 1) * L + j] + drive[(D_TORQUE + 1) * L + j],
                                          s[(S_T + 2) * L + j] + drive[(D_TORQUE + 2) * L + j], prm, j)
        oo[10 * L + j], oo[11 * L + j], oo[12 * L + j] = dp, dq, dr


@njit
def rk4_quaternion(y, cmd, drive, prm, h, out, k, ys, s, n):
    """One classical RK4 step of the quaternion representation into ``out``, the quaternion
    normalised at the end of the step; the drive's wind at the step's start, middle and end;
    ``k`` receives k1 .. k4 (4 state blocks), ``ys`` the stage state."""
    S = QUAT_STATE + int(prm[P_N_ROTORS * L])
    SL = S * L
    derivative_quaternion(y, cmd, drive, drive[D_WIND * L :], prm, s, k, n)
    _axpy(y, k, 0.5 * h, ys, SL)
    derivative_quaternion(ys, cmd, drive, drive[(D_WIND + 3) * L :], prm, s, k[SL:], n)
    _axpy(y, k[SL:], 0.5 * h, ys, SL)
    derivative_quaternion(ys, cmd, drive, drive[(D_WIND + 3) * L :], prm, s, k[2 * SL :], n)
    _axpy(y, k[2 * SL :], h, ys, SL)
    derivative_quaternion(ys, cmd, drive, drive[(D_WIND + 6) * L :], prm, s, k[3 * SL :], n)
    _rk4_sum(y, k, h / 6.0, out, SL)
    for j in range(min(n, L)):
        qw, qx, qy, qz = out[3 * L + j], out[4 * L + j], out[5 * L + j], out[6 * L + j]
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        out[3 * L + j], out[4 * L + j], out[5 * L + j], out[6 * L + j] = qw / norm, qx / norm, qy / norm, qz / norm


@njit
def semi_implicit_euler_quaternion(y, cmd, drive, prm, h, out, k, s, n):
    """One semi-implicit Euler step of the quaternion representation (MuJoCo's ``euler``):
    velocities, rates and rotor states first, then the position with the new velocity and the
    orientation turned by exp(h omega_new / 2) (q * exp, body frame). First order; one evaluation
    (into ``k``'s first block)."""
    S = QUAT_STATE + int(prm[P_N_ROTORS * L])
    derivative_quaternion(y, cmd, drive, drive[D_WIND * L :], prm, s, k, n)
    _axpy(y[7 * L :], k[7 * L :], h, out[7 * L :], (S - 7) * L)
    for j in range(min(n, L)):
        for c in range(3):
            out[c * L + j] = y[c * L + j] + h * out[(7 + c) * L + j]
        wx, wy, wz = out[10 * L + j], out[11 * L + j], out[12 * L + j]
        a = 0.5 * h * math.sqrt(wx * wx + wy * wy + wz * wz)  # the half angle of the turn
        z = a * a
        s[S_SIN * L + j] = SC0 + z * (SC1 + z * (SC2 + z * (SC3 + z * (SC4 + z * (SC5 + z * (SC6 + z * (
            SC7 + z * SC8)))))))  # sin(a) / a
        s[S_COS * L + j] = CC0 + z * (CC1 + z * (CC2 + z * (CC3 + z * (CC4 + z * (CC5 + z * (CC6 + z * (
            CC7 + z * CC8)))))))  # cos(a)
    for j in range(min(n, L)):  # beyond the series' range (a rate of 500 rad/s at 2 ms), math.sin and math.cos
        wx, wy, wz = out[10 * L + j], out[11 * L + j], out[12 * L + j]
        a = 0.5 * h * math.sqrt(wx * wx + wy * wy + wz * wz)
        if not a <= SMALL_ANGLE:
            s[S_SIN * L + j], s[S_COS * L + j] = math.sin(a) / a, math.cos(a)
    for j in range(min(n, L)):
        wx, wy, wz = out[10 * L + j], out[11 * L + j], out[12 * L + j]
        qw, qx, qy, qz = y[3 * L + j], y[4 * L + j], y[5 * L + j], y[6 * L + j]
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / norm, qx / norm, qy / norm, qz / norm
        e = s[S_SIN * L + j] * (0.5 * h)  # sin(a) / |omega|
        c = s[S_COS * L + j]
        ex, ey, ez = e * wx, e * wy, e * wz
        out[3 * L + j] = qw * c - qx * ex - qy * ey - qz * ez
        out[4 * L + j] = qw * ex + qx * c + qy * ez - qz * ey
        out[5 * L + j] = qw * ey - qx * ez + qy * c + qz * ex
        out[6 * L + j] = qw * ez + qx * ey - qy * ex + qz * c


@njit
def advance_block(y, cmd, drive, prm, h, n_steps, rk4, work, n):
    """A block's state y (S = 13 + N rows, quaternion representation) advanced in place by
    ``n_steps`` steps of h (RK4, or MuJoCo's semi-implicit Euler when ``rk4`` is False) under held
    commands and drive, with its parameter block ``prm``; ``work``: :func:`block_work` floats. One
    compiled function, called by the environments' fused step and by :func:`advance_blocks`."""
    SL = (QUAT_STATE + int(prm[P_N_ROTORS * L])) * L
    k, ys, yn = work[0 : 4 * SL], work[4 * SL : 5 * SL], work[5 * SL : 6 * SL]
    s = work[6 * SL : 6 * SL + SCRATCH * L]
    for _ in range(n_steps):
        if rk4:
            rk4_quaternion(y, cmd, drive, prm, h, yn, k, ys, s, n)
        else:
            semi_implicit_euler_quaternion(y, cmd, drive, prm, h, yn, k, s, n)
        for c in range(SL):
            y[c] = yn[c]


@njit_inline
def block_work(state_size):
    """Floats of scratch :func:`advance_block` needs for a block of ``state_size`` rows."""
    return (6 * state_size + SCRATCH) * L


@njit_parallel
def advance_blocks(y, cmd, drive, prm, h, n_steps, rk4, chunks, count):
    """``count`` vehicles in blocks (the rows of y (nb, S LANES), cmd, drive, prm) advanced in
    place, in ``chunks`` runs of blocks on numba's threads; each vehicle is computed alone, so the
    result does not depend on how many fly beside it or on the threads."""
    nb = y.shape[0]
    size = (nb + chunks - 1) // chunks
    for c in prange(chunks):
        work = np.zeros(block_work(y.shape[1] // L))
        lo = np.int64(c) * size
        for b in range(lo, min(nb, lo + size)):
            advance_block(y[b], cmd[b], drive[b], prm[b], h, n_steps, rk4, work, min(L, count - b * L))


def advance_rows(states: np.ndarray, cmds: np.ndarray, winds: np.ndarray, prm: np.ndarray, h: float, n_steps: int,
                 rk4: bool) -> None:
    """Rows of vehicles advanced in place (a convenience for scripts and tests): ``states`` (B, 13 + N)
    under held commands (B, N) and winds (B, 3), ``prm`` (B, P) each vehicle's parameter row."""
    B = states.shape[0]
    drive = np.zeros((B, DRIVE))
    drive[:, D_WIND : D_WIND + 9] = np.tile(np.asarray(winds, float).reshape(B, 3), 3)
    y = to_blocks(states)
    advance_blocks(y, to_blocks(cmds), to_blocks(drive), to_blocks(prm), h, n_steps, rk4, 1, B)
    states[:] = from_blocks(y, B)
