"""The cascade's inner loops for one vehicle, compiled: body rates -> torque -> allocation -> rotor commands.

Steps 5-8 of :mod:`mjrotor.control.position_cascade` (the rate loop, the saturating allocator of
:mod:`mjrotor.control.allocator`, the motor-lag lead and the yaw-reaction feedforward) as
module-level functions of one vehicle, written in numba's nopython subset (:mod:`mjrotor.util.jit`):
scalars, loops and indexing, so that numba compiles them into the learning environments' fused
step (:mod:`mjrotor.envs.kernel`), the whole cascade (:mod:`mjrotor.control.outer`) and the
closed loop flown inside the engine's stepping (:mod:`mjrotor.control.loop`).

:meth:`CascadeController.rate_commands <mjrotor.control.position_cascade.CascadeController.rate_commands>`
(and with it ``attitude_commands`` and the environments' ``ctbr`` and ``cta`` modes) calls
:func:`rate_commands_batch`; this is the one implementation of those steps. The numbers it
reads are the controller's own: :func:`constants` packs the gains, the inertia, the allocator's
pseudo-inverses and slide directions, the lag lead's factors, the feedforward's rows and the
outer loops' constants, all computed once by :class:`~mjrotor.control.allocator.Allocator` and
:class:`~mjrotor.control.position_cascade.CascadeController`, into one flat row of floats. Every
sum runs over the rotors in rotor order, the first term alone: a vehicle's commands do not
depend on which path or batch computed them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..util.jit import njit, njit_inline, njit_parallel, prange

# --- the packed row: a header, then blocks at the offsets the header holds -----------------------
C_N = 0  # rotors
C_NA = 1  # active rotors
C_FLAGS = 2  # CF_* bits
C_N_ROWS = 3  # the allocator's independent rows
C_N_TOP = 4  # of Fz, Tphi, Ttheta, those it can set
C_N_LATER = 5  # the lower-priority controls (Fx, Fy, Tpsi) it can set
C_RATE_GAIN = 6  # 3: 1/s
C_INERTIA = 9  # 9: kg m^2, row-major
O_GYRO = 18  # offsets of: the rotors' momentum matrix G (3 x N), rotor-major per row
O_ACT = 19  # the active rotors' indices (NA)
O_K = 20  # lag lead: k up (NA)
O_K_DOWN = 21  # k down (NA)
O_TOP = 22  # the box: w_max^2 (NA)
O_W_TOP = 23  # sqrt of it (NA)
O_MIX = 24  # P (NA x 6)
O_ROWS = 25  # the independent rows (N_ROWS)
O_TOPS = 26  # the top rows (N_TOP)
O_TOP_MIX = 27  # P_top (NA x 6)
O_LATER = 28  # per later control: j, its Gamma row (NA), its direction d (NA)
O_DIRS = 29  # 6 x NA: the slide direction of each row (0 where it has none)
O_INV = 30  # 6 x NA: their reciprocals (0 for weak entries)
O_RJ = 31  # feedforward: P_i J_i a_iz (NA)
O_RD = 32  # P_i d_i a_iz (NA)
O_THRUST_ROWS = 33  # Fz, Tphi, Ttheta rows of Gamma per active rotor (3 x NA)
O_R_UP = 34  # 1 / tau_up (NA)
O_R_DOWN = 35  # 1 / tau_down (NA)
# the outer loops (steps 1-4, mjrotor.control.outer)
C_MASS = 36  # kg
C_GRAVITY = 37  # m/s^2
C_VEL_GAIN_XY = 38  # 1/s
C_VEL_GAIN_Z = 39  # 1/s
C_ACC_XY = 40  # m/s^2, the horizontal acceleration limit
C_ACC_UP = 41  # m/s^2
C_ACC_DOWN = 42  # m/s^2
C_TAN_TILT = 43  # tan of the largest tilt the position loop may ask for
C_LAW_XY = 44  # 5: the horizontal position law (gain, linear, 2 a, linear / 2, cap)
C_LAW_Z = 49  # 5: the vertical position law
C_LAW_ATT = 54  # 15: the attitude laws (roll, pitch, yaw)
O_DEAD = 69  # offset of: the failed rotors, their count then (index, the wrench per Omega (6)) each
C_LENGTH = 70  # the row's length
HEADER = 71
CF_OMEGA, CF_REACT, CF_DIAGONAL, CF_FULL = 1, 2, 4, 8

# an allocated Omega below this fraction of w_max^2 is the allocator's rounding: 0 (its square root
# would turn rounding noise of 1e-10 rad^2/s^2 into 1e-5 rad/s)
ROUNDING = 1e-12
REGULARISATION = 1e-12  # relative to the trace: the least-norm solve of step 8 with an A of lower rank
WORK = 8  # scratch rows of NA the functions below use (:func:`work_size`)


def work_size(n_rotors: int) -> int:
    """Floats of scratch one vehicle needs."""
    return WORK * n_rotors


def constants(controller: Any) -> np.ndarray:
    """A :class:`~mjrotor.control.position_cascade.CascadeController`'s numbers for steps 5-8,
    packed into one row (the layout above)."""
    c = controller
    al = c.allocator
    N, act = c.n_rotors, list(c._act)
    NA = len(act)
    blocks: list[tuple[int, np.ndarray]] = []
    head = np.zeros(HEADER)
    head[C_N], head[C_NA] = N, NA
    head[C_FLAGS] = (CF_OMEGA if c._omega else 0) | (CF_REACT if c._react else 0) | (
        CF_DIAGONAL if c._diagonal_inertia else 0) | (CF_FULL if c.full_actuation else 0)
    head[C_N_ROWS], head[C_N_TOP], head[C_N_LATER] = len(al.rows), len(al._top), len(al._later)
    head[C_RATE_GAIN : C_RATE_GAIN + 3] = c._c.rate_gain
    head[C_INERTIA : C_INERTIA + 9] = np.asarray(c._c.inertia, float).ravel()
    k = c._c
    head[C_MASS], head[C_GRAVITY] = k.mass, k.gravity
    head[C_VEL_GAIN_XY], head[C_VEL_GAIN_Z] = k.velocity_gain_xy, k.velocity_gain_z
    head[C_ACC_XY], head[C_ACC_UP], head[C_ACC_DOWN], head[C_TAN_TILT] = (k.acc_xy_max, k.acc_up_max,
                                                                          k.acc_down_max, k.tan_tilt_max)
    for at, law in ((C_LAW_XY, k.position_xy), (C_LAW_Z, k.position_z), (C_LAW_ATT, k.attitude[0]),
                    (C_LAW_ATT + 5, k.attitude[1]), (C_LAW_ATT + 10, k.attitude[2])):
        head[at : at + 5] = law.gain, law.linear, law.twice_accel, law.half_linear, law.cap
    dead = [np.concatenate([[i], np.asarray(c._dead_cols[:, j], float)]) for j, i in enumerate(c._dead)]
    later = np.concatenate([np.concatenate([[j], row, d]) for j, row, d in al._later]) if al._later else np.zeros(0)
    dirs, inv = np.zeros((6, NA)), np.zeros((6, NA))
    for j, d in al._dirs.items():
        dirs[j], inv[j] = d, al._inv[j]
    react = c._react
    zeros = np.zeros(NA)
    blocks = [
        (O_GYRO, np.asarray(c._gyro, float).ravel()),
        (O_ACT, np.asarray(act, float)),
        (O_K, np.asarray(c._k, float)),
        (O_K_DOWN, np.asarray(c._k_down, float)),
        (O_TOP, np.asarray(c._top, float)),
        (O_W_TOP, np.sqrt(np.asarray(c._top, float))),
        (O_MIX, al.mix.ravel()),
        (O_ROWS, np.asarray(al.rows, float)),
        (O_TOPS, np.asarray(al._top, float)),
        (O_TOP_MIX, al.top_mix.ravel()),
        (O_LATER, later),
        (O_DIRS, dirs.ravel()),
        (O_INV, inv.ravel()),
        (O_RJ, np.asarray(c._rj, float) if react else zeros),
        (O_RD, np.asarray(c._rd, float) if react else zeros),
        (O_THRUST_ROWS, np.asarray(c._thrust_rows, float).ravel() if react else np.zeros(3 * NA)),
        (O_R_UP, np.asarray(c._r_up, float) if react else zeros),
        (O_R_DOWN, np.asarray(c._r_down, float) if react else zeros),
        (O_DEAD, np.concatenate([[len(dead)], *dead])),
    ]
    parts, at = [head], HEADER
    for slot, values in blocks:
        head[slot] = at
        parts.append(values)
        at += values.size
    head[C_LENGTH] = at
    return np.ascontiguousarray(np.concatenate(parts))


@njit_inline
def rotor_momentum(ctl, oa):
    """The rotors' angular momentum h = G sqrt(Omega) (3; G the controller's gyroscopic rows) from
    the measured Omega ``oa`` (N), each row summed in rotor order, its first term alone."""
    n = int(ctl[C_N])
    g = int(ctl[O_GYRO])
    hx = hy = hz = 0.0
    for i in range(n):
        sq = math.sqrt(max(oa[i], 0.0))
        if i == 0:
            hx, hy, hz = ctl[g] * sq, ctl[g + n] * sq, ctl[g + 2 * n] * sq
        else:
            hx = hx + ctl[g + i] * sq
            hy = hy + ctl[g + n + i] * sq
            hz = hz + ctl[g + 2 * n + i] * sq
    return hx, hy, hz


@njit_inline
def rate_torque(ctl, w0, w1, w2, s0, s1, s2, hx, hy, hz):
    """Step 5: the torque for the body rates w, their setpoint s and the rotors' momentum h."""
    kw0, kw1, kw2 = ctl[C_RATE_GAIN], ctl[C_RATE_GAIN + 1], ctl[C_RATE_GAIN + 2]
    I = C_INERTIA
    al0, al1, al2 = kw0 * (s0 - w0), kw1 * (s1 - w1), kw2 * (s2 - w2)
    if (int(ctl[C_FLAGS]) & CF_DIAGONAL) != 0:
        i00, i11, i22 = ctl[I], ctl[I + 4], ctl[I + 8]
        Lx, Ly, Lz = i00 * w0 + hx, i11 * w1 + hy, i22 * w2 + hz
        tx = i00 * al0 + (w1 * Lz - w2 * Ly)
        ty = i11 * al1 + (w2 * Lx - w0 * Lz)
        tz = i22 * al2 + (w0 * Ly - w1 * Lx)
        return tx, ty, tz
    i00, i01, i02, i10, i11, i12, i20, i21, i22 = (ctl[I], ctl[I + 1], ctl[I + 2], ctl[I + 3], ctl[I + 4],
                                                   ctl[I + 5], ctl[I + 6], ctl[I + 7], ctl[I + 8])
    Lx = i00 * w0 + i01 * w1 + i02 * w2 + hx
    Ly = i10 * w0 + i11 * w1 + i12 * w2 + hy
    Lz = i20 * w0 + i21 * w1 + i22 * w2 + hz
    tx = i00 * al0 + i01 * al1 + i02 * al2 + (w1 * Lz - w2 * Ly)
    ty = i10 * al0 + i11 * al1 + i12 * al2 + (w2 * Lx - w0 * Lz)
    tz = i20 * al0 + i21 * al1 + i22 * al2 + (w0 * Ly - w1 * Lx)
    return tx, ty, tz


