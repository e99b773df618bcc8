"""The paper's Newton-Euler model as its own code path (eqs. 1-11), with the forces of real flight.

State per vehicle: xi (E-frame position), eta = [phi theta psi], v^B, omega^B and the rotor states
(w_i for the motor model on w, Omega_i = w_i^2 under the paper's lag on w^2, none without lag).

* kinematics (1): xi_dot = R(eta) v^B with R of eqs. (2)-(5); eta_dot = Omega_B(eta) omega^B (6);
* dynamics (7)-(8): m v_dot^B + omega^B x (m v^B) = F,  I omega_dot^B + omega^B x (I omega^B) = T;
* generalised force (9): gravity g_B = R^T [0, 0, -m g], the disturbance d (force in the E-frame,
  torque in the B-frame), u_B = Gamma_B Omega (11), and the state-dependent terms:
  - the gyroscopic torque (10) -omega^B x h, h = sum_i J_i s_i w_i a_i, s_i = -P_i;
  - the reaction of the motor torque that changes a rotor's speed, sum_i P_i J_i w_dot_i a_i;
  - rotor aerodynamics in each rotor's own frame (z along a_i): the hub's air-relative velocity
    v_i = v^B - R^T w + omega^B x r_i, rotor drag -w_i diag(k_d, k_d, k_z) v_i, translational lift
    k_h (v_x^2 + v_y^2) along z, flapping moment -k_flap w_i (v_i x e_z);
  - ground effect, thrust b w^2 scaled by 1 / (1 - (R_p / 4 z)^2) at hub height z (z >= R_p / 2);
  - body drag -(c_lin + |v_a| c_D) v_a, -c_ang omega^B;
* motors: w_dot = (w_c - w) / tau (tau_up spinning up, tau_down down; idle w_min, w_max, slew limit),
  or Omega_dot = (Omega_c - Omega) / tau for the paper's lag on w^2.

This is written independently of the MuJoCo engines' force model (:mod:`mjrotor.physics.forcemodel`:
another formulation, another attitude representation, another integrator implementation), which
is what makes the cross-check worth something. Classical RK4 at the engine's step, with every
state-dependent term evaluated at every stage; the inputs held over a step are the command and
the disturbance; the wind is evaluated at the stage times. Works on a leading batch dimension
(B vehicles of one airframe).

The equations themselves are written once, in :mod:`mjrotor.physics.newton_euler` (scalar
functions that numba compiles); this module holds the model's parameter row (:func:`parameter_row`,
:func:`parameter_rows` for variants of an airframe), packs states and flies the engine interface.
The learning environments' fast engine (:mod:`mjrotor.envs`) runs the same text.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import cas_columns, cas_matrix
from ..model.mjcf import MOTOR_OFF
from ..types.commands import HeldCommands, Policy
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.constants import GRAVITY
from ..util.errors import InputError, SimulationError
from ..util.rotations import euler_to_matrix, euler_to_quat, quat_to_euler
from . import newton_euler as ne
from .checks import steps_for, steps_per_tick
from .disturbance import Disturbance
from .forcemodel import ALL_EFFECTS, Effects, rotor_radii
from .wind import Wind, as_wind

SINGULARITY_MARGIN_DEG = 0.05  # refuse |theta| closer than this to 90 deg
INTEGRATORS = ("rk4", "euler")


def _rotor_frame(axis: np.ndarray) -> np.ndarray:
    """A right-handed frame [e_x e_y e_z] (columns, body frame) with e_z along the rotor axis."""
    a = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    ex = ref - (ref @ a) * a
    ex /= np.linalg.norm(ex)
    ey = np.cross(a, ex)
    return np.column_stack([ex, ey, a])


def rotor_state_of(airframe: Airframe) -> str:
    """What the model integrates per rotor: "omega" (the motor on w), "omega2" (the paper's lag on
    w^2) or "none" (no lag: the command acts at once)."""
    props = [r.propulsion for r in airframe.rotors]
    if airframe.motor_model == "omega2":
        return "omega2" if np.any(airframe.time_constants > 0) else "none"
    return "omega" if any(p.tau_up > 0 or p.tau_down > 0 for p in props) else "none"


_STATES = {"none": ne.STATE_NONE, "omega": ne.STATE_OMEGA, "omega2": ne.STATE_OMEGA2}


def parameter_row(
    airframe: Airframe,
    effects: Effects = ALL_EFFECTS,
    ground: float | None = None,
    shear: tuple[float, float] = (0.0, 10.0),
) -> np.ndarray:
    """The parameter row (:mod:`mjrotor.physics.newton_euler`) of ``airframe`` with the terms
    ``effects`` asks for (each also needs its coefficients non-zero); ``ground`` the height of the
    ground plane (ground effect), None for free air; ``shear`` (exponent, reference height m)."""
    n = airframe.n_rotors
    props = [r.propulsion for r in airframe.rotors]
    state = rotor_state_of(airframe)
    J = airframe.rotor_inertias
    k = {name: np.array([getattr(p, name) for p in props], dtype=float) for name in ("k_d", "k_z", "k_h", "k_flap")}
    flags = 0
    if effects.gyroscopic and np.any(J):
        flags |= ne.F_GYRO
    if effects.rotor_reaction and np.any(J) and state == "omega":
        flags |= ne.F_REACTION
    if effects.rotor_aero and any(np.any(v) for v in k.values()):
        flags |= ne.F_AERO
    if effects.ground_effect and ground is not None and airframe.model != "paper":  # the paper's: no ground effect
        flags |= ne.F_GROUND
    drag = airframe.drag
    if effects.body_drag and drag.active:
        flags |= ne.F_DRAG
    row = np.zeros(ne.HEADER + n * ne.ROTOR)
    row[ne.P_MASS], row[ne.P_GRAVITY] = float(airframe.mass), GRAVITY
    row[ne.P_INERTIA : ne.P_INERTIA + 9] = np.asarray(airframe.inertia, dtype=float).ravel()
    row[ne.P_INVERSE_INERTIA : ne.P_INVERSE_INERTIA + 9] = np.linalg.inv(airframe.inertia).ravel()
    row[ne.P_N_ROTORS], row[ne.P_ROTOR_STATE], row[ne.P_FLAGS] = n, _STATES[state], flags
    row[ne.P_GROUND] = 0.0 if ground is None else float(ground)
    row[ne.P_DRAG_LINEAR : ne.P_DRAG_LINEAR + 3] = drag.linear
    row[ne.P_DRAG_ANGULAR : ne.P_DRAG_ANGULAR + 3] = drag.angular
    row[ne.P_DRAG_QUADRATIC : ne.P_DRAG_QUADRATIC + 3] = drag.quadratic
    row[ne.P_SHEAR_EXPONENT], row[ne.P_SHEAR_HEIGHT] = shear
    row[ne.P_MIN_COS_THETA] = math.sin(math.radians(SINGULARITY_MARGIN_DEG))
    rotors = row[ne.HEADER :].reshape(n, ne.ROTOR)
    rotors[:, ne.K_GAMMA : ne.K_GAMMA + 6] = cas_matrix(airframe).T
    rotors[:, ne.K_POSITION : ne.K_POSITION + 3] = airframe.positions
    for i, rotor in enumerate(airframe.rotors):
        rotors[i, ne.K_FRAME : ne.K_FRAME + 9] = _rotor_frame(rotor.axis).T.ravel()  # e_x, e_y, e_z
    rotors[:, ne.K_AXIS : ne.K_AXIS + 3] = airframe.axes
    rotors[:, ne.K_SPIN], rotors[:, ne.K_J], rotors[:, ne.K_D] = airframe.spins, J, airframe.d
    rotors[:, ne.K_KD], rotors[:, ne.K_KZ], rotors[:, ne.K_KH] = k["k_d"], k["k_z"], k["k_h"]
    rotors[:, ne.K_KFLAP], rotors[:, ne.K_RADIUS], rotors[:, ne.K_B] = k["k_flap"], rotor_radii(airframe), airframe.b
    rotors[:, ne.K_OMEGA_MIN] = [p.omega_min for p in props]
    rotors[:, ne.K_OMEGA_MAX] = airframe.omega_max
    rotors[:, ne.K_TAU_UP] = [p.tau_up for p in props]
    rotors[:, ne.K_TAU_DOWN] = [p.tau_down for p in props]
    rotors[:, ne.K_SLEW] = [p.slew_rate for p in props]
    rotors[:, ne.K_TAU] = airframe.time_constants
    return row


def parameter_rows(
    airframe: Airframe,
    mass: np.ndarray,
    inertia: np.ndarray,
    b: np.ndarray,
    d: np.ndarray,
    time_scale: np.ndarray,
    effects: Effects = ALL_EFFECTS,
    ground: float | None = None,
    nominal: np.ndarray | None = None,
) -> np.ndarray:
    """Parameter rows (B, P) of B variants of ``airframe``: mass (B,), inertia (B, 3, 3), b and d
    (B, N), and the motors' time constants scaled by time_scale (B, N). Gamma_B's columns follow
    b and d (eq. 16, :func:`mjrotor.model.cas.cas_columns`). ``nominal``: the airframe's own row
    (:func:`parameter_row` with ``effects`` and ``ground``), when the caller has it already."""
    if nominal is None:
        nominal = parameter_row(airframe, effects, ground)
    B, n = np.shape(b)
    rows = np.tile(nominal, (B, 1))
    rows[:, ne.P_MASS] = mass
    rows[:, ne.P_INERTIA : ne.P_INERTIA + 9] = np.reshape(inertia, (B, 9))
    rows[:, ne.P_INVERSE_INERTIA : ne.P_INVERSE_INERTIA + 9] = np.linalg.inv(inertia).reshape(B, 9)
    rotors = rows[:, ne.HEADER :].reshape(B, n, ne.ROTOR)
    gamma = cas_columns(airframe.positions, airframe.axes, airframe.spins, b, d)  # (B, 6, N)
    rotors[:, :, ne.K_GAMMA : ne.K_GAMMA + 6] = np.swapaxes(gamma, 1, 2)
    rotors[:, :, ne.K_B], rotors[:, :, ne.K_D] = b, d
    for key in (ne.K_TAU_UP, ne.K_TAU_DOWN, ne.K_TAU):
        rotors[:, :, key] = rotors[:, :, key] * time_scale
    return rows


class AnalyticModel:
    """Integration of eqs. (1)-(11) and the real-flight terms for one airframe, over B vehicles.

    ``integrator="rk4"`` (classical, 4th order: the cross-check) or ``"euler"`` (explicit, first
    order). ``ground`` is the height of the ground plane (ground effect), None for free air. The
    equations are :mod:`mjrotor.physics.newton_euler` (compiled by numba); this class
    packs states, holds the parameter row and flies the engine interface."""

    def __init__(
        self,
        airframe: Airframe,
        timestep: float | None = None,
        *,
        integrator: str = "rk4",
        effects: Effects = ALL_EFFECTS,
        ground: float | None = None,
    ) -> None:
        if integrator not in INTEGRATORS:
            raise InputError(f"unknown analytic integrator {integrator!r}; expected one of {', '.join(INTEGRATORS)}")
        self.integrator = integrator
        self.airframe = airframe
        self.dt = float(timestep if timestep is not None else airframe.simulation.timestep)
        self.effects = effects
        self.ground = ground
        self.gamma = cas_matrix(airframe)
        self.mass = float(airframe.mass)
        self.n = airframe.n_rotors
        self.omega_max = airframe.omega_max.copy()
        self.omega2_max = self.omega_max**2
        self.rotor_state = rotor_state_of(airframe)
        self.parameters = parameter_row(airframe, effects, ground)

    # --- state layout: [xi(3) eta(3) v_B(3) omega_B(3) rotor(N)] -------------------------------
    @property
    def state_size(self) -> int:
        return 12 + self.n

    def pack(self, state: VehicleState) -> np.ndarray:
        """Packed states (B, 12 + N) of a (batched) VehicleState."""
        q = np.atleast_2d(state.quaternion)
        B = q.shape[0]
        y = np.empty((B, 12 + self.n))
        y[:, 0:3] = np.atleast_2d(state.position)
        y[:, 3:6] = quat_to_euler(q)
        R = euler_to_matrix(y[:, 3:6])
        y[:, 6:9] = np.einsum("bji,bj->bi", R, np.atleast_2d(state.velocity))
        y[:, 9:12] = np.atleast_2d(state.omega_body)
        omega = np.clip(np.atleast_2d(state.rotor_omega), 0.0, self.omega_max)
        y[:, 12:] = omega**2 if self.rotor_state == "omega2" else omega
        return y

    def rotor_omega(self, y: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """w_i of packed states (..., 12 + N) (the command's, without motor lag)."""
        if self.rotor_state == "omega":
            return np.maximum(y[..., 12:], 0.0)
        if self.rotor_state == "omega2":
            return np.sqrt(np.maximum(y[..., 12:], 0.0))
        return np.sqrt(np.clip(cmd, 0.0, self.omega2_max))

    def state_of(self, y: np.ndarray, time: float = 0.0, cmd: np.ndarray | None = None) -> VehicleState:
        """The batched VehicleState a controller sees, from packed states (B, 12 + N)."""
        R = euler_to_matrix(y[:, 3:6])
        omega = self.rotor_omega(y, np.zeros((y.shape[0], self.n)) if cmd is None else cmd)
        return VehicleState(
            y[:, 0:3].copy(),
            euler_to_quat(y[:, 3:6]),
            np.einsum("bij,bj->bi", R, y[:, 6:9]),
            y[:, 9:12].copy(),
            omega**2,
            time,
        )

    def clamp(self, omega2: np.ndarray) -> np.ndarray:
        """Commands within [0, w_max^2]; below 0 (``MOTOR_OFF``) a motor on w is switched off."""
        clipped = np.minimum(np.maximum(omega2, 0.0), self.omega2_max)
        if self.rotor_state == "omega":
            return np.where(omega2 < 0.0, MOTOR_OFF, clipped)
        return clipped

    # --- integration ---------------------------------------------------------------------------
    def simulate(
        self,
        initial: VehicleState,
        omega2_cmd: np.ndarray,
        disturbance: np.ndarray | None = None,
        wind: np.ndarray | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> np.ndarray:
        """Integrate per-step commands (n_steps, N) or (B, n_steps, N) from ``initial``; returns the
        packed states (B, n_steps + 1, 12 + N). ``disturbance`` (B or 1, n_steps, 6) held over each
        step; ``wind`` (B or 1, n_steps, 3, 3): the E-frame wind at each step's start, middle, end."""
        cmd = np.asarray(omega2_cmd, dtype=float)
        if cmd.ndim == 2:
            cmd = cmd[None]
        y0 = self.pack(initial)
        if y0.shape[0] == 1 and cmd.shape[0] > 1:
            y0 = np.repeat(y0, cmd.shape[0], axis=0)
        return self.simulate_packed(y0, cmd, disturbance, wind, float(initial.time), progress)

    def simulate_packed(
        self,
        y0: np.ndarray,
        omega2_cmd: np.ndarray,
        disturbance: np.ndarray | None,
        wind: np.ndarray | None,
        t0: float,
        progress: Callable[[int, int], None] | None = None,
    ) -> np.ndarray:
        """:meth:`simulate` from packed states y0 (B, 12 + N) and commands (B, n_steps, N)."""
        cmd = self.clamp(np.asarray(omega2_cmd, dtype=float))
        B, n_steps, N = cmd.shape
        S = self.state_size
        dist = np.zeros((B, n_steps, 6)) if disturbance is None else np.broadcast_to(
            np.asarray(disturbance, float), (B, n_steps, 6))
        winds = np.zeros((B, n_steps, 9)) if wind is None else np.broadcast_to(
            np.asarray(wind, float), (B, n_steps, 3, 3)).reshape(B, n_steps, 9)
        rk4 = self.integrator == "rk4"
        y0 = np.asarray(y0, dtype=float).reshape(B, S)
        out = np.empty((B, n_steps + 1, S))
        c = np.ascontiguousarray
        if B == 1:
            st, at = ne.simulate_euler_angles(c(y0[0]), c(cmd[0]), c(dist[0]), c(winds[0]), self.parameters,
                                              self.dt, rk4, out[0], np.empty((5, S)))
            status = np.array([[st, at]])
        else:
            status = np.zeros((B, 2), dtype=np.int64)
            ne.simulate_euler_angles_batch(c(y0), c(cmd), c(dist), c(winds), self.parameters, self.dt, rk4, out,
                                           status)
        singular = status[:, 0] != ne.OK
        if singular.any():
            b = int(np.argmax(singular))
            step = int(status[b, 1])
            t = t0 + step * self.dt
            theta = float(np.degrees(abs(out[b, step, 4])))
            raise SimulationError(
                f"analytic model: Euler-angle singularity, |theta| = {theta:.4f} deg is within "
                f"{SINGULARITY_MARGIN_DEG} deg of 90 deg, where Omega_B of eq. (6) is undefined (at t = {t:.6g} s)",
                time=t,
            )
        bad = ~np.isfinite(out).all(axis=2)
        if bad.any():
            step = int(np.argmax(bad.any(axis=0)))
            t = t0 + step * self.dt
            raise SimulationError(f"analytic model: non-finite state at t = {t:.6g} s", time=t)
        if progress is not None:
            progress(n_steps, n_steps)
        return out

    # --- the engine interface ------------------------------------------------------------------
    def run(
        self,
        commands: HeldCommands | Policy | np.ndarray,
        duration: float,
        initial: VehicleState | None = None,
        disturbance: Disturbance | None = None,
        record_every: int | None = 1,
        meta: dict | None = None,
        progress: Callable[[int, int], None] | None = None,
        *,
        wind: Wind | Sequence[float] | None = None,
        n_vehicles: int | None = None,
    ) -> Trajectory:
        """Fly ``duration`` seconds, as :meth:`mjrotor.physics.engine.MujocoEngine.run` does (the
        same commands, policies, wind and disturbance; the same Trajectory). The trajectory has a
        vehicle axis when ``initial`` is a batch's state or ``n_vehicles`` is given."""
        n_steps = steps_for(duration, self.dt)
        every = n_steps if record_every is None else record_every
        if not (isinstance(every, int) and every >= 1):
            raise InputError(f"record_every must be a whole number >= 1, got {record_every!r}")
        state = initial or VehicleState.at_rest(self.n)
        batched = state.n_vehicles is not None or n_vehicles is not None
        if state.n_vehicles is None:
            state = state.batched(n_vehicles or 1)
        B = int(state.n_vehicles or 1)
        y = self.pack(state)
        t0 = float(state.time)
        w = as_wind(wind)
        dist = None
        if disturbance is not None and not disturbance.is_zero:
            dist = disturbance.sample(t0 + np.arange(n_steps) * self.dt)
        policy, tick, held, per_step = None, 1000, None, None
        if isinstance(commands, HeldCommands):
            held = commands
        elif isinstance(commands, np.ndarray):
            per_step = np.broadcast_to(np.asarray(commands, dtype=float).reshape(-1, *commands.shape[-2:]),
                                       (B, commands.shape[-2], self.n))
        else:
            policy = commands
            tick = steps_per_tick(policy.period, self.dt)
        rows, steps, cmds, winds = [y[:, None].copy()], [0], [], []
        step = 0
        while step < n_steps:
            k = min(tick, n_steps - step)
            if policy is not None:
                s = self.state_of(y, t0 + step * self.dt)
                raw = np.asarray(policy(s.time, s if batched else s[0]), dtype=float)
                cmd = np.broadcast_to(raw.reshape(B, self.n)[:, None, :], (B, k, self.n))
            elif held is not None:
                cmd = np.broadcast_to(held.per_step(step + k, self.dt)[step:][None], (B, k, self.n))
            else:
                assert per_step is not None
                cmd = per_step[:, step : step + k]
            cmd = self.clamp(cmd)
            stages = None if w is None else w.stage_samples(t0 + step * self.dt, self.dt, k)[None]
            ys = self.simulate_packed(y, cmd, None if dist is None else dist[None, step : step + k], stages,
                                      t0 + step * self.dt)
            starting = np.flatnonzero((step + np.arange(k)) % every == 0)
            cmds.append(cmd[:, starting])
            if stages is not None:
                winds.append(np.broadcast_to(stages[:, starting, 0], (B, len(starting), 3)))
            ends = step + 1 + np.arange(k)
            kept = np.flatnonzero((ends % every == 0) | (ends == n_steps))
            rows.append(ys[:, 1 + kept])
            steps.extend(int(x) for x in ends[kept])
            y = ys[:, -1]
            last_cmd, last_wind = cmd[:, -1:], None if stages is None else stages[:, -1:, 2]
            step += k
            if progress is not None:
                progress(step, n_steps)
        states = np.concatenate(rows, axis=1)
        cmd_rows = np.concatenate([*cmds, last_cmd], axis=1)[:, : states.shape[1]]
        wind_rows = None
        if winds:
            assert last_wind is not None
            wind_rows = np.broadcast_to(np.concatenate([*winds, np.broadcast_to(last_wind, (B, 1, 3))], axis=1)
                                        [:, : states.shape[1]], (B, states.shape[1], 3))
        at = np.minimum(np.asarray(steps), n_steps - 1)
        dist_rows = None if dist is None else np.broadcast_to(dist[at][None], (B, len(at), 6))
        info = {"airframe": self.airframe.name, "integrator": f"analytic-{self.integrator}", "timestep": self.dt,
                "n_steps": n_steps, "record_every": every, "n_vehicles": B}
        info.update(meta or {})
        traj = self.trajectory(states, cmd_rows, dist_rows, t0 + np.asarray(steps) * self.dt, info, wind_rows)
        return traj if batched else traj.vehicle(0)

    def trajectory(
        self,
        states: np.ndarray,
        omega2_cmd: np.ndarray,
        disturbance: np.ndarray | None,
        time: np.ndarray,
        meta: dict | None = None,
        wind: np.ndarray | None = None,
    ) -> Trajectory:
        """The Trajectory (B, T, ...) of packed states (B, T, 12 + N) and the commands (B, T, N),
        disturbance (B, T, 6) and wind (B, T, 3) of the steps that start at each sample."""
        R = euler_to_matrix(states[..., 3:6])
        velocity = np.einsum("...ij,...j->...i", R, states[..., 6:9])
        omega = self.rotor_omega(states, omega2_cmd)
        B = states.shape[0]
        return Trajectory.from_arrays(
            np.broadcast_to(self.gamma, (B, *self.gamma.shape)),
            np.asarray(time, dtype=float),
            states[..., 0:3],
            euler_to_quat(states[..., 3:6]),
            velocity,
            states[..., 9:12],
            omega**2,
            omega2_cmd,
            np.zeros((*states.shape[:2], 6)) if disturbance is None else disturbance,
            meta,
            wind=wind,
        )
