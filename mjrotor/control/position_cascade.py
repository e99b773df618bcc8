"""Cascaded multirotor controller for any airframe: position -> velocity -> attitude -> rate.

The math is one compiled text (:mod:`mjrotor.control.outer` for steps 1-4, :mod:`mjrotor.control.inner`
for steps 5-8) that serves one vehicle, a batch (vehicles on numba's threads, one call) and the
closed loop flown inside the engine's stepping (:mod:`mjrotor.control.loop`). Each control period:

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
:meth:`mjrotor.physics.engine.MujocoEngine.run`: ``period`` and ``__call__(t, state) -> Omega``;
the engine flies it compiled, the reference sampled once per chunk of steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import cas_columns, cas_matrix
from ..types.state import VehicleState
from ..util.constants import GRAVITY
from ..util.errors import InputError
from . import inner, outer
from .allocator import FX, FY, Allocator
from .gains import Gains, derive_gains
from .loop import CompiledLoop, Pilot, cascade_pilot
from .reference import Hold, Reference, ReferenceSample

CONTROL_PERIOD = 0.002  # s: 500 Hz


@dataclass(frozen=True, slots=True)
class SqrtLaw:
    """The constants of a signed square-root law (:func:`mjrotor.control.outer.sqrt_law`): linear with
    slope ``gain`` near 0, then sqrt(2 a (|x| - linear / 2)), which decelerates within the
    acceleration a; capped at ``cap``."""

    gain: float  # k, 1/s
    linear: float  # |x| up to which the law is linear: a / k^2
    twice_accel: float  # 2 a
    half_linear: float  # linear / 2 (where the square-root branch meets the line)
    cap: float  # the largest |v|

    @classmethod
    def of(cls, gain: float, accel: float, cap: float) -> SqrtLaw:
        """v(x) = k x for |x| <= a/k^2, else sign(x) sqrt(2 a (|x| - a/(2 k^2))); |v| <= cap."""
        linear = accel / (gain * gain) if gain > 0 else math.inf
        return cls(gain, linear, 2.0 * accel, 0.5 * linear, cap)


@dataclass(frozen=True, slots=True)
class CascadeConstants:
    """What each call of the cascade reads (packed by :func:`mjrotor.control.inner.constants`), from
    the gains and the airframe (SI). Per-axis triples are (roll, pitch, yaw) = body (x, y, z)."""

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
        self.last_u: Any = None  # last demanded [Fx Fy Fz Tphi Ttheta Tpsi]
        self.last_omega2_des: Any = None  # last Omega_des (before the lag compensation), active rotors
        self.ctl = np.zeros(inner.HEADER)  # the packed constants of the compiled cascade (inner.constants)
        self.set_gains(gains or derive_gains(airframe, self.period, **gain_options))

    def set_gains(self, gains: Gains) -> None:
        """Use ``gains`` from the next call on (the cascade's constants and the overdrive)."""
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
        self._act = act
        self._k = self.gains.overdrive[act]
        self._k_down = self.gains.overdrive_down[act]
        self._top = self.allocator.box_max
        self._omega = self.gains.lag_on_omega
        # failed rotors (switched off): the wrench they still give per w_i^2 while they spin down; on w,
        # a free-wheeling rotor's drag torque is not passed to the body (b a_i and b r_i x a_i only)
        af = self.airframe
        self._dead = list(self.allocator.failed)
        drag = np.zeros(af.n_rotors) if self._omega else af.d
        self._dead_cols = cas_columns(af.positions, af.axes, af.spins, af.b, drag)[:, self._dead]  # (6, n_failed)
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
        self.ctl = inner.constants(self)
        self._work = np.zeros(inner.work_size(self.n_rotors))

    # -- the policy -----------------------------------------------------------------------------
    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        return self.command(state, self.reference.evaluate(t))

    def pilot(self, engine: Any, vehicles: list[int] | None = None, one: bool | None = None) -> Pilot | None:
        """This controller's part of a closed loop flown inside ``engine``'s compiled stepping
        (:mod:`mjrotor.control.loop`), flying ``vehicles`` (default: all); None where it cannot be
        (a subclass that changes the call or the command)."""
        cls = type(self)
        if cls.__call__ is not CascadeController.__call__ or cls.command is not CascadeController.command:
            return None
        return cascade_pilot(self, engine, vehicles, one)

    def compiled_loop(self, engine: Any) -> CompiledLoop | None:
        """This controller flown inside ``engine``'s compiled stepping (None: through Python calls)."""
        p = self.pilot(engine)
        return None if p is None else p.loop(engine, [p])

    def command(self, state: VehicleState, ref: ReferenceSample) -> np.ndarray:
        """Omega (N,) or (B, N) for ``state`` (one vehicle or a batch) and a reference sample
        (its fields floats, or (B,) arrays for a batch)."""
        if np.ndim(state.position) == 1:
            return self._command_one(state, ref)
        return self._command_batch(state, ref)

    def _command_one(self, state: VehicleState, ref: ReferenceSample) -> np.ndarray:
        s = np.concatenate((state.position, state.quaternion, state.velocity, state.omega_body)).astype(float)
        out, u = np.empty(self.n_rotors), np.empty(6)
        outer.cascade_command(self.ctl, s, np.asarray(state.rotor_omega2, dtype=float), np.array(ref, dtype=float),
                              u, out, self._work)
        self.last_u, self.last_omega2_des = u, self._work[: len(self._act)].copy()
        return out

    def _command_batch(self, state: VehicleState, ref: ReferenceSample) -> np.ndarray:
        pos = np.asarray(state.position, float)
        oa = np.ascontiguousarray(state.rotor_omega2, dtype=float)
        if pos.ndim != 2 or oa.shape != (pos.shape[0], self.n_rotors):
            raise InputError(f"batched state: expected position (B, 3) and rotor_omega2 (B, {self.n_rotors})")
        B = pos.shape[0]
        s = np.concatenate((pos, state.quaternion, state.velocity, state.omega_body), axis=1).astype(float)
        r = np.ascontiguousarray(np.stack([np.broadcast_to(np.asarray(x, float), (B,)) for x in ref], axis=1))
        out, u = np.empty((B, self.n_rotors)), np.empty((B, 6))
        work = np.empty((B, inner.work_size(self.n_rotors)))
        outer.cascade_commands_batch(self.ctl, s, oa, r, u, out, work)
        self.last_u, self.last_omega2_des = u, work[:, : len(self._act)].copy()
        return out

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
        out, demand = np.zeros((B, self.n_rotors)), np.empty((B, 6))
        work = np.empty((B, inner.work_size(self.n_rotors)))
        run = inner.rate_commands_serial if B == 1 else inner.rate_commands_batch
        run(self.ctl, w, thrust, rates, oa, out, demand, work)  # steps 5-8, compiled (control.inner)
        self.last_u, self.last_omega2_des = demand, work[:, : len(self._act)].copy()
        return out

    def attitude_commands(self, state: VehicleState, thrust: np.ndarray, attitude: np.ndarray,
                          yaw_rate: np.ndarray | float = 0.0) -> np.ndarray:
        """Omega (B, N) for a collective thrust (B,) N and desired attitudes R_d (B, 3, 3) (body ->
        E-frame): the attitude loop (step 4) feeding :meth:`rate_commands`'s loops (steps 5-8)."""
        q = np.ascontiguousarray(state.quaternion, dtype=float)
        B = q.shape[0]
        rates = np.empty((B, 3))
        outer.attitude_rates_batch(self.ctl, q, np.ascontiguousarray(attitude, dtype=float),
                                   np.ascontiguousarray(np.broadcast_to(np.asarray(yaw_rate, float), (B,))), rates)
        return self.rate_commands(state, thrust, rates)