@njit_inline
def _slide_gain(ctl, om, o, j, na):
    """The allocator's gain (Allocator._gain): k_min + k_max over the rotors outside [0, w_max^2];
    Omega of the active rotors at ``om[o:o + na]``."""
    inv, top = int(ctl[O_INV]) + j * na, int(ctl[O_TOP])
    kmin = kmax = 0.0
    for i in range(na):
        x = om[o + i]
        excess = min(x, 0.0) + max(x - ctl[top + i], 0.0)
        k = -excess * ctl[inv + i]
        kmin = min(kmin, k)
        kmax = max(kmax, k)
    return kmin + kmax


@njit
def _slide(ctl, om, o, j, na):
    """Desaturate along row j's direction: once, then by half the gain again (Allocator._slide)."""
    col = int(ctl[O_DIRS]) + j * na
    g = _slide_gain(ctl, om, o, j, na)
    for i in range(na):
        om[o + i] = om[o + i] + g * ctl[col + i]
    g = 0.5 * _slide_gain(ctl, om, o, j, na)
    for i in range(na):
        om[o + i] = om[o + i] + g * ctl[col + i]


@njit_inline
def allocate(ctl, u, om, o):
    """Step 6: Omega of the active rotors (into ``om[o:o + NA]``) for the demand u (6) within
    [0, w_max^2]: the pseudo-inverse, or sequential desaturation where a rotor leaves its box
    (:meth:`~mjrotor.control.allocator.Allocator.allocate_t`, one vehicle). Returns whether the
    pseudo-inverse was inside the box. (Offsets into one scratch array, no slices: a slice in
    compiled code is a new array view, counted by reference, and costs more than the arithmetic.)"""
    na = int(ctl[C_NA])
    mix, rows, n_rows = int(ctl[O_MIX]), int(ctl[O_ROWS]), int(ctl[C_N_ROWS])
    top = int(ctl[O_TOP])
    ok = True
    for i in range(na):
        acc = 0.0
        for r in range(n_rows):
            j = int(ctl[rows + r])
            term = ctl[mix + 6 * i + j] * u[j]
            acc = term if r == 0 else acc + term
        om[o + i] = acc
        if not (acc >= 0.0 and acc <= ctl[top + i]):
            ok = False
    if ok:
        return True
    tmix, tops, n_top = int(ctl[O_TOP_MIX]), int(ctl[O_TOPS]), int(ctl[C_N_TOP])
    for i in range(na):
        acc = 0.0
        for r in range(n_top):
            j = int(ctl[tops + r])
            term = ctl[tmix + 6 * i + j] * u[j]
            acc = term if r == 0 else acc + term
        om[o + i] = acc
    for r in range(n_top):
        _slide(ctl, om, o, int(ctl[tops + r]), na)
    at = int(ctl[O_LATER])
    for _ in range(int(ctl[C_N_LATER])):
        j = int(ctl[at])
        row, d = at + 1, at + 1 + na
        have = om[o] * ctl[row]
        for i in range(1, na):
            have = have + om[o + i] * ctl[row + i]
        miss = u[j] - have
        for i in range(na):
            om[o + i] = om[o + i] + miss * ctl[d + i]
        _slide(ctl, om, o, j, na)
        at += 1 + 2 * na
    for i in range(na):
        om[o + i] = min(max(om[o + i], 0.0), ctl[top + i])
    return False


