"""The learning environments' core: B worlds of one airframe stepped together, no loop over worlds.

Physics: the analytic model's equations (:mod:`mjrotor.physics.newton_euler`) in the quaternion
representation, classical RK4 at ``physics_hz`` (default 500 Hz; ``integrator="euler"``: MuJoCo's
semi-implicit Euler, one evaluation a step), compiled by numba: a step is one call of the fused
kernel :func:`mjrotor.envs.kernel.step_worlds` (the worlds in blocks of ``LANES``, structure of
arrays, the physics vectorised across a block's worlds; runs of blocks on numba's threads),
which also runs the ``ctbr`` inner loops, writes the observations and rewards and, for the vector
environment, draws the next episode of a finished world. Each
world has its own parameters, so domain randomisation changes mass, inertia, b, d (and with them
Gamma_B) and the motors' time constants per world.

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
from ..physics.analytic import parameter_row, rotor_state_of
from ..types.state import VehicleState
from ..util import jit
from ..util.errors import InputError, MjrotorError
from ..util.suggest import suggest
from . import kernel
from .randomization import Randomization
from .tasks import HOME, TASKS, Task

ACTIONS = ("rotors", "ctbr", "cta")
INTEGRATORS = ("rk4", "euler")  # classical RK4 (the default), MuJoCo's semi-implicit Euler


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
    """B worlds: state, parameters, task, controller; :meth:`step` advances every world one action
    (``autoreset``: and starts the next episode of a world whose episode ended, the vector
    environment's same-step reset)."""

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
        autoreset: bool = False,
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
        # per world, in blocks of newton_euler.LANES (mjrotor.envs.kernel's named structures)
        B, N, S = self.B, self.N, ne.QUAT_STATE + self.N
        nb, self._nominal_row = ne.n_blocks(B), parameter_row(af)
        prm = ne.to_blocks(self._nominal_row[None]).repeat(nb, 0)
        self.worlds = kernel.Worlds(np.zeros((nb, S * ne.LANES)), np.zeros((nb, N * ne.LANES)),
                                    np.zeros((nb, ne.DRIVE * ne.LANES)), prm, B)
        R = kernel.report_size(N)
        self.episodes = kernel.Episodes(
            np.zeros(B, dtype=np.uint64), np.full(B, -1, dtype=np.int64), np.zeros(B, dtype=np.int64), np.zeros(B),
            np.zeros((B, self.obs_size), dtype=np.float32), np.zeros(B), np.zeros(B, dtype=bool),
            np.zeros(B, dtype=bool), np.zeros(B), np.zeros((B, R)), np.zeros(B, dtype=bool),
            np.zeros((B, self.obs_size), dtype=np.float32), np.zeros(B), np.zeros(B, dtype=np.int64), np.zeros((B, R)))
        self.task_state = self.task.allocate(B)
        self._tasks = self.task.arrays(self.task_state, B)
        self.last_action = np.zeros((B, self.action_size))
        self._rotor_code = {"none": kernel.ROTOR_NONE, "omega": kernel.ROTOR_OMEGA,
                            "omega2": kernel.ROTOR_OMEGA2}[self.rotor_state]
        mode = {"rotors": kernel.MODE_ROTORS, "ctbr": kernel.MODE_CTBR, "cta": kernel.MODE_SCORE}[action]
        self.config = kernel.Config(mode, self.rates.ticks, self.rates.substeps, self.dt, self.rk4, self._rotor_code,
                                    self.task.task_id, self.rates.action_hz, self.max_steps, bool(autoreset),
                                    self.thrust_max, self.rate_limit, self.omega_max, self.omega2_max, self.ctl)
        self.draws = kernel.Draws(self._nominal_row, self._unit_gamma(), self.hover_omega.copy(),
                                  self.randomization.table(kernel.RANDOMIZED), self.start_spread, HOME.copy())
        self._kernel = kernel.step_worlds_serial if B == 1 else kernel.step_worlds
        chunks = 1 if B == 1 else min(nb, max(1, jit.threads()))  # one run of blocks per thread
        self._scratch = kernel.scratch(chunks, S, N)
        self._chunks = chunks

    def _unit_gamma(self) -> np.ndarray:
        """Per rotor a_i, xi_i x a_i and P_i a_i: Gamma_B's column is b (a; xi x a) + d (0; P a) (eq. 16)."""
        af = self.airframe
        axes = np.asarray(af.axes, dtype=float)
        return np.ascontiguousarray(np.concatenate(
            [axes, np.cross(af.positions, axes), np.asarray(af.spins, dtype=float)[:, None] * axes], axis=1))

    # --- the worlds as rows (copies; the blocks are the kernel's) ------------------------------
    @property
    def y(self) -> np.ndarray:
        """States (B, 13 + N): position, quaternion (w x y z), velocity (E-frame), body rates, rotors."""
        return ne.from_blocks(self.worlds.y, self.B)

    @property
    def cmd(self) -> np.ndarray:
        """The rotors' commands Omega_c (B, N) of the last control tick."""
        return ne.from_blocks(self.worlds.cmd, self.B)

    @property
    def wind(self) -> np.ndarray:
        """The worlds' wind (B, 3), m/s, E-frame."""
        return ne.from_blocks(self.worlds.drive, self.B)[:, ne.D_WIND : ne.D_WIND + 3]

    @property
    def prm(self) -> np.ndarray:
        """The worlds' parameter rows (B, P) (:func:`mjrotor.physics.analytic.parameter_row`'s layout)."""
        return ne.from_blocks(self.worlds.prm, self.B)

    @property
    def steps(self) -> np.ndarray:
        return self.episodes.steps

    @property
    def returns(self) -> np.ndarray:
        return self.episodes.returns

    @property
    def obs(self) -> np.ndarray:
        return self.episodes.obs

    @property
    def reward(self) -> np.ndarray:
        return self.episodes.reward

    @property
    def terminated(self) -> np.ndarray:
        return self.episodes.terminated

    @property
    def truncated(self) -> np.ndarray:
        return self.episodes.truncated

    @property
    def position_error(self) -> np.ndarray:
        return self.episodes.position_error

    @property
    def params(self) -> dict[str, np.ndarray]:
        """Each world's parameters of its current episode (views of the report rows)."""
        return self._report_of(self.episodes.report)

    def _report_of(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        N, at = self.N, kernel.REPORT_ROTORS
        return {"mass": rows[:, kernel.REPORT_MASS], "inertia": rows[:, kernel.REPORT_INERTIA : at],
                "b": rows[:, at : at + N], "d": rows[:, at + N : at + 2 * N],
                "motor_time_constant_scale": rows[:, at + 2 * N : at + 3 * N], "wind": rows[:, at + 3 * N :]}

    # --- episodes -------------------------------------------------------------------------------
    def seed(self, seed: int | None) -> None:
        """World i's key becomes seed + i (a fresh random seed when None); episodes count from 0."""
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputError(f"seed: expected a whole number >= 0, got {seed!r}")
        self.episodes.keys[:] = (np.uint64(seed) + np.arange(self.B, dtype=np.uint64)).astype(np.uint64)
        self.episodes.number[:] = -1

    def reset_worlds(self, idx: np.ndarray) -> None:
        """Start the next episode of the worlds ``idx``: parameters, start state, task
        (:func:`mjrotor.envs.kernel.reset_world`, the draws the vector environment's autoreset makes)."""
        idx = np.asarray(idx, dtype=np.int64)
        if idx.size:
            kernel.reset_worlds(idx, self.config, self.worlds, self.episodes, self._tasks, self.draws)
            self.last_action[idx] = 0.0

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
        ``reward``, ``terminated``, ``truncated``, ``position_error`` and ``returns`` (and, with
        ``autoreset``, starts the next episode of each world whose episode ended: ``episodes.done``)."""
        a = np.ascontiguousarray(a, dtype=float)
        if self.config.mode == kernel.MODE_SCORE:  # cta: the attitude loop in numpy, tick by tick
            w = self.worlds
            for _ in range(self.rates.ticks):
                cmd = np.clip(self.rotor_commands(a), 0.0, self.omega2_max)
                w.cmd[:] = ne.to_blocks(cmd)
                ne.advance_blocks(w.y, w.cmd, w.drive, w.prm, self.dt, self.rates.substeps, self.rk4, self._chunks,
                                  self.B)
            self.episodes.steps[:] += 1
        self._kernel(a, self.config, self.worlds, self.episodes, self._tasks, self.draws, self._scratch)
        self.last_action = a

    def observe(self, idx: np.ndarray | None = None) -> np.ndarray:
        """The observation rows of the worlds ``idx`` (all when None) written into ``obs`` (B, 18 + N):
        position error (reference - position, 3), velocity error (3), R row-major (9), body rates
        (3), rotor speeds / w_max (N); float32. Returns ``obs``."""
        idx = np.arange(self.B) if idx is None else np.asarray(idx, dtype=np.int64)
        kernel.observe_worlds(idx, self.config, self.worlds, self.episodes, self._tasks)
        return self.obs

    def report(self) -> dict[str, np.ndarray]:
        """Each world's parameters of its current episode (copies)."""
        return {k: v.copy() for k, v in self.params.items()}

    def final_report(self) -> dict[str, np.ndarray]:
        """The parameters of the episodes that ended in the last step (rows where ``episodes.done``;
        the others: the current episode's)."""
        done = self.episodes.done[:, None]
        return {k: v.copy() for k, v in self._report_of(np.where(done, self.episodes.final_report,
                                                                  self.episodes.report)).items()}
