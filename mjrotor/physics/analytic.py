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
(B vehicles of one airframe); one text serves a Python-float path (one vehicle, fastest) and a
numpy path (B vehicles), through the ``xp`` namespaces below.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import cas_matrix
from ..model.mjcf import MOTOR_OFF
from ..util.constants import GRAVITY
from ..util.errors import InputError, SimulationError
from ..util.rotations import euler_to_matrix, euler_to_quat, quat_to_euler
from .checks import steps_for, steps_per_tick
from .commands import HeldCommands, Policy
from .disturbance import Disturbance
from .forcemodel import ALL_EFFECTS, Effects, rotor_radii
from .state import VehicleState
from .trajectory import Trajectory
from .wind import Wind, as_wind

SINGULARITY_MARGIN_DEG = 0.05  # refuse |theta| closer than this to 90 deg
INTEGRATORS = ("rk4", "euler")


def _select(cond, a, b):
    return a if cond else b


class _Floats:
    sin, cos, sqrt = staticmethod(math.sin), staticmethod(math.cos), staticmethod(math.sqrt)
    maximum, minimum, where = staticmethod(max), staticmethod(min), staticmethod(_select)
    batched = False


class _Arrays:
    sin, cos, sqrt = staticmethod(np.sin), staticmethod(np.cos), staticmethod(np.sqrt)
    maximum, minimum, where = staticmethod(np.maximum), staticmethod(np.minimum), staticmethod(np.where)
    batched = True


FLOATS, ARRAYS = _Floats(), _Arrays()


def _rotor_frame(axis: np.ndarray) -> np.ndarray:
    """A right-handed frame [e_x e_y e_z] (columns, body frame) with e_z along the rotor axis."""
    a = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    ex = ref - (ref @ a) * a
    ex /= np.linalg.norm(ex)
    ey = np.cross(a, ex)
    return np.column_stack([ex, ey, a])