@njit_inline
def _cholesky4_first_column(a00, a01, a02, a03, a11, a12, a13, a22, a23, a33):
    """M^-1 e_1 of a symmetric 4 x 4 matrix by Cholesky, and whether M is positive definite; where
    it is not, the substitutes of the controller's batch path (a pivot of 1) and False."""
    ok = a00 > 0.0
    l00 = math.sqrt(a00 if ok else 1.0)
    l10, l20, l30 = a01 / l00, a02 / l00, a03 / l00
    d1 = a11 - l10 * l10
    ok = ok and d1 > 0.0
    l11 = math.sqrt(d1 if ok else 1.0)
    l21, l31 = (a12 - l20 * l10) / l11, (a13 - l30 * l10) / l11
    d2 = a22 - l20 * l20 - l21 * l21
    ok = ok and d2 > 0.0
    l22 = math.sqrt(d2 if ok else 1.0)
    l32 = (a23 - l30 * l20 - l31 * l21) / l22
    d3 = a33 - l30 * l30 - l31 * l31 - l32 * l32
    ok = ok and d3 > 0.0
    l33 = math.sqrt(d3 if ok else 1.0)
    z0 = 1.0 / l00
    z1 = -l10 * z0 / l11
    z2 = -(l20 * z0 + l21 * z1) / l22
    z3 = -(l30 * z0 + l31 * z1 + l32 * z2) / l33
    y3 = z3 / l33
    y2 = (z2 - l32 * y3) / l22
    y1 = (z1 - l21 * y2 - l31 * y3) / l11
    y0 = (z0 - l10 * y1 - l20 * y2 - l30 * y3) / l00
    return ok, y0, y1, y2, y3


