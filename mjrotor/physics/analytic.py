"""The paper's Newton-Euler model as its own numpy code path (eqs. 1-11), batched.

State per vehicle: xi (E-frame position), eta = [phi theta psi], v^B, omega^B and the lagged
squared rotor speeds Omega. Derivatives:

* kinematics (1): xi_dot = R(eta) v^B with R of eqs. (2)-(5); eta_dot = Omega_B(eta) omega^B (6);
* dynamics (7)-(8): m v_dot^B + omega^B x (m v^B) = F,  I omega_dot^B + omega^B x (I omega^B) = T;
* generalised force (9): Lambda = g_B + o_B(nu) Omega + d + u_B, with g_B = R^T [0, 0, -m g],
  the gyroscopic torque (10) -sum_i J_i s_i w_i (omega^B x a_i), s_i = -P_i, and u_B = Gamma_B Omega (11);
* motor lag: Omega_dot = (Omega_cmd - Omega) / tau (none where tau = 0).

Integrated by classical RK4 at the same step as MuJoCo. Inputs held over a step, exactly as
the simulator applies them: the command, the disturbance d (force in the E-frame, torque in the
B-frame), and the state-dependent applied terms (gyroscopic torque, body drag), which the
simulator evaluates once per step at the step's start. Everything works on a leading batch
dimension (B vehicles, same airframe); one vehicle is B = 1.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import cas_matrix
from ..util.constants import GRAVITY
from ..util.errors import SimulationError
from ..util.rotations import euler_to_matrix, euler_to_quat, quat_to_euler
from .state import VehicleState
from .trajectory import Trajectory

SINGULARITY_MARGIN_DEG = 0.05  # refuse |theta| closer than this to 90 deg


INTEGRATORS = ("rk4", "euler")


class AnalyticModel:
    """Integration of eqs. (1)-(11) for one airframe, over B vehicles at once.

    ``integrator="rk4"`` (classical, 4th order: the cross-check) or ``"euler"`` (explicit,
    first order, one derivative per step: the fastest fleet path)."""

    def __init__(
        self,
        airframe: Airframe,
        timestep: float | None = None,
        *,
        gyroscopic: bool = True,
        drag: bool = True,
        integrator: str = "rk4",
    ) -> None:
        if integrator not in INTEGRATORS:
            raise ValueError(f"unknown analytic integrator {integrator!r}; expected one of {', '.join(INTEGRATORS)}")
        self.integrator = integrator
        self.airframe = airframe
        self.dt = float(timestep if timestep is not None else airframe.simulation.timestep)
        self.gamma = cas_matrix(airframe)
        self.mass = airframe.mass
        self.inertia = airframe.inertia.copy()
        self.inertia_inv = np.linalg.inv(self.inertia)
        self.n = airframe.n_rotors
        self.tau = airframe.time_constants.copy()
        self.lagged = self.tau > 0
        self.omega2_max = airframe.omega_max**2
        coef = airframe.rotor_inertias * -airframe.spins  # J_i s_i
        self.gyro_matrix = (airframe.axes * coef[:, None]).T  # h = G @ w (3,)
        self.gyroscopic = bool(gyroscopic and np.any(coef))
        self.drag = airframe.drag if (drag and airframe.drag.active) else None
        self.min_cos_theta = math.sin(math.radians(SINGULARITY_MARGIN_DEG))
        self._gamma_entries = [
            (r, i, float(self.gamma[r, i])) for r in range(6) for i in range(self.n) if self.gamma[r, i] != 0.0
        ]
        self._I = self.inertia.tolist()
        self._Iinv = self.inertia_inv.tolist()
        self._inv_tau = [1.0 / t if t > 0 else 0.0 for t in self.tau]

    # state layout: [xi(3) eta(3) v_B(3) w_B(3) Omega(N)]
    def pack(self, state: VehicleState) -> np.ndarray:
        q = np.atleast_2d(state.quaternion)
        B = q.shape[0]
        y = np.empty((B, 12 + self.n))
        y[:, 0:3] = np.atleast_2d(state.position)
        y[:, 3:6] = quat_to_euler(q)
        R = euler_to_matrix(y[:, 3:6])
        y[:, 6:9] = np.einsum("bji,bj->bi", R, np.atleast_2d(state.velocity))
        y[:, 9:12] = np.atleast_2d(state.omega_body)
        y[:, 12:] = np.clip(np.atleast_2d(state.rotor_omega2), 0.0, self.omega2_max)
        return y

    def _held_terms(self, y: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Gyroscopic torque (10) and body drag, evaluated at the step's start and held."""
        B = y.shape[0]
        if not (self.gyroscopic or self.drag is not None):
            return np.zeros((B, 3)), np.zeros((B, 3))
        force_world = np.zeros((B, 3))
        torque = np.zeros((B, 3))
        w_body = y[:, 9:12]
        if self.gyroscopic:
            rotor_w = np.sqrt(np.clip(y[:, 12:], 0.0, None))
            h = rotor_w @ self.gyro_matrix.T  # (B, 3) angular momentum of the rotors, body frame
            torque -= np.cross(w_body, h)
        if self.drag is not None:
            R = euler_to_matrix(y[:, 3:6])
            v_body = y[:, 6:9]
            force_world -= np.einsum("bij,bj->bi", R, self.drag.linear * v_body)
            torque -= self.drag.angular * w_body
        return force_world, torque

    def _components(self, y: list, cmd: list, fw: list, tb: list, xp) -> list:
        """dy/dt written out component by component (eqs. 1-11).

        Each entry of ``y`` is a float (one vehicle: ``xp`` is :mod:`math`, fastest) or a (B,)
        array (a batch: ``xp`` is numpy), so one text serves both paths.
        """
        _, _, _, phi, th, psi, u, v, w, p, q, r = y[:12]
        om = y[12:]
        cf, sf, ct, st, cp, sp = xp.cos(phi), xp.sin(phi), xp.cos(th), xp.sin(th), xp.cos(psi), xp.sin(psi)
        near = abs(ct) < self.min_cos_theta if xp is math else np.any(np.abs(ct) < self.min_cos_theta)
        if near:
            raise SimulationError(
                "analytic model: Euler-angle singularity, |theta| = "
                f"{np.degrees(np.max(np.abs(th))):.4f} deg is within {SINGULARITY_MARGIN_DEG} deg of 90 deg, "
                "where Omega_B of eq. (6) is undefined"
            )
        # R(eta), eqs. (2)-(5)
        r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
        r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
        r20, r21, r22 = -st, ct * sf, ct * cf
        # u_B = Gamma_B Omega (eq. 11)
        ub = [0.0] * 6
        for row, i, g in self._gamma_entries:
            ub[row] = ub[row] + g * om[i]
        # generalised force (9): gravity and the E-frame disturbance force rotated into the body
        gx, gy, gz = fw[0], fw[1], fw[2] - self.mass * GRAVITY
        fx = r00 * gx + r10 * gy + r20 * gz + ub[0]
        fy = r01 * gx + r11 * gy + r21 * gz + ub[1]
        fz = r02 * gx + r12 * gy + r22 * gz + ub[2]
        I = self._I
        ix = I[0][0] * p + I[0][1] * q + I[0][2] * r
        iy = I[1][0] * p + I[1][1] * q + I[1][2] * r
        iz = I[2][0] * p + I[2][1] * q + I[2][2] * r
        tx = ub[3] + tb[0] - (q * iz - r * iy)
        ty = ub[4] + tb[1] - (r * ix - p * iz)
        tz = ub[5] + tb[2] - (p * iy - q * ix)
        J = self._Iinv
        tt = st / ct
        inv_m = 1.0 / self.mass
        out = [
            r00 * u + r01 * v + r02 * w,  # eq. (1): xi_dot = R v^B
            r10 * u + r11 * v + r12 * w,
            r20 * u + r21 * v + r22 * w,
            p + sf * tt * q + cf * tt * r,  # eq. (6): eta_dot = Omega_B omega^B
            cf * q - sf * r,
            (sf * q + cf * r) / ct,
            fx * inv_m - (q * w - r * v),  # eq. (7)
            fy * inv_m - (r * u - p * w),
            fz * inv_m - (p * v - q * u),
            J[0][0] * tx + J[0][1] * ty + J[0][2] * tz,  # eq. (8)
            J[1][0] * tx + J[1][1] * ty + J[1][2] * tz,
            J[2][0] * tx + J[2][1] * ty + J[2][2] * tz,
        ]
        for i, inv_tau in enumerate(self._inv_tau):
            out.append((cmd[i] - om[i]) * inv_tau if inv_tau else 0.0 * om[i])
        return out

    def derivative(
        self, y: np.ndarray, cmd: np.ndarray, force_world: np.ndarray, torque_body: np.ndarray
    ) -> np.ndarray:
        """dy/dt for states y (B, 12+N) under held command and applied force/torque."""
        cols = self._components(list(y.T), list(cmd.T), list(force_world.T), list(torque_body.T), np)
        return np.stack([np.broadcast_to(c, y.shape[:1]) for c in cols], axis=1)

    def step(self, y: np.ndarray, cmd: np.ndarray, disturbance: np.ndarray, t: float) -> np.ndarray:
        """One RK4 step of dt. ``cmd`` (B, N) Omega commands, ``disturbance`` (B, 6)."""
        cmd = np.clip(cmd, 0.0, self.omega2_max)
        if not np.all(self.lagged):
            y = y.copy()
            y[:, 12:] = np.where(self.lagged, y[:, 12:], cmd)
        f_held, t_held = self._held_terms(y, t)
        force_world = disturbance[:, :3] + f_held
        torque = disturbance[:, 3:] + t_held
        if y.shape[0] == 1:
            y_next = np.array(
                [self._rk4(y[0].tolist(), cmd[0].tolist(), force_world[0].tolist(), torque[0].tolist(), math)]
            )
        else:
            cols = list(np.ascontiguousarray(y.T))  # one contiguous (B,) row per state component
            fw, tb = list(np.ascontiguousarray(force_world.T)), list(np.ascontiguousarray(torque.T))
            y_next = np.stack(self._rk4(cols, list(np.ascontiguousarray(cmd.T)), fw, tb, np), axis=1)
        if not np.all(self.lagged):
            y_next[:, 12:] = np.where(self.lagged, y_next[:, 12:], cmd)
        return y_next

    def _held_cols(self, cols: list) -> tuple[list, list]:
        """:meth:`_held_terms` on component rows (batch path of :meth:`fly`); zeros as 0.0."""
        zero3 = [0.0, 0.0, 0.0]
        if not self.gyroscopic:
            return zero3, zero3
        p, q, r = cols[9], cols[10], cols[11]
        h = [0.0, 0.0, 0.0]
        for i in range(self.n):
            g = self.gyro_matrix[:, i]
            if not np.any(g):
                continue
            w = np.sqrt(np.maximum(cols[12 + i], 0.0))
            for k in range(3):
                if g[k]:
                    h[k] = h[k] + g[k] * w
        # tau = -omega^B x h  (eq. 10)
        return zero3, [-(q * h[2] - r * h[1]), -(r * h[0] - p * h[2]), -(p * h[1] - q * h[0])]

    def _rk4(self, y: list, cmd: list, fw: list, tb: list, xp) -> list:
        h = self.dt
        f = self._components
        if self.integrator == "euler":
            return [a + h * b for a, b in zip(y, f(y, cmd, fw, tb, xp), strict=True)]
        k1 = f(y, cmd, fw, tb, xp)
        k2 = f([a + 0.5 * h * b for a, b in zip(y, k1, strict=True)], cmd, fw, tb, xp)
        k3 = f([a + 0.5 * h * b for a, b in zip(y, k2, strict=True)], cmd, fw, tb, xp)
        k4 = f([a + h * b for a, b in zip(y, k3, strict=True)], cmd, fw, tb, xp)
        s = h / 6.0
        return [a + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)]

    def simulate(
        self,
        initial: VehicleState,
        omega2_cmd: np.ndarray,
        disturbance: np.ndarray | None = None,
        progress=None,
    ) -> np.ndarray:
        """Integrate per-step commands (n_steps, N) or (B, n_steps, N); returns states
        (B, n_steps + 1, 12 + N). ``progress(done, total)`` is called every 1000 steps."""
        cmd = np.asarray(omega2_cmd, dtype=float)
        if cmd.ndim == 2:
            cmd = cmd[None]
        B, n_steps, _ = cmd.shape
        dist = (
            np.zeros((B, n_steps, 6))
            if disturbance is None
            else np.broadcast_to(np.asarray(disturbance, dtype=float).reshape((-1, n_steps, 6)), (B, n_steps, 6))
        )
        y = self.pack(initial)
        if y.shape[0] == 1 and B > 1:
            y = np.repeat(y, B, axis=0)
        out = np.empty((B, n_steps + 1, y.shape[1]))
        out[:, 0] = y
        t0 = float(initial.time)
        if B == 1 and self.drag is None:
            return self._simulate_one(y[0], cmd[0], dist[0], t0, out, progress)
        for i in range(n_steps):
            try:
                y = self.step(y, cmd[:, i], dist[:, i], t0 + i * self.dt)
            except SimulationError as exc:
                raise SimulationError(f"{exc} (at t = {t0 + i * self.dt:.6g} s)", time=t0 + i * self.dt) from None
            if not np.all(np.isfinite(y)):
                raise SimulationError(
                    f"analytic model: non-finite state at t = {t0 + (i + 1) * self.dt:.6g} s",
                    time=t0 + (i + 1) * self.dt,
                )
            out[:, i + 1] = y
        return out

    def _simulate_one(
        self, y0: np.ndarray, cmd: np.ndarray, dist: np.ndarray, t0: float, out: np.ndarray, progress=None
    ):
        """:meth:`simulate` for one vehicle, all in Python floats (the cross-check's path)."""
        cmds = np.minimum(np.maximum(cmd, 0.0), self.omega2_max).tolist()
        dists = dist.tolist()
        lagged = self.lagged.tolist()
        all_lagged = all(lagged)
        gyro = [(i, *map(float, self.gyro_matrix[:, i])) for i in range(self.n) if np.any(self.gyro_matrix[:, i])]
        gyro = gyro if self.gyroscopic else []
        sqrt, rk4 = math.sqrt, self._rk4
        y = y0.tolist()
        rows = out[0]
        for i, (c, d) in enumerate(zip(cmds, dists, strict=True)):
            if not all_lagged:
                y = y[:12] + [o if lag else ci for o, lag, ci in zip(y[12:], lagged, c, strict=True)]
            tx, ty, tz = d[3], d[4], d[5]
            if gyro:  # eq. (10), held over the step: tau = -omega^B x h
                hx = hy = hz = 0.0
                for k, gx, gy, gz in gyro:
                    o = y[12 + k]
                    w = sqrt(o) if o > 0.0 else 0.0
                    hx, hy, hz = hx + gx * w, hy + gy * w, hz + gz * w
                p, q, r = y[9], y[10], y[11]
                tx, ty, tz = tx - (q * hz - r * hy), ty - (r * hx - p * hz), tz - (p * hy - q * hx)
            t = t0 + i * self.dt
            try:
                y = rk4(y, c, d[:3], [tx, ty, tz], math)
            except SimulationError as exc:
                raise SimulationError(f"{exc} (at t = {t:.6g} s)", time=t) from None
            if not all_lagged:
                y = y[:12] + [o if lag else ci for o, lag, ci in zip(y[12:], lagged, c, strict=True)]
            rows[i + 1] = y
            if progress is not None and (i + 1) % 1000 == 0:
                progress(i + 1, len(cmds))
        if not np.all(np.isfinite(rows)):
            bad = int(np.argmax(~np.all(np.isfinite(rows), axis=1)))
            t = t0 + bad * self.dt
            raise SimulationError(f"analytic model: non-finite state at t = {t:.6g} s", time=t)
        return out

    def state_of(self, y: np.ndarray, time: float = 0.0) -> VehicleState:
        """The batched VehicleState a controller sees, from packed states (B, 12 + N)."""
        R = euler_to_matrix(y[:, 3:6])
        velocity = np.einsum("bij,bj->bi", R, y[:, 6:9])
        return VehicleState(
            y[:, 0:3].copy(), euler_to_quat(y[:, 3:6]), velocity, y[:, 9:12].copy(), y[:, 12:].copy(), time
        )

    def fly(
        self,
        policy,
        duration: float,
        initial: VehicleState,
        n_vehicles: int | None = None,
        record_every: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Closed loop over a batch: ``policy(t, state) -> Omega (B, N)`` every ``policy.period``.

        Returns the final packed states (B, 12 + N) and, with ``record_every``, the states every
        that many steps (T, B, 12 + N)."""
        from .simulator import steps_for

        n_steps = steps_for(duration, self.dt)
        k = max(1, int(round(policy.period / self.dt)))
        y = self.pack(initial)
        if n_vehicles and y.shape[0] == 1 and n_vehicles > 1:
            y = np.repeat(y, n_vehicles, axis=0)
        B = y.shape[0]
        records = [y] if record_every else None
        t0 = float(initial.time)
        t = t0
        if B == 1 or self.drag is not None or not np.all(self.lagged):
            zeros = np.zeros((B, 6))
            cmd = None
            for i in range(n_steps):
                if i % k == 0:
                    state = self.state_of(y, t)
                    if B == 1:  # a one-vehicle policy takes and returns unbatched arrays
                        state = VehicleState(
                            state.position[0],
                            state.quaternion[0],
                            state.velocity[0],
                            state.omega_body[0],
                            state.rotor_omega2[0],
                            t,
                        )
                    cmd = np.asarray(policy(t, state), dtype=float).reshape(B, self.n)
                y = self.step(y, cmd, zeros, t)
                t = t0 + (i + 1) * self.dt
                if records is not None and (i + 1) % record_every == 0:
                    records.append(y)
        else:  # a batch on component rows: contiguous (B,) arrays, converted only at control ticks
            cols = list(np.ascontiguousarray(y.T))
            cmd_cols: list = []
            for i in range(n_steps):
                if i % k == 0:
                    y = np.stack(cols, axis=1)
                    cmd = np.clip(np.asarray(policy(t, self.state_of(y, t)), dtype=float), 0.0, self.omega2_max)
                    cmd_cols = list(np.ascontiguousarray(cmd.reshape(B, self.n).T))
                fw, tb = self._held_cols(cols)
                cols = self._rk4(cols, cmd_cols, fw, tb, np)
                t = t0 + (i + 1) * self.dt
                if records is not None and (i + 1) % record_every == 0:
                    records.append(np.stack(cols, axis=1))
            y = np.stack(cols, axis=1)
        if not np.all(np.isfinite(y)):
            raise SimulationError(f"analytic model: non-finite state by t = {t:.6g} s", time=t)
        return y, (np.stack(records) if records is not None else None)

    def trajectory(
        self,
        states: np.ndarray,
        omega2_cmd: np.ndarray,
        disturbance: np.ndarray | None,
        t0: float = 0.0,
        meta: dict | None = None,
    ) -> Trajectory:
        """A Trajectory of one vehicle's states (n_steps + 1, 12 + N) from :meth:`simulate`."""
        n = states.shape[0]
        time = t0 + np.arange(n) * self.dt
        R = euler_to_matrix(states[:, 3:6])
        velocity = np.einsum("tij,tj->ti", R, states[:, 6:9])
        cmd = np.asarray(omega2_cmd, dtype=float)
        cmd = np.clip(np.concatenate([cmd, cmd[-1:]], axis=0), 0.0, self.omega2_max)
        dist = np.zeros((n, 6)) if disturbance is None else np.concatenate([disturbance, disturbance[-1:]], axis=0)
        info = {"airframe": self.airframe.name, "integrator": "analytic-rk4", "timestep": self.dt}
        info.update(meta or {})
        return Trajectory.from_arrays(
            self.gamma,
            time,
            states[:, 0:3],
            euler_to_quat(states[:, 3:6]),
            velocity,
            states[:, 9:12],
            states[:, 12:],
            cmd,
            dist,
            info,
        )