class AnalyticModel:
    """Integration of eqs. (1)-(11) and the real-flight terms for one airframe, over B vehicles.

    ``integrator="rk4"`` (classical, 4th order: the cross-check) or ``"euler"`` (explicit, first
    order). ``ground`` is the height of the ground plane (ground effect), None for free air."""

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
        self.shear = (0.0, 10.0)  # (exponent, reference height m) of the wind's height profile
        self.gamma = cas_matrix(airframe)
        self.mass = float(airframe.mass)
        self.n = airframe.n_rotors
        props = [r.propulsion for r in airframe.rotors]
        self.omega_max = airframe.omega_max.copy()
        self.omega2_max = self.omega_max**2
        self.omega_min = np.array([p.omega_min for p in props])
        self.tau_up = np.array([p.tau_up for p in props])
        self.tau_down = np.array([p.tau_down for p in props])
        self.slew = np.array([p.slew_rate for p in props])
        if airframe.motor_model == "omega2":
            self.rotor_state = "omega2" if np.any(airframe.time_constants > 0) else "none"
            self.tau = airframe.time_constants.copy()
        else:
            self.rotor_state = "omega" if np.any(self.tau_up > 0) or np.any(self.tau_down > 0) else "none"
        self.min_cos_theta = math.sin(math.radians(SINGULARITY_MARGIN_DEG))
        self._gamma_entries = [
            (r, i, float(self.gamma[r, i])) for r in range(6) for i in range(self.n) if self.gamma[r, i] != 0.0
        ]
        self._I = airframe.inertia.tolist()
        self._Iinv = np.linalg.inv(airframe.inertia).tolist()
        J = airframe.rotor_inertias
        self.gyroscopic = bool(effects.gyroscopic and np.any(J))
        self.reaction = bool(effects.rotor_reaction and np.any(J) and self.rotor_state == "omega")
        k = {name: np.array([getattr(p, name) for p in props]) for name in ("k_d", "k_z", "k_h", "k_flap")}
        self.aero = bool(effects.rotor_aero and any(np.any(v) for v in k.values()))
        self.ground_effect = bool(effects.ground_effect and ground is not None)
        drag = airframe.drag
        self.drag = bool(effects.body_drag and drag.active)
        self._drag = (drag.linear.tolist(), drag.angular.tolist(), drag.quadratic.tolist())
        # per rotor, as Python floats: position, frame, spin, J, b, k's, radius
        radii = rotor_radii(airframe)
        self._rotors = []
        for i, rotor in enumerate(airframe.rotors):
            C = _rotor_frame(rotor.axis)
            self._rotors.append(
                dict(
                    r=rotor.position.tolist(),
                    C=C.tolist(),
                    a=rotor.axis.tolist(),
                    P=float(rotor.spin),
                    J=float(J[i]),
                    b=float(airframe.b[i]),
                    kd=float(k["k_d"][i]),
                    kz=float(k["k_z"][i]),
                    kh=float(k["k_h"][i]),
                    kflap=float(k["k_flap"][i]),
                    radius=float(radii[i]),
                )
            )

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

    # --- the derivative ------------------------------------------------------------------------
    def _motor(self, i: int, w, cmd, xp):
        """d w_i/dt of the motor model on w (the command cmd is w_c^2; 0 brakes the motor to a stop;
        below 0 the motor is off and the rotor free-wheels against its drag: d w/dt = -(d_i/J_i) w^2,
        or decays with tau_down without rotor inertia)."""
        off = cmd < 0.0
        if xp.batched and not np.any(off):
            off = None
        elif not xp.batched and not off:
            off = None
        free = None
        if off is not None:
            J = self._rotors[i]["J"]
            d = float(self.airframe.d[i])
            free = -(d / J) * w * abs(w) if J > 0 else -w / float(self.tau_down[i])
        wc = xp.sqrt(xp.maximum(cmd, 0.0))
        wmin = float(self.omega_min[i])
        if wmin > 0:
            wc = xp.where((wc > 0.0) & (wc < wmin) if xp.batched else (0.0 < wc < wmin), wmin, wc)
        wc = xp.minimum(wc, float(self.omega_max[i]))
        rising = wc >= w
        up, down = float(self.tau_up[i]), float(self.tau_down[i])
        rate = (wc - w) / xp.where(rising, up, down)
        slew = float(self.slew[i])
        if slew > 0:
            rate = xp.minimum(xp.maximum(rate, -slew), slew)
        if off is not None:
            rate = xp.where(off, free, rate)
        return rate

    def _components(self, y: list, cmd: list, fw: list, tb: list, wind: list, xp) -> list:
        """dy/dt component by component. Entries are floats (one vehicle, ``xp`` = FLOATS) or (B,)
        arrays (``xp`` = ARRAYS); ``wind`` is the E-frame wind at this stage's time."""
        px, py, pz, phi, th, psi, u, v, w, p, q, r = y[:12]
        rot = y[12:]
        cf, sf, ct, st, cp, sp = xp.cos(phi), xp.sin(phi), xp.cos(th), xp.sin(th), xp.cos(psi), xp.sin(psi)
        near = abs(ct) < self.min_cos_theta if not xp.batched else np.any(np.abs(ct) < self.min_cos_theta)
        if near:
            raise SimulationError(
                "analytic model: Euler-angle singularity, |theta| = "
                f"{np.degrees(np.max(np.abs(th))):.4f} deg is within {SINGULARITY_MARGIN_DEG} deg of 90 deg, "
                "where Omega_B of eq. (6) is undefined"
            )
        # R(eta), eqs. (2)-(5): body -> E-frame
        r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
        r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
        r20, r21, r22 = -st, ct * sf, ct * cf
        # rotor speeds and their rates
        n = self.n
        rates = [0.0] * n
        if self.rotor_state == "omega":
            om = [xp.maximum(rot[i], 0.0) for i in range(n)]
            om2 = [x * x for x in om]
            rates = [self._motor(i, rot[i], cmd[i], xp) for i in range(n)]
        elif self.rotor_state == "omega2":
            om2 = [xp.maximum(rot[i], 0.0) for i in range(n)]
            om = [xp.sqrt(x) for x in om2]
            rates = [(cmd[i] - rot[i]) / float(self.tau[i]) if self.tau[i] > 0 else 0.0 * rot[i] for i in range(n)]
        else:
            om2 = [xp.maximum(c, 0.0) for c in cmd]
            om = [xp.sqrt(x) for x in om2]
        # u_B = Gamma_B Omega (eq. 11)
        ub = [0.0] * 6
        for row, i, g in self._gamma_entries:
            ub[row] = ub[row] + g * om2[i]
        fx, fy, fz = ub[0], ub[1], ub[2]
        tx, ty, tz = ub[3], ub[4], ub[5]
        # the air: body-frame air-relative velocity of the COG, v_a = v^B - R^T w
        wx, wy, wz = wind
        alpha, zref = self.shear
        if alpha:  # power-law shear: the wind given at the reference height, scaled by (z / z_ref)^alpha
            height = xp.maximum(pz - (self.ground or 0.0), 0.01 * zref)
            scale = (height / zref) ** alpha
            wx, wy, wz = scale * wx, scale * wy, scale * wz
        ax_, ay_, az_ = u - (r00 * wx + r10 * wy + r20 * wz), v - (r01 * wx + r11 * wy + r21 * wz), w - (
            r02 * wx + r12 * wy + r22 * wz
        )
        if self.aero or self.ground_effect:
            for i, rp in enumerate(self._rotors):
                (rx, ry, rz), C = rp["r"], rp["C"]
                ex, ey, ez = (C[0][0], C[1][0], C[2][0]), (C[0][1], C[1][1], C[2][1]), (C[0][2], C[1][2], C[2][2])
                gx = gy = gz = 0.0  # force on the hub in the rotor frame
                lx = ly = lz = 0.0  # moment in the rotor frame
                if self.aero:
                    # hub velocity in the body frame, then in the rotor frame
                    hx, hy, hz = ax_ + (q * rz - r * ry), ay_ + (r * rx - p * rz), az_ + (p * ry - q * rx)
                    vx = ex[0] * hx + ex[1] * hy + ex[2] * hz
                    vy = ey[0] * hx + ey[1] * hy + ey[2] * hz
                    vz = ez[0] * hx + ez[1] * hy + ez[2] * hz
                    wi = om[i]
                    gx, gy = -wi * rp["kd"] * vx, -wi * rp["kd"] * vy
                    gz = -wi * rp["kz"] * vz + rp["kh"] * (vx * vx + vy * vy)
                    # flapping: -k_flap w (v x e_z) = -k_flap w (v_y, -v_x, 0) in the rotor frame
                    lx, ly = -rp["kflap"] * wi * vy, rp["kflap"] * wi * vx
                if self.ground_effect:
                    hub_z = pz + r20 * rx + r21 * ry + r22 * rz - self.ground
                    zmin = 0.5 * rp["radius"]
                    hub_z = xp.maximum(hub_z, zmin)
                    k = rp["radius"] / (4.0 * hub_z)
                    gz = gz + rp["b"] * om2[i] * (1.0 / (1.0 - k * k) - 1.0)
                # back to the body frame
                Fx = ex[0] * gx + ey[0] * gy + ez[0] * gz
                Fy = ex[1] * gx + ey[1] * gy + ez[1] * gz
                Fz = ex[2] * gx + ey[2] * gy + ez[2] * gz
                Mx = ex[0] * lx + ey[0] * ly + ez[0] * lz
                My = ex[1] * lx + ey[1] * ly + ez[1] * lz
                Mz = ex[2] * lx + ey[2] * ly + ez[2] * lz
                fx, fy, fz = fx + Fx, fy + Fy, fz + Fz
                tx = tx + (ry * Fz - rz * Fy) + Mx
                ty = ty + (rz * Fx - rx * Fz) + My
                tz = tz + (rx * Fy - ry * Fx) + Mz
        if self.gyroscopic or self.reaction:
            hx = hy = hz = 0.0
            for i, rp in enumerate(self._rotors):
                a0, a1, a2 = rp["a"]
                if self.gyroscopic:  # h = sum_i J_i s_i w_i a_i, s_i = -P_i
                    c = -rp["P"] * rp["J"] * om[i]
                    hx, hy, hz = hx + c * a0, hy + c * a1, hz + c * a2
                if self.reaction:  # reaction torque + P_i J_i w_dot_i a_i
                    c = rp["P"] * rp["J"] * rates[i]
                    tx, ty, tz = tx + c * a0, ty + c * a1, tz + c * a2
            # eq. (10): -omega^B x h
            tx, ty, tz = tx - (q * hz - r * hy), ty - (r * hx - p * hz), tz - (p * hy - q * hx)
        if self.drag:
            (clx, cly, clz), (cax, cay, caz), (cqx, cqy, cqz) = self._drag
            speed = xp.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
            fx, fy, fz = fx - (clx + speed * cqx) * ax_, fy - (cly + speed * cqy) * ay_, fz - (clz + speed * cqz) * az_
            tx, ty, tz = tx - cax * p, ty - cay * q, tz - caz * r
        # gravity and the E-frame disturbance force, into the body frame (eq. 9)
        gxw, gyw, gzw = fw[0], fw[1], fw[2] - self.mass * GRAVITY
        fx = fx + r00 * gxw + r10 * gyw + r20 * gzw
        fy = fy + r01 * gxw + r11 * gyw + r21 * gzw
        fz = fz + r02 * gxw + r12 * gyw + r22 * gzw
        tx, ty, tz = tx + tb[0], ty + tb[1], tz + tb[2]
        I = self._I
        ix = I[0][0] * p + I[0][1] * q + I[0][2] * r
        iy = I[1][0] * p + I[1][1] * q + I[1][2] * r
        iz = I[2][0] * p + I[2][1] * q + I[2][2] * r
        tx, ty, tz = tx - (q * iz - r * iy), ty - (r * ix - p * iz), tz - (p * iy - q * ix)
        Ji = self._Iinv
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
            Ji[0][0] * tx + Ji[0][1] * ty + Ji[0][2] * tz,  # eq. (8)
            Ji[1][0] * tx + Ji[1][1] * ty + Ji[1][2] * tz,
            Ji[2][0] * tx + Ji[2][1] * ty + Ji[2][2] * tz,
        ]
        if self.rotor_state == "none":
            out.extend(0.0 * x for x in rot)
        else:
            out.extend(rates)
        return out

    def _advance(self, y: list, cmd: list, fw: list, tb: list, winds: tuple, xp) -> list:
        """One step of dt; ``winds`` = the wind at the step's start, middle and end."""
        h, f = self.dt, self._components
        if self.integrator == "euler":
            return [a + h * b for a, b in zip(y, f(y, cmd, fw, tb, winds[0], xp), strict=True)]
        k1 = f(y, cmd, fw, tb, winds[0], xp)
        k2 = f([a + 0.5 * h * b for a, b in zip(y, k1, strict=True)], cmd, fw, tb, winds[1], xp)
        k3 = f([a + 0.5 * h * b for a, b in zip(y, k2, strict=True)], cmd, fw, tb, winds[1], xp)
        k4 = f([a + h * b for a, b in zip(y, k3, strict=True)], cmd, fw, tb, winds[2], xp)
        s = h / 6.0
        return [a + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)]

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
        B, n_steps, _ = cmd.shape
        out = np.empty((B, n_steps + 1, self.state_size))
        out[:, 0] = y0
        dist = None if disturbance is None else np.broadcast_to(np.asarray(disturbance, float), (B, n_steps, 6))
        winds = None if wind is None else np.broadcast_to(np.asarray(wind, float), (B, n_steps, 3, 3))
        if B == 1:
            self._simulate_one(out[0], cmd[0], dist, winds, t0, progress)
        else:
            zero3 = [0.0, 0.0, 0.0]
            calm = (zero3, zero3, zero3)
            cols = list(np.ascontiguousarray(out[:, 0].T))
            for i in range(n_steps):
                c = list(np.ascontiguousarray(cmd[:, i].T))
                fw = zero3 if dist is None else list(np.ascontiguousarray(dist[:, i, :3].T))
                tb = zero3 if dist is None else list(np.ascontiguousarray(dist[:, i, 3:].T))
                wi = calm if winds is None else tuple(list(np.ascontiguousarray(winds[:, i, s].T)) for s in range(3))
                cols = self._step_checked(cols, c, fw, tb, wi, ARRAYS, t0 + i * self.dt)
                out[:, i + 1] = np.stack(cols, axis=1)
                if progress is not None and (i + 1) % 1000 == 0:
                    progress(i + 1, n_steps)
        bad = ~np.isfinite(out).all(axis=2)
        if bad.any():
            step = int(np.argmax(bad.any(axis=0)))
            t = t0 + step * self.dt
            raise SimulationError(f"analytic model: non-finite state at t = {t:.6g} s", time=t)
        return out

    def _simulate_one(self, rows, cmd, dist, winds, t0, progress) -> None:
        cmds = cmd.tolist()
        zero3 = [0.0, 0.0, 0.0]
        dists = None if dist is None else dist[0].tolist()
        wl = None if winds is None else winds[0].tolist()
        calm = (zero3, zero3, zero3)
        y = rows[0].tolist()
        n = len(cmds)
        for i in range(n):
            d = dists[i] if dists is not None else None
            fw, tb = (zero3, zero3) if d is None else (d[:3], d[3:])
            y = self._step_checked(y, cmds[i], fw, tb, calm if wl is None else wl[i], FLOATS, t0 + i * self.dt)
            rows[i + 1] = y
            if progress is not None and (i + 1) % 1000 == 0:
                progress(i + 1, n)

    def _step_checked(self, y, cmd, fw, tb, winds, xp, t):
        try:
            return self._advance(y, cmd, fw, tb, winds, xp)
        except SimulationError as exc:
            raise SimulationError(f"{exc} (at t = {t:.6g} s)", time=t) from None
        except (OverflowError, ValueError, ZeroDivisionError):
            raise SimulationError(f"analytic model: the state left the domain of the model at t = {t:.6g} s",
                                  time=t) from None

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