@njit_inline
def _reaction_feedforward(ctl, work, na):
    """Step 8: w_cmd moved by the least change that makes the coming tick's yaw torque the
    allocation's and leaves thrust, roll and pitch torque unchanged to first order (A A^T
    accumulated in one pass over the rotors, a 4 x 4 Cholesky), scaled back where a rotor would
    leave [0, w_max]. ``work`` holds Omega_des,
    w_act and w_cmd (changed in place) at 0, na and 2 na, and gets the rows r0..r3 and the change
    at 3 na .. 8 na."""
    rj, rd, rows = int(ctl[O_RJ]), int(ctl[O_RD]), int(ctl[O_THRUST_ROWS])
    r_up, r_down, w_top = int(ctl[O_R_UP]), int(ctl[O_R_DOWN]), int(ctl[O_W_TOP])
    DES, WA, WC, R0, R1, R2, R3, DELTA = 0, na, 2 * na, 3 * na, 4 * na, 5 * na, 6 * na, 7 * na
    for i in range(na):
        rate = ctl[r_up + i] if work[WC + i] >= work[WA + i] else ctl[r_down + i]
        work[R0 + i] = ctl[rj + i] * rate
        c2 = 2.0 * work[WC + i]
        work[R1 + i] = ctl[rows + i] * c2
        work[R2 + i] = ctl[rows + na + i] * c2
        work[R3 + i] = ctl[rows + 2 * na + i] * c2
    error = 0.0
    m00 = m01 = m02 = m03 = m11 = m12 = m13 = m22 = m23 = m33 = 0.0
    for i in range(na):  # one pass over the rotors, in rotor order
        a, c = work[WA + i], work[WC + i]
        r0, r1, r2, r3 = work[R0 + i], work[R1 + i], work[R2 + i], work[R3 + i]
        error = error + (ctl[rd + i] * (work[DES + i] - a * a) - r0 * (c - a))
        m00, m01, m02, m03 = m00 + r0 * r0, m01 + r0 * r1, m02 + r0 * r2, m03 + r0 * r3
        m11, m12, m13 = m11 + r1 * r1, m12 + r1 * r2, m13 + r1 * r3
        m22, m23, m33 = m22 + r2 * r2, m23 + r2 * r3, m33 + r3 * r3
    lam = REGULARISATION * (m00 + m11 + m22 + m33)
    ok, y0, y1, y2, y3 = _cholesky4_first_column(m00 + lam, m01, m02, m03, m11 + lam, m12, m13, m22 + lam, m23,
                                                 m33 + lam)
    e = error if ok else 0.0
    ey0, ey1, ey2, ey3 = e * y0, e * y1, e * y2, e * y3
    scale = math.inf
    for i in range(na):
        dl = work[R0 + i] * ey0 + work[R1 + i] * ey1 + work[R2 + i] * ey2 + work[R3 + i] * ey3
        work[DELTA + i] = dl
        if dl > 0.0:
            scale = min(scale, (ctl[w_top + i] - work[WC + i]) / dl)
        elif dl < 0.0:
            scale = min(scale, -work[WC + i] / dl)
    scale = max(min(1.0, scale), 0.0)
    for i in range(na):
        work[WC + i] = work[WC + i] + scale * work[DELTA + i]


