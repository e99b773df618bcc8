"""The learning environments' core: B worlds of one airframe stepped together, no loop over worlds.

Physics: the analytic model's equations (:mod:`mjrotor.physics.newton_euler`) in the quaternion
representation, classical RK4 at ``physics_hz`` (default 500 Hz; ``integrator="euler"``: MuJoCo's
semi-implicit Euler, one evaluation a step), compiled by numba: a step is one call of the fused
kernel :func:`mjrotor.envs.kernel.step_worlds` (the worlds in chunks on numba's threads; plain
Python without numba, slower), which also runs the ``ctbr`` inner loops and writes the
observations and rewards. Each world has its own parameter row, so domain randomisation changes mass,
inertia, b, d (and with them Gamma_B) and the motors' time constants per world.

Actions (``action``), each component in [-1, 1] (values outside are clipped; NaN is an error):

* ``"rotors"``: normalised rotor speeds, w_i = (a_i + 1) / 2 w_max,i, commanded to the motors;
* ``"ctbr"``: collective thrust and body rates, [T, p, q, r]: T = (a_0 + 1) / 2 T_max (T_max the
  largest Fz of Gamma_B), rates a_1..3 times the controller's rate limits; flown through mjrotor's
  rate loop, allocator, lag compensation and yaw-reaction feedforward, compiled into the kernel
  (:mod:`mjrotor.control.inner`, what
  :meth:`~mjrotor.control.position_cascade.CascadeController.rate_commands` runs);
* ``"cta"``: collective thrust and attitude, [T, roll, pitch, yaw]: roll and pitch a_1,2 times the
  controller's tilt limit, yaw a_3 times pi; through the attitude loop and the same inner loops.

The controller runs at ``control_hz`` (default: once per action, ``action_hz`` = 100 Hz) and its
rotor commands are held over the physics steps in between.

Tasks, rewards and episode ends: :mod:`mjrotor.envs.tasks`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control import inner
from ..control.position_cascade import CascadeController
from ..model.airframe import Airframe, load_airframe
from ..model.cas import cas_matrix, hover_allocation
from ..physics import newton_euler as ne
from ..physics.analytic import parameter_row, parameter_rows, rotor_state_of
from ..types.state import VehicleState
from ..util import jit
from ..util.errors import InputError, MjrotorError
from ..util.suggest import suggest
from . import kernel
from .randomization import Randomization, between, uniforms
from .tasks import TASKS, Task

ACTIONS = ("rotors", "ctbr", "cta")
INTEGRATORS = ("rk4", "euler")  # classical RK4 (the default), MuJoCo's semi-implicit Euler
# slots of an episode's draws (randomization.uniforms): the start, the task, then the parameters
START_SLOTS = 12  # position offset 3, attitude 3, velocity 3, body rates 3
TASK_SLOTS = 16


@dataclass(frozen=True)
class Rates:
    action_hz: float
    physics_hz: float
    control_hz: float

    @property
    def substeps(self) -> int:
        return int(round(self.physics_hz / self.control_hz))

    @property
    def ticks(self) -> int:
        return int(round(self.control_hz / self.action_hz))


def _whole_ratio(a: float, b: float, what: str) -> None:
    r = a / b
    if not (abs(r - round(r)) < 1e-9 and round(r) >= 1):
        raise InputError(f"{what}: {a:g} Hz is not a whole multiple of {b:g} Hz")


def resolve_airframe(airframe: Airframe | str) -> Airframe:
    if isinstance(airframe, Airframe):
        return airframe
    if not isinstance(airframe, str):
        raise InputError(f"airframe: expected a shipped name or a YAML path, got {type(airframe).__name__}")
    return load_airframe(airframe)


class Fleet:
    """B worlds: state, parameters, task, controller; :meth:`step` advances every world one action."""

    def __init__(
        self,
        num_envs: int,
        airframe: Airframe | str = "x4",
        task: str = "hover",
        action: str = "ctbr",
        *,
        action_hz: float = 100.0,
        physics_hz: float = 500.0,
        control_hz: float | None = None,
        episode_s: float = 5.0,
        integrator: str = "rk4",
        randomize=None,
        start_spread: float = 1.0,
    ) -> None:
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise InputError(f"num_envs: expected a whole number >= 1, got {num_envs!r}")
        if action not in ACTIONS:
            raise InputError(f"action: unknown action mode {action!r}{suggest(str(action), ACTIONS)}; expected one "
                             f"of {', '.join(ACTIONS)}")
        if task not in TASKS:
            raise InputError(f"task: unknown task {task!r}{suggest(str(task), TASKS)}; expected one of "
                             f"{', '.join(TASKS)}")
        for name, hz in (("action_hz", action_hz), ("physics_hz", physics_hz), ("control_hz", control_hz)):
            if hz is not None and not (isinstance(hz, (int, float)) and math.isfinite(hz) and hz > 0):
                raise InputError(f"{name}: expected a positive frequency in Hz, got {hz!r}")
        control_hz = float(action_hz if control_hz is None else control_hz)
        _whole_ratio(physics_hz, control_hz, "physics_hz / control_hz")
        _whole_ratio(control_hz, action_hz, "control_hz / action_hz")
        if integrator not in INTEGRATORS:
            raise InputError(f"integrator: unknown integrator {integrator!r}{suggest(str(integrator), INTEGRATORS)}; "
                             f"expected one of {', '.join(INTEGRATORS)}")
        self.rk4 = integrator == "rk4"
        if not (isinstance(episode_s, (int, float)) and math.isfinite(episode_s) and episode_s > 0):
            raise InputError(f"episode_s: expected a positive duration in s, got {episode_s!r}")
        if not (isinstance(start_spread, (int, float)) and math.isfinite(start_spread) and start_spread >= 0):
            raise InputError(f"start_spread: expected a number >= 0, got {start_spread!r}")
        self.airframe = af = resolve_airframe(airframe)
        self.B, self.N = int(num_envs), af.n_rotors
        self.rates = Rates(float(action_hz), float(physics_hz), control_hz)
        self.dt = 1.0 / self.rates.physics_hz
        self.action_mode = action
        self.task: Task = TASKS[task](af)
        self.max_steps = max(1, int(round(episode_s * action_hz)))
        self.start_spread = float(start_spread)
        self.randomization = Randomization.parse(randomize)
        self.rotor_state = rotor_state_of(af)
        self.omega_max = af.omega_max.copy()
        self.omega2_max = self.omega_max**2
        gamma = cas_matrix(af)
        self.thrust_max = float(np.clip(gamma[2], 0.0, None) @ self.omega2_max)
        self.hover_omega = np.sqrt(np.clip(hover_allocation(af, gamma).omega2, 0.0, self.omega2_max))
        self.controller = None
        self.ctl = np.zeros(inner.HEADER)  # the packed inner loops (ctbr, cta): control.inner.constants
        self.rate_limit = np.zeros(3)
        if action != "rotors":
            try:
                self.controller = CascadeController(af, period=1.0 / control_hz)
            except MjrotorError as exc:
                raise InputError(f"action {action!r} needs mjrotor's controller for {af.name}: {exc}") from None
            g = self.controller.gains
            self.rate_limit = np.asarray(g.rate_max, dtype=float)
            self.tilt_limit = float(g.tilt_max)
            self.ctl = inner.constants(self.controller)
        self.action_size = self.N if action == "rotors" else 4
        self.obs_size = 18 + self.N
        n_slots = START_SLOTS + TASK_SLOTS + 3 + 3 * self.N + 3
        self._slots = n_slots
        # per world
        B, S = self.B, ne.QUAT_STATE + self.N
        self.y = np.zeros((B, S))
        self.cmd = np.zeros((B, self.N))
        self.wind = np.zeros((B, 3))
        self.keys = np.zeros(B, dtype=np.uint64)
        self.episodes = np.zeros(B, dtype=np.int64)
        self.steps = np.zeros(B, dtype=np.int64)
        self._nominal_row = parameter_row(af)
        self.prm = np.tile(self._nominal_row, (B, 1))
        self.params = self._nominal_report(B)
        self.task_state = self.task.allocate(B)
        self._task_arrays = self.task.arrays(self.task_state, B)
        self.last_action = np.zeros((B, self.action_size))
        self.returns = np.zeros(B)
        # the fused step's outputs (mjrotor.envs.kernel), allocated once
        self.obs = np.zeros((B, self.obs_size), dtype=np.float32)
        self.reward = np.zeros(B)
        self.terminated = np.zeros(B, dtype=bool)
        self.truncated = np.zeros(B, dtype=bool)
        self.position_error = np.zeros(B)
        self._rotor_code = {"none": kernel.ROTOR_NONE, "omega": kernel.ROTOR_OMEGA,
                            "omega2": kernel.ROTOR_OMEGA2}[self.rotor_state]
        self._mode = {"rotors": kernel.MODE_ROTORS, "ctbr": kernel.MODE_CTBR, "cta": kernel.MODE_SCORE}[action]
        self._kernel = kernel.step_worlds_serial if B == 1 else kernel.step_worlds
        chunks = 1 if B == 1 else min(B, max(1, jit.threads()))  # one chunk of worlds per thread
        self._physics, self._flat = kernel.scratch(chunks, S, self.N)

    # --- parameters -----------------------------------------------------------------------------
    def _nominal(self, m: int):
        af = self.airframe
        return (np.full(m, af.mass), np.broadcast_to(af.inertia, (m, 3, 3)).copy(), np.tile(af.b, (m, 1)),
                np.tile(af.d, (m, 1)), np.ones((m, self.N)))

    def _nominal_report(self, m: int) -> dict[str, np.ndarray]:
        mass, inertia, b, d, scale = self._nominal(m)
        return {"mass": mass, "inertia": np.stack([np.diagonal(i) for i in inertia]), "b": b, "d": d,
                "motor_time_constant_scale": scale, "wind": np.zeros((m, 3))}

    def _draw_parameters(self, u: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Parameter rows (m, P) and their report from the draws u (m, slots)."""
        m, N = u.shape[0], self.N
        mass, inertia, b, d, scale = self._nominal(m)
        r = self.randomization.ranges
        at = START_SLOTS + TASK_SLOTS
        f_mass, f_inertia = u[:, at], u[:, at + 1 : at + 4]
        f_b, f_d, f_tau = (u[:, at + 4 + k * N : at + 4 + (k + 1) * N] for k in range(3))
        w = u[:, at + 4 + 3 * N : at + 6 + 3 * N]
        if "mass" in r:
            mass = mass * between(f_mass, *r["mass"])
        if "inertia" in r:
            factors = between(f_inertia, *r["inertia"])
            root = np.sqrt(factors)  # I' = D I D with D = diag(sqrt(f)): principal moments scale by f
            inertia = inertia * root[:, :, None] * root[:, None, :]
        if "b" in r:
            b = b * between(f_b, *r["b"])
        if "d" in r:
            d = d * between(f_d, *r["d"])
        if "motor_time_constant" in r:
            scale = between(f_tau, *r["motor_time_constant"])
        wind = np.zeros((m, 3))
        if "wind" in r:
            speed = between(w[:, 0], *r["wind"])
            heading = 2.0 * math.pi * w[:, 1]
            wind[:, 0], wind[:, 1] = speed * np.cos(heading), speed * np.sin(heading)
        if r.keys() - {"wind"}:
            rows = parameter_rows(self.airframe, mass, inertia, b, d, scale, nominal=self._nominal_row)
        else:
            rows = np.broadcast_to(self._nominal_row, (m, self._nominal_row.size))
        report = {"mass": mass, "inertia": np.stack([np.diagonal(i) for i in inertia]), "b": b, "d": d,
                  "motor_time_constant_scale": scale, "wind": wind}
        return rows, report

    # --- episodes -------------------------------------------------------------------------------
    def seed(self, seed: int | None) -> None:
        """World i's key becomes seed + i (a fresh random seed when None); episodes count from 0."""
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputError(f"seed: expected a whole number >= 0, got {seed!r}")
        self.keys = (np.uint64(seed) + np.arange(self.B, dtype=np.uint64)).astype(np.uint64)
        self.episodes[:] = -1

    def reset_worlds(self, idx: np.ndarray) -> None:
        """Start the next episode of the worlds ``idx``: parameters, start state, task."""
        if idx.size == 0:
            return
        self.episodes[idx] += 1
        u = uniforms(self.keys[idx], self.episodes[idx], self._slots)
        if self.randomization.ranges:  # else every world keeps the nominal rows, report and no wind
            rows, report = self._draw_parameters(u)
            self.prm[idx] = rows
            for k, v in report.items():
                self.params[k][idx] = v
            self.wind[idx] = report["wind"]
        self.task.reset(self.task_state, idx, u[:, START_SLOTS : START_SLOTS + TASK_SLOTS])
        start = self.task.start_position(self.task_state, idx)
        s = self.start_spread
        us = u[:, :START_SLOTS]
        pos = start + s * between(us[:, 0:3], -0.5, 0.5)
        euler = s * between(us[:, 3:6], -1.0, 1.0) * np.array([0.35, 0.35, math.pi])
        vel = s * between(us[:, 6:9], -0.5, 0.5)
        rates = s * between(us[:, 9:12], -0.5, 0.5)
        cr, sr = np.cos(0.5 * euler[:, 0]), np.sin(0.5 * euler[:, 0])
        cp, sp = np.cos(0.5 * euler[:, 1]), np.sin(0.5 * euler[:, 1])
        cy, sy = np.cos(0.5 * euler[:, 2]), np.sin(0.5 * euler[:, 2])
        q = np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                      cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=1)  # fmt: skip
        y = self.y
        y[idx, 0:3], y[idx, 3:7], y[idx, 7:10], y[idx, 10:13] = pos, q, vel, rates
        hover = np.broadcast_to(self.hover_omega, (idx.size, self.N))
        y[idx, 13:] = hover**2 if self.rotor_state == "omega2" else hover
        self.cmd[idx] = hover**2
        self.steps[idx] = 0
        self.last_action[idx] = 0.0
        self.returns[idx] = 0.0

    # --- the state a controller sees ----------------------------------------------------------
    def rotor_omega2(self) -> np.ndarray:
        rot = self.y[:, ne.QUAT_STATE :]
        if self.rotor_state == "omega":
            w = np.maximum(rot, 0.0)
            return w * w
        if self.rotor_state == "omega2":
            return np.maximum(rot, 0.0)
        return np.clip(self.cmd, 0.0, self.omega2_max)

    def vehicle_state(self) -> VehicleState:
        y = self.y
        return VehicleState(y[:, 0:3], y[:, 3:7], y[:, 7:10], y[:, 10:13], self.rotor_omega2())

    # --- actions ------------------------------------------------------------------------------
    def check_action(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=float) if not isinstance(action, np.ndarray) else action.astype(float, copy=False)
        if a.shape != (self.B, self.action_size):
            if self.B == 1 and a.shape == (self.action_size,):
                a = a[None]
            else:
                raise InputError(f"action: expected shape {(self.B, self.action_size)} ({self.action_mode}: "
                                 f"{self.action_size} per world), got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0]
            raise InputError(f"action: world {int(bad[0])} component {int(bad[1])} is {float(a[tuple(bad)])}; "
                             "expected finite numbers in [-1, 1]")
        return np.clip(a, -1.0, 1.0)

    def rotor_commands(self, a: np.ndarray) -> np.ndarray:
        """Omega (B, N) for the clipped actions a (B, A) at the current state."""
        if self.action_mode == "rotors":
            w = 0.5 * (a + 1.0) * self.omega_max
            return w * w
        assert self.controller is not None
        thrust = 0.5 * (a[:, 0] + 1.0) * self.thrust_max
        state = self.vehicle_state()
        if self.action_mode == "ctbr":
            return self.controller.rate_commands(state, thrust, a[:, 1:4] * self.rate_limit)
        roll, pitch, yaw = a[:, 1] * self.tilt_limit, a[:, 2] * self.tilt_limit, a[:, 3] * math.pi
        cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
        Rd = np.empty((self.B, 3, 3))
        Rd[:, 0, 0], Rd[:, 0, 1], Rd[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
        Rd[:, 1, 0], Rd[:, 1, 1], Rd[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
        Rd[:, 2, 0], Rd[:, 2, 1], Rd[:, 2, 2] = -sp, cp * sr, cp * cr
        return self.controller.attitude_commands(state, thrust, Rd)

    # --- stepping -----------------------------------------------------------------------------
    def step(self, a: np.ndarray) -> None:
        """Fly every world one action period under the clipped actions a (B, A) and score it: one
        call of the fused kernel (:func:`mjrotor.envs.kernel.step_worlds`) writes ``obs``,
        ``reward``, ``terminated``, ``truncated``, ``position_error`` and ``returns``."""
        if self._mode == kernel.MODE_SCORE:  # cta: the attitude loop in numpy, tick by tick
            n = self.rates.substeps
            for _ in range(self.rates.ticks):
                cmd = self.rotor_commands(a)
                self.cmd[:] = np.clip(cmd, 0.0, self.omega2_max)
                advance = ne.advance_held_serial if self.B == 1 else ne.advance_held
                advance(self.y, self.cmd, self.wind, self.prm, self.dt, n, self.rk4)
            self.steps += 1
        self._kernel(a, self._mode, self.rates.ticks, self.rates.substeps, self.dt, self.rk4, self.y, self.cmd,
                     self.wind, self.prm, self.ctl, self.thrust_max, self.rate_limit, self.omega_max,
                     self.omega2_max, self._rotor_code, self.task.task_id, *self._task_arrays, self.steps,
                     self.rates.action_hz, self.max_steps, self.returns, self.obs, self.reward, self.terminated,
                     self.truncated, self.position_error, self._physics, self._flat)
        self.last_action = a

    def observe(self, idx: np.ndarray | None = None) -> np.ndarray:
        """The observation rows of the worlds ``idx`` (all when None) written into ``obs`` (B, 18 + N):
        position error (reference - position, 3), velocity error (3), R row-major (9), body rates
        (3), rotor speeds / w_max (N); float32. Returns ``obs``."""
        idx = np.arange(self.B) if idx is None else np.asarray(idx, dtype=np.int64)
        kernel.observe_worlds(idx, self.steps, self.rates.action_hz, self.y, self._rotor_code, self.cmd,
                              self.omega_max, self.omega2_max, self.task.task_id, *self._task_arrays, self.obs)
        return self.obs

    def report(self) -> dict[str, np.ndarray]:
        """Each world's parameters of its current episode (copies)."""
        return {k: v.copy() for k, v in self.params.items()}
