"""Cascaded multirotor controller for any airframe: position -> velocity -> attitude -> rate.

One text of math serves one vehicle (Python floats, fast) and a batch (numpy arrays (B,), one
call, no loop over vehicles); see :mod:`mjrotor.control.ops`. Each control period:

1. position error -> velocity setpoint by a square-root law (linear near the setpoint, then
   sqrt(2 a d): it decelerates within the acceleration limit, so large steps do not overshoot),
   plus the reference velocity;
2. velocity error -> acceleration setpoint (plus the reference acceleration), limited to
   g tan(tilt_max) horizontally; desired force f = m (a_sp + g e3);
3. desired attitude R_d: body z along f, heading from the reference yaw (geometric construction,
   Lee et al. 2010); collective thrust Fz = f . R e3. A fully actuated frame (rank 6, e.g.
   hex_tilted) also gets the lateral body forces R^T f, so it translates without waiting for tilt;
4. attitude error phi = log(R_d^T R) (rotation vector) -> body-rate setpoint by a square-root
   law within the angular acceleration each axis has at hover, plus the yaw-rate reference;
5. rate error -> angular acceleration -> torque T = I alpha + omega x I omega + omega x h
   (h the rotors' angular momentum: cancels the gyroscopic torque of eq. 10);
6. [Fx Fy Fz Tphi Ttheta Tpsi] -> Omega_des in [0, w_max^2] by the saturating allocator
   (eq. 20 with limits; yaw gives way first);
7. motor-lag compensation: Omega_cmd = Omega_act + k (Omega_des - Omega_act), clipped to
   [0, w_max^2], Omega_act the measured (lagged) rotor speeds (for the motor on w, the same in w:
   w_cmd = w_act + k (w_des - w_act), k from the spin-up or spin-down constant), so every rotor follows Omega_des
   with the virtual lag tau_v the gains were designed for (:mod:`mjrotor.control.gains`); a
   rotor asked to change faster than its motor can simply gets its limit command (0 or w_max^2),
   which is the fastest it can go. (Treating that rate limit as a hard box for the allocator
   was tried: it made the allocator raise thrust to honour it, and lost height and yaw.)
8. motor on w with rotor inertia: a rotor spun up or down pushes the body back with
   P_i J_i w_dot_i a_i, and with the lag compensation's rates that reaction dwarfs the change in
   drag torque (about 40x on h6), so the yaw the allocation asked for is not what the body gets.
   On a flat frame the command gets the least change (minimum norm) that makes the yaw torque of
   the coming tick, sum_i P_i (d_i w_i^2 + J_i (w_cmd,i - w_i) / tau_i), the allocation's
   sum_i P_i d_i Omega_des,i while leaving thrust, roll and pitch torque unchanged to first order
   (scaled back where a rotor would leave [0, w_max]). A tilted frame's yaw comes mostly from its
   tilted thrust, whose lag step 7 handles; there the reaction stays a disturbance the rate loop
   rejects (moving the command to cancel it in all three axes was tried: it upset the thrust).

The controller sees only :class:`~mjrotor.types.state.VehicleState`. It is a closed-loop policy for
:meth:`mjrotor.physics.simulator.Simulator.run`: ``period`` and ``__call__(t, state) -> Omega``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from operator import mul
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import cas_columns, cas_matrix
from ..types.state import VehicleState
from ..util.constants import GRAVITY
from ..util.errors import InputError
from . import inner
from .allocator import FX, FY, Allocator
from .gains import Gains, derive_gains
from .ops import SCALAR, VECTOR, SqrtLaw
from .reference import Hold, Reference, ReferenceSample

EPS = 1e-12
# an allocated Omega below this fraction of w_max^2 is the allocator's rounding: 0 (its square root
# would turn rounding noise of 1e-10 rad^2/s^2 into 1e-5 rad/s, and paths that round differently apart)
ROUNDING = 1e-12
REGULARISATION = 1e-12  # relative to the trace: the least-norm solve of step 8 with an A of lower rank
CONTROL_PERIOD = 0.002  # s: 500 Hz


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """sum_i a[i] b[i] over the leading (rotor) axis, in rotor order: elementwise over the batch,
    so that every vehicle gets the same rounding whatever the batch size (BLAS's and numpy's
    reductions change their order with the shape)."""
    out = a[0] * b[0]
    for i in range(1, len(b)):
        out = out + a[i] * b[i]
    return out


def _products(x: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """matrix (k, N) times x (N, B) -> (k, B), each row by :func:`_dot`."""
    return np.stack([_dot(row, x) for row in matrix])


def _cholesky4_first_column_batch(a00, a01, a02, a03, a11, a12, a13, a22, a23, a33) -> tuple:
    """:func:`mjrotor.control.inner._cholesky4_first_column` on (B,) arrays: (positive definite (B,), (y0, y1, y2, y3));
    where a matrix is not positive definite, its column is 0."""
    sqrt, where = np.sqrt, np.where
    ok = a00 > 0.0
    l00 = sqrt(where(ok, a00, 1.0))
    l10, l20, l30 = a01 / l00, a02 / l00, a03 / l00
    d1 = a11 - l10 * l10
    ok &= d1 > 0.0
    l11 = sqrt(where(ok, d1, 1.0))
    l21, l31 = (a12 - l20 * l10) / l11, (a13 - l30 * l10) / l11
    d2 = a22 - l20 * l20 - l21 * l21
    ok &= d2 > 0.0
    l22 = sqrt(where(ok, d2, 1.0))
    l32 = (a23 - l30 * l20 - l31 * l21) / l22
    d3 = a33 - l30 * l30 - l31 * l31 - l32 * l32
    ok &= d3 > 0.0
    l33 = sqrt(where(ok, d3, 1.0))
    z0 = 1.0 / l00
    z1 = -l10 * z0 / l11
    z2 = -(l20 * z0 + l21 * z1) / l22
    z3 = -(l30 * z0 + l31 * z1 + l32 * z2) / l33
    y3 = z3 / l33
    y2 = (z2 - l32 * y3) / l22
    y1 = (z1 - l21 * y2 - l31 * y3) / l11
    y0 = (z0 - l10 * y1 - l20 * y2 - l30 * y3) / l00
    return ok, (y0, y1, y2, y3)


@dataclass(frozen=True, slots=True)
class CascadeConstants:
    """What each call of the cascade reads (:meth:`CascadeController._core`), from the gains and the
    airframe (SI). Per-axis triples are (roll, pitch, yaw) = body (x, y, z)."""

    mass: float  # kg
    gravity: float  # m/s^2
    position_xy: SqrtLaw  # horizontal position error (m) -> speed setpoint (m/s), within acc_xy_max / 2
    position_z: SqrtLaw  # vertical position error (m) -> climb-rate setpoint (m/s)
    velocity_gain_xy: float  # 1/s, velocity error -> acceleration setpoint
    velocity_gain_z: float  # 1/s
    acc_xy_max: float  # m/s^2, horizontal acceleration limit (g tan(tilt_max))
    acc_up_max: float  # m/s^2
    acc_down_max: float  # m/s^2
    tan_tilt_max: float  # tan of the largest tilt the position loop may ask for
    attitude: tuple[SqrtLaw, SqrtLaw, SqrtLaw]  # attitude error (rad) -> body-rate setpoint (rad/s)
    rate_gain: tuple[float, float, float]  # 1/s, body-rate error -> angular acceleration
    inertia: tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]  # kg m^2

    @classmethod
    def of(cls, airframe: Airframe, g: Gains) -> CascadeConstants:
        laws = [SqrtLaw.of(float(g.att[i]), 0.5 * float(g.ang_acc_max[i]), float(g.rate_max[i])) for i in range(3)]
        I = [[float(x) for x in row] for row in airframe.inertia]
        return cls(
            mass=airframe.mass,
            gravity=GRAVITY,
            position_xy=SqrtLaw.of(g.pos_xy, 0.5 * g.acc_xy_max, g.vel_xy_max),
            position_z=SqrtLaw.of(g.pos_z, 0.5 * min(g.acc_up_max, g.acc_down_max), g.vel_z_max),
            velocity_gain_xy=g.vel_xy,
            velocity_gain_z=g.vel_z,
            acc_xy_max=g.acc_xy_max,
            acc_up_max=g.acc_up_max,
            acc_down_max=g.acc_down_max,
            tan_tilt_max=math.tan(g.tilt_max),
            attitude=(laws[0], laws[1], laws[2]),
            rate_gain=(float(g.rate[0]), float(g.rate[1]), float(g.rate[2])),
            inertia=((I[0][0], I[0][1], I[0][2]), (I[1][0], I[1][1], I[1][2]), (I[2][0], I[2][1], I[2][2])),
        )


class CascadeController:
    """Position controller with gains derived from the airframe (see module docstring).

    ``reference``: a :class:`~mjrotor.control.reference.Reference` (default: hold the position
    (0, 0, 1)). ``period``: control period in s (default 0.002, 500 Hz). ``gain_options`` go to
    :func:`~mjrotor.control.gains.derive_gains`; after a rotor failure the gains are derived again
    with ``max_overdrive=failure_overdrive`` (default 1: no overdrive, the plain motor lag).
    """

    def __init__(
        self,
        airframe: Airframe,
        reference: Reference | None = None,
        *,
        period: float = CONTROL_PERIOD,
        gains: Gains | None = None,
        failure_overdrive: float = 1.0,
        **gain_options: Any,
    ) -> None:
        self.airframe = airframe
        self.period = float(period)
        self.failure_overdrive = float(failure_overdrive)
        self._gain_options = gain_options
        self.reference = reference or Hold((0.0, 0.0, 1.0))
        self.gamma = cas_matrix(airframe)
        self.allocator = Allocator(self.gamma, airframe.omega_max**2, name=airframe.name)
        self.allocator.require_control()
        self.n_rotors = airframe.n_rotors
        self.full_actuation = FX in self.allocator.rows and FY in self.allocator.rows
        I = airframe.inertia
        self._diagonal_inertia = not np.any(I - np.diag(np.diag(I)))
        # rotor angular momentum h = G w = sum_i J_i s_i w_i a_i, s_i = -P_i (eq. 10 generalised)
        self._gyro = airframe.rotor_momentum_matrix  # (3, N)
        self._gyro_l = [(i, *map(float, self._gyro[:, i])) for i in range(self.n_rotors) if np.any(self._gyro[:, i])]
        self._gyro_flat = not np.any(self._gyro[:2])
        self._gz_all = [float(x) for x in self._gyro[2]]  # every rotor's, failed ones too (they still spin down)
        self._yaw, self._cy, self._sy = 0.0, 1.0, 0.0
        self.last_u: Any = None  # last demanded [Fx Fy Fz Tphi Ttheta Tpsi]
        self.last_omega2_des: Any = None  # last Omega_des (before the lag compensation), active rotors
        self._inner: Any = None  # (control.inner.constants, the active rotors and gains they were packed for)
        self.set_gains(gains or derive_gains(airframe, self.period, **gain_options))

    def set_gains(self, gains: Gains) -> None:
        """Use ``gains`` from the next call on (the constants of :meth:`_core` and the overdrive)."""
        self.gains = gains
        self._c = CascadeConstants.of(self.airframe, gains)
        self._rebuild_lag()

    # -- rotor failure ------------------------------------------------------------------------
    def fail_rotor(self, rotor: int) -> None:
        """Rebuild the allocation without rotor ``rotor`` (0-based), as failure detection would.

        Raises :class:`~mjrotor.util.errors.ControlError` when the rotors left cannot control the
        vehicle; the message names the controls that are lost."""
        self.allocator.fail(rotor)
        self.full_actuation = FX in self.allocator.rows and FY in self.allocator.rows
        # the rotors left carry more and have less headroom: stop overdriving them (by default) and
        # re-derive the gains for their own, slower lag
        options = {**self._gain_options, "max_overdrive": self.failure_overdrive}
        self.set_gains(derive_gains(self.airframe, self.period, **options))

    def _rebuild_lag(self) -> None:
        act = list(self.allocator.active)
        k = self.gains.overdrive[act]
        k_down = self.gains.overdrive_down[act]
        top = self.allocator.box_max
        self._act = act
        self._k = k
        self._k_down = k_down
        self._top = top
        self._w_top = np.sqrt(top)
        self._omega = self.gains.lag_on_omega
        self._lag_l = [(i, float(a), float(b), float(t)) for i, a, b, t in zip(act, k, k_down, top, strict=True)]
        # failed rotors (switched off): the wrench they still give per w_i^2 while they spin down; on w,
        # a free-wheeling rotor's drag torque is not passed to the body (b a_i and b r_i x a_i only)
        af = self.airframe
        self._dead = list(self.allocator.failed)
        drag = np.zeros(af.n_rotors) if self._omega else af.d
        thrust = cas_columns(af.positions, af.axes, af.spins, af.b, drag)  # (6, N)
        self._dead_cols = thrust[:, self._dead]
        self._dead_l = [(i, [float(x) for x in thrust[:, i]]) for i in self._dead]
        # the yaw reaction of the motors on w (step 8): P_i J_i a_i,z, P_i d_i a_i,z, 1/tau up and down
        yaw_j = af.spins * af.rotor_inertias * af.axes[:, 2]
        flat = bool(np.all(af.axes[act, :2] == 0.0))
        self._react = self._omega and flat and bool(np.any(yaw_j[act]))
        if self._react:
            props = [af.rotors[i].propulsion for i in act]
            self._rj = yaw_j[act]
            self._rd = (af.spins * af.d * af.axes[:, 2])[act]
            self._thrust_rows = self.gamma[2:5][:, act]  # Fz, Tphi, Ttheta per w_i^2
            self._r_up = np.array([1.0 / p.tau_up for p in props])
            self._r_down = np.array([1.0 / p.tau_down for p in props])
            self._rj_l, self._rd_l = self._rj.tolist(), self._rd.tolist()
            self._r_up_l, self._r_down_l = self._r_up.tolist(), self._r_down.tolist()
            self._thrust_rows_l = self._thrust_rows.tolist()
            self._w_top_l = np.sqrt(top).tolist()
        self._lo_l = [0.0] * len(act)
        self._hi_l = [float(t) for t in top]
        self._all_active = len(act) == self.n_rotors

    # -- the policy -----------------------------------------------------------------------------
    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        return self.command(state, self.reference.evaluate(t))

    def command(self, state: VehicleState, ref: ReferenceSample) -> np.ndarray:
        """Omega (N,) or (B, N) for ``state`` (one vehicle or a batch) and a reference sample
        (its fields floats, or (B,) arrays for a batch)."""
        if np.ndim(state.position) == 1:
            return self._command_one(state, ref)
        return self._command_batch(state, ref)

    def _command_one(self, state: VehicleState, ref: ReferenceSample) -> np.ndarray:
        s = (*state.position.tolist(), *state.quaternion.tolist(), *state.velocity.tolist(),
             *state.omega_body.tolist())
        oa = state.rotor_omega2.tolist()
        sqrt = math.sqrt
        hx = hy = hz = 0.0
        if self._gyro_flat:
            if min(oa) >= 0.0:
                hz = sum(map(mul, self._gz_all, map(sqrt, oa)))
        else:
            for i, gx, gy, gz in self._gyro_l:
                o = oa[i]
                w = sqrt(o if o > 0.0 else 0.0)
                hx, hy, hz = hx + gx * w, hy + gy * w, hz + gz * w
        yaw = ref.yaw
        if yaw != self._yaw:  # cos/sin of the reference yaw, cached while it holds
            self._yaw, self._cy, self._sy = yaw, math.cos(yaw), math.sin(yaw)
        u = self._core(SCALAR, s, ref, self._cy, self._sy, hx, hy, hz)
        for i, col in self._dead_l:  # a failed rotor still spins down: its thrust is not the allocation's
            o = oa[i] if oa[i] > 0.0 else 0.0
            u = [x - c * o for x, c in zip(u, col, strict=True)]
        des = self.allocator.allocate_list(u, self._lo_l, self._hi_l)
        self.last_u, self.last_omega2_des = u, des
        out = [0.0] * self.n_rotors
        if self._omega:  # the motor lags w: lead in w
            wc = [0.0] * len(des)
            wa = [0.0] * len(des)
            for j, ((i, k_up, k_down, top), d) in enumerate(zip(self._lag_l, des, strict=True)):
                a = sqrt(oa[i] if oa[i] > 0.0 else 0.0)
                w = sqrt(d if d > ROUNDING * top else 0.0)
                wa[j], wc[j] = a, a + (k_up if w >= a else k_down) * (w - a)
            if self._react:  # step 8
                wc = self._reaction_feedforward_one(wa, wc, des)
            for j, (i, _, _, top) in enumerate(self._lag_l):
                v = wc[j]
                v = 0.0 if v < 0.0 else v * v
                out[i] = top if v > top else v
            return np.array(out)
        for (i, k, _, top), d in zip(self._lag_l, des, strict=True):
            a = oa[i]
            v = a + k * (d - a)
            out[i] = 0.0 if v < 0.0 else (top if v > top else v)
        return np.array(out)

    def _command_batch(self, state: VehicleState, ref: ReferenceSample) -> np.ndarray:
        pos, q = np.asarray(state.position, float), np.asarray(state.quaternion, float)
        vel, w = np.asarray(state.velocity, float), np.asarray(state.omega_body, float)
        oa = np.asarray(state.rotor_omega2, float)
        if pos.ndim != 2 or oa.shape != (pos.shape[0], self.n_rotors):
            raise InputError(f"batched state: expected position (B, 3) and rotor_omega2 (B, {self.n_rotors})")
        s = (*pos.T, *q.T, *vel.T, *w.T)
        h = _products(np.sqrt(np.maximum(oa, 0.0)).T, self._gyro).T  # (B, 3)
        u = self._core(VECTOR, s, ref, np.cos(ref.yaw), np.sin(ref.yaw), h[:, 0], h[:, 1], h[:, 2])
        if self._dead_l:  # a failed rotor still spins down: its thrust is not the allocation's
            dead = np.maximum(oa[:, self._dead], 0.0) @ self._dead_cols.T  # (B, 6)
            u = [x - dead[:, k] for k, x in enumerate(u)]
        B = pos.shape[0]
        u_t = np.stack([np.broadcast_to(np.asarray(x, float), (B,)) for x in u], axis=0)  # (6, B)
        return self._rotor_commands(u_t, oa)

    # -- the inner loops alone (a batch): thrust and body rates, thrust and attitude ---------------
    def rate_commands(self, state: VehicleState, thrust: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Omega (B, N) for a collective thrust (B,) N along body z and body-rate setpoints (B, 3)
        rad/s: the rate loop, the allocator, the lag compensation and the yaw-reaction feedforward
        (steps 5-8), the interface a flight controller's rate mode offers."""
        w = np.ascontiguousarray(state.omega_body, dtype=float)
        oa = np.ascontiguousarray(state.rotor_omega2, dtype=float)
        B = w.shape[0]
        thrust = np.ascontiguousarray(np.broadcast_to(np.asarray(thrust, float), (B,)))
        rates = np.ascontiguousarray(rates, dtype=float)
        if self._inner is None or self._inner[1] is not self.allocator.active or self._inner[2] is not self.gains:
            self._inner = (inner.constants(self), self.allocator.active, self.gains)
        out, demand = np.zeros((B, self.n_rotors)), np.empty((B, 6))
        work = np.empty((B, inner.work_size(self.n_rotors)))
        run = inner.rate_commands_serial if B == 1 else inner.rate_commands_batch
        run(self._inner[0], w, thrust, rates, oa, out, demand, work)  # steps 5-8, compiled (control.inner)
        self.last_u, self.last_omega2_des = demand, work[:, : len(self._act)].copy()
        return out

    def attitude_commands(self, state: VehicleState, thrust: np.ndarray, attitude: np.ndarray,
                          yaw_rate: np.ndarray | float = 0.0) -> np.ndarray:
        """Omega (B, N) for a collective thrust (B,) N and desired attitudes R_d (B, 3, 3) (body ->
        E-frame): the attitude loop (step 4) feeding :meth:`rate_commands`'s loops (steps 5-8)."""
        q = np.asarray(state.quaternion, float)
        R = self._rotation(tuple(q.T))
        Rd = np.asarray(attitude, float)
        columns = tuple(Rd[:, i, j] for j in range(3) for i in range(3))  # b1, b2, b3
        w_sp = self._rate_setpoint(VECTOR, R, columns, yaw_rate)
        return self.rate_commands(state, thrust, np.stack(np.broadcast_arrays(*w_sp), axis=1))

    def _rotor_commands(self, u_t: np.ndarray, oa: np.ndarray) -> np.ndarray:
        """Steps 6-8 for a batch: the demanded [Fx Fy Fz Tphi Ttheta Tpsi] (6, B) and the measured
        Omega (B, N) -> the rotor commands Omega (B, N)."""
        B = u_t.shape[1]
        des, _ = self.allocator.allocate_t(u_t)  # (n_active, B)
        a = oa[:, self._act].T
        out = np.zeros((B, self.n_rotors))
        if self._omega:  # the motor lags w: lead in w
            wa = np.sqrt(np.maximum(a, 0.0))
            wd = np.sqrt(np.where(des > ROUNDING * self._top[:, None], des, 0.0))
            k = np.where(wd >= wa, self._k[:, None], self._k_down[:, None])
            wc = wa + k * (wd - wa)
            if self._react:  # step 8
                wc = self._reaction_feedforward(wa, wc, des)
            out[:, self._act] = np.minimum(np.maximum(wc, 0.0) ** 2, self._top[:, None]).T
        else:
            out[:, self._act] = np.minimum(np.maximum(a + self._k[:, None] * (des - a), 0.0), self._top[:, None]).T
        self.last_u, self.last_omega2_des = u_t.T, des.T
        return out

    def _reaction_feedforward(self, wa: np.ndarray, wc: np.ndarray, des: np.ndarray) -> np.ndarray:
        """Step 8 on columns of vehicles (n_active, B): w_cmd moved by the least change that makes the
        coming tick's yaw torque the allocation's, and leaves thrust, roll and pitch torque unchanged
        to first order; scaled back where a rotor would leave [0, w_max]. The one-vehicle path's
        algorithm (A A^T accumulated over the rotors, a 4 x 4 Cholesky), elementwise over vehicles."""
        rate = np.where(wc >= wa, self._r_up[:, None], self._r_down[:, None])
        r0 = self._rj[:, None] * rate  # (n, B): yaw torque per rad/s of command, through the reaction
        error = _dot(self._rd, des) - (_dot(self._rd, wa * wa) + _dot(r0, wc - wa))  # (B,)
        c2 = 2.0 * wc  # d(Fz, Tphi, Ttheta)/d w at w_cmd
        g0, g1, g2 = self._thrust_rows
        r1, r2, r3 = g0[:, None] * c2, g1[:, None] * c2, g2[:, None] * c2
        m00, m01, m02, m03 = _dot(r0, r0), _dot(r0, r1), _dot(r0, r2), _dot(r0, r3)
        m11, m12, m13 = _dot(r1, r1), _dot(r1, r2), _dot(r1, r3)
        m22, m23, m33 = _dot(r2, r2), _dot(r2, r3), _dot(r3, r3)
        lam = REGULARISATION * (m00 + m11 + m22 + m33)
        ok, (y0, y1, y2, y3) = _cholesky4_first_column_batch(m00 + lam, m01, m02, m03, m11 + lam, m12, m13,
                                                             m22 + lam, m23, m33 + lam)
        e = np.where(ok, error, 0.0)
        delta = r0 * (e * y0) + r1 * (e * y1) + r2 * (e * y2) + r3 * (e * y3)  # (n, B)
        room = np.where(delta > 0.0, np.sqrt(self._top)[:, None] - wc, np.where(delta < 0.0, -wc, np.inf))
        scale = np.minimum(1.0, np.min(np.where(delta != 0.0, room / np.where(delta != 0.0, delta, 1.0), np.inf),
                                       axis=0))
        return wc + np.maximum(scale, 0.0)[None, :] * delta

    def _reaction_feedforward_one(self, wa: list, wc: list, des: list) -> list:
        """:meth:`_reaction_feedforward` for one vehicle, in Python floats (the same least-norm solve:
        A A^T accumulated in one pass over the rotors, a 4 x 4 Cholesky)."""
        g0, g1, g2 = self._thrust_rows_l
        m00 = m01 = m02 = m03 = m11 = m12 = m13 = m22 = m23 = m33 = 0.0
        error = 0.0
        cols = []
        for j, u, dn, d, o, c, a, f0, f1, f2 in zip(self._rj_l, self._r_up_l, self._r_down_l, self._rd_l, des, wc, wa,
                                                    g0, g1, g2, strict=True):
            r0 = j * (u if c >= a else dn)
            error += d * (o - a * a) - r0 * (c - a)
            c2 = 2.0 * c
            r1, r2, r3 = f0 * c2, f1 * c2, f2 * c2
            cols.append((r0, r1, r2, r3))
            m00 += r0 * r0
            m01 += r0 * r1
            m02 += r0 * r2
            m03 += r0 * r3
            m11 += r1 * r1
            m12 += r1 * r2
            m13 += r1 * r3
            m22 += r2 * r2
            m23 += r2 * r3
            m33 += r3 * r3
        lam = REGULARISATION * (m00 + m11 + m22 + m33)
        ok, *y = inner.cholesky4_first_column_python(m00 + lam, m01, m02, m03, m11 + lam, m12, m13, m22 + lam,
                                                     m23, m33 + lam)
        if not ok:  # not positive definite: no feedforward
            return wc
        y0, y1, y2, y3 = (error * v for v in y)
        scale = 1.0
        delta = []
        for (r0, r1, r2, r3), c, top in zip(cols, wc, self._w_top_l, strict=True):
            dlt = r0 * y0 + r1 * y1 + r2 * y2 + r3 * y3
            delta.append(dlt)
            if dlt > 0.0:
                scale = min(scale, (top - c) / dlt)
            elif dlt < 0.0:
                scale = min(scale, -c / dlt)
        scale = max(scale, 0.0)
        return [c + scale * dlt for c, dlt in zip(wc, delta, strict=True)]

    # -- the math, once for both paths ------------------------------------------------------------
    def _core(self, xp, s: tuple, ref: ReferenceSample, cy, sy, hx, hy, hz) -> list:
        """[Fx Fy Fz Tphi Ttheta Tpsi] for the state s = (position, quaternion w x y z, velocity,
        omega^B) component by component, the reference, cos and sin of its yaw, and the rotors'
        angular momentum h (floats for one vehicle, (B,) arrays for a batch)."""
        c = self._c
        m, g = c.mass, c.gravity
        px, py, pz, qw, qx, qy, qz, vx, vy, vz, wx, wy, wz = s
        rpx, rpy, rpz, rvx, rvy, rvz = ref.px, ref.py, ref.pz, ref.vx, ref.vy, ref.vz
        rax, ray, raz, yaw_rate = ref.ax, ref.ay, ref.az, ref.yaw_rate
        sqrt, mn, mx, law = xp.sqrt, xp.minimum, xp.maximum, xp.law
        R = self._rotation((qw, qx, qy, qz))  # attitude, body -> E-frame
        R00, R01, R02, R10, R11, R12, R20, R21, R22 = R
        # 1. position -> velocity setpoint (square-root law, horizontal and vertical)
        ex, ey, ez = rpx - px, rpy - py, rpz - pz
        d = sqrt(ex * ex + ey * ey)
        spd = law(d, c.position_xy) / mx(d, EPS)
        # 2. velocity -> acceleration setpoint -> desired force
        kvxy = c.velocity_gain_xy
        asx = rax + kvxy * (rvx + spd * ex - vx)
        asy = ray + kvxy * (rvy + spd * ey - vy)
        asz = mn(mx(raz + c.velocity_gain_z * (rvz + law(ez, c.position_z) - vz), -c.acc_down_max), c.acc_up_max)
        scale = mn(c.acc_xy_max / mx(sqrt(asx * asx + asy * asy), EPS), 1.0)
        fz = m * (asz + g)
        fx, fy = m * asx * scale, m * asy * scale
        scale = mn(c.tan_tilt_max * fz / mx(sqrt(fx * fx + fy * fy), EPS), 1.0)
        fx, fy = fx * scale, fy * scale
        # 3. desired attitude: b3 along f, b1 towards the reference heading
        fn = sqrt(fx * fx + fy * fy + fz * fz)
        b3x, b3y, b3z = fx / fn, fy / fn, fz / fn
        c2x, c2y, c2z = -b3z * sy, b3z * cy, b3x * sy - b3y * cy  # b3 x (cos yaw, sin yaw, 0)
        n2 = sqrt(c2x * c2x + c2y * c2y + c2z * c2z)
        b2x, b2y, b2z = c2x / n2, c2y / n2, c2z / n2
        b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x
        w0, w1, w2 = self._rate_setpoint(xp, R, (b1x, b1y, b1z, b2x, b2y, b2z, b3x, b3y, b3z), yaw_rate)
        tx, ty, tz = self._torque(xp, (wx, wy, wz), (w0, w1, w2), hx, hy, hz)
        thrust = fx * R02 + fy * R12 + fz * R22
        if self.full_actuation:
            return [fx * R00 + fy * R10 + fz * R20, fx * R01 + fy * R11 + fz * R21, thrust, tx, ty, tz]
        return [0.0, 0.0, thrust, tx, ty, tz]

    @staticmethod
    def _rotation(q: tuple) -> tuple:
        """R (body -> E-frame, row-major 9-tuple) from the quaternion (w, x, y, z)."""
        qw, qx, qy, qz = q
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        xy, xz, yz, wxq, wyq, wzq = qx * qy, qx * qz, qy * qz, qw * qx, qw * qy, qw * qz
        return (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wzq), 2.0 * (xz + wyq),
                2.0 * (xy + wzq), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wxq),
                2.0 * (xz - wyq), 2.0 * (yz + wxq), 1.0 - 2.0 * (xx + yy))  # fmt: skip

    def _rate_setpoint(self, xp, R: tuple, Rd: tuple, yaw_rate) -> tuple:
        """Step 4: the body-rate setpoint from the attitude R and the desired attitude R_d (its
        columns b1, b2, b3 as one 9-tuple), plus the yaw-rate reference."""
        c = self._c
        sqrt, where, mx, law = xp.sqrt, xp.where, xp.maximum, xp.law
        law_roll, law_pitch, law_yaw = c.attitude
        R00, R01, R02, R10, R11, R12, R20, R21, R22 = R
        b1x, b1y, b1z, b2x, b2y, b2z, b3x, b3y, b3z = Rd
        # 4. attitude error: rotation vector of M = R_d^T R (body frame)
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
        sn = sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        ratio = xp.atan2(sn, 0.5 * (M00 + M11 + M22 - 1.0)) / mx(sn, EPS)
        ratio = where(sn > 1e-9, ratio, 1.0)
        e0, e1, e2 = e0 * ratio, e1 * ratio, e2 * ratio
        w0 = yaw_rate * R20 - law(e0, law_roll)
        w1 = yaw_rate * R21 - law(e1, law_pitch)
        w2 = yaw_rate * R22 - law(e2, law_yaw)
        return w0, w1, w2

    def _torque(self, xp, w: tuple, w_sp: tuple, hx, hy, hz) -> tuple:
        """Step 5: the torque for the body rates w and the setpoint w_sp (h the rotors' momentum)."""
        c = self._c
        kw0, kw1, kw2 = c.rate_gain
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = c.inertia
        wx, wy, wz = w
        w0, w1, w2 = w_sp
        # 5. rate error -> angular acceleration -> torque (Euler and gyroscopic terms cancelled)
        al0, al1, al2 = kw0 * (w0 - wx), kw1 * (w1 - wy), kw2 * (w2 - wz)
        if self._diagonal_inertia:  # principal axes (every shipped airframe): 12 products fewer
            Lx, Ly, Lz = i00 * wx + hx, i11 * wy + hy, i22 * wz + hz
            tx = i00 * al0 + (wy * Lz - wz * Ly)
            ty = i11 * al1 + (wz * Lx - wx * Lz)
            tz = i22 * al2 + (wx * Ly - wy * Lx)
        else:
            Lx = i00 * wx + i01 * wy + i02 * wz + hx
            Ly = i10 * wx + i11 * wy + i12 * wz + hy
            Lz = i20 * wx + i21 * wy + i22 * wz + hz
            tx = i00 * al0 + i01 * al1 + i02 * al2 + (wy * Lz - wz * Ly)
            ty = i10 * al0 + i11 * al1 + i12 * al2 + (wz * Lx - wx * Lz)
            tz = i20 * al0 + i21 * al1 + i22 * al2 + (wx * Ly - wy * Lx)
        return tx, ty, tz