@njit
def rotor_commands(ctl, u, oa, out, work):
    """Steps 6-8: the demand u (6: Fx Fy Fz Tphi Ttheta Tpsi) and the measured Omega ``oa`` (N)
    -> the rotor commands Omega (``out``, N; 0 for a failed rotor). ``work``: :func:`work_size`
    floats; Omega_des is left in its first NA. Compiled once and called (not inlined) by
    :func:`rate_command` and :func:`mjrotor.control.outer.cascade_command`: the steps inside are
    inlined into it, so that numba compiles the allocator once (:mod:`mjrotor.util.jit`)."""
    n, na = int(ctl[C_N]), int(ctl[C_NA])
    flags = int(ctl[C_FLAGS])
    act, k_up, k_down, top = int(ctl[O_ACT]), int(ctl[O_K]), int(ctl[O_K_DOWN]), int(ctl[O_TOP])
    DES, WA, WC = 0, na, 2 * na
    allocate(ctl, u, work, DES)
    for i in range(n):
        out[i] = 0.0
    if (flags & CF_OMEGA) != 0:  # the motor lags w: lead in w
        for j in range(na):
            a = math.sqrt(max(oa[int(ctl[act + j])], 0.0))
            d = work[DES + j]
            wd = math.sqrt(d if d > ROUNDING * ctl[top + j] else 0.0)
            k = ctl[k_up + j] if wd >= a else ctl[k_down + j]
            work[WA + j], work[WC + j] = a, a + k * (wd - a)
        if (flags & CF_REACT) != 0:
            _reaction_feedforward(ctl, work, na)
        for j in range(na):
            v = max(work[WC + j], 0.0)
            out[int(ctl[act + j])] = min(v * v, ctl[top + j])
        return
    for j in range(na):
        i = int(ctl[act + j])
        a = oa[i]
        out[i] = min(max(a + ctl[k_up + j] * (work[DES + j] - a), 0.0), ctl[top + j])


@njit
def rate_command(ctl, w0, w1, w2, thrust, s0, s1, s2, oa, u, out, work):
    """Steps 5-8 for one vehicle: body rates w (rad/s), a collective thrust (N) and body-rate
    setpoints s (rad/s), the measured Omega ``oa`` (N) -> rotor commands ``out`` (N). ``u`` (6)
    receives the demand [0 0 Fz Tphi Ttheta Tpsi], ``work`` (:func:`work_size`) Omega_des first.
    Compiled once and called (not inlined) by the batch paths below and the environments' fused
    step: the steps inside it are inlined into it, and one call per vehicle and tick costs little
    beside them, where an inlined copy in every caller multiplied numba's compile time."""
    hx, hy, hz = rotor_momentum(ctl, oa)
    tx, ty, tz = rate_torque(ctl, w0, w1, w2, s0, s1, s2, hx, hy, hz)
    u[0], u[1], u[2], u[3], u[4], u[5] = 0.0, 0.0, thrust, tx, ty, tz
    rotor_commands(ctl, u, oa, out, work)


@njit_parallel
def rate_commands_batch(ctl, omega, thrust, rates, oa, out, demand, work):
    """:func:`rate_command` for B vehicles on numba's threads: omega (B, 3), thrust (B,), rates
    (B, 3), oa (B, N) -> out (B, N); demand (B, 6) and work (B, :func:`work_size`) scratch."""
    for b in prange(omega.shape[0]):
        rate_command(ctl, omega[b, 0], omega[b, 1], omega[b, 2], thrust[b], rates[b, 0], rates[b, 1], rates[b, 2],
                     oa[b], demand[b], out[b], work[b])


@njit
def rate_commands_serial(ctl, omega, thrust, rates, oa, out, demand, work):
    """:func:`rate_commands_batch` on one thread (no thread start: one vehicle)."""
    for b in range(omega.shape[0]):
        rate_command(ctl, omega[b, 0], omega[b, 1], omega[b, 2], thrust[b], rates[b, 0], rates[b, 1], rates[b, 2],
                     oa[b], demand[b], out[b], work[b])
