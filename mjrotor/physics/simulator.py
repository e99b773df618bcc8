"""Headless MuJoCo simulation of an airframe.

:class:`Simulator` builds the model of an :class:`~mjrotor.airframe.Airframe` (MJCF actuators
= CAS columns, motor lag as ``dyntype="filter"`` on w^2) and steps it at the airframe's
timestep (RK4 by default). On top of MuJoCo's own dynamics it applies, as a generalised force
held over each step (``qfrc_applied``; for the free joint the linear part is in the E-frame and
the angular part in the B-frame):

* the rotors' gyroscopic torque, eq. (10) generalised to any axis:
  tau = -omega^B x sum_i J_i s_i w_i a_i with s_i = -P_i the spin about the rotor axis;
* the disturbance vector d of eq. (9) (see :mod:`mjrotor.disturbance`);
* optional linear body drag, F = -c v^B, T = -k omega^B (body frame).

When none of these depends on the state (no rotor inertia, no drag) and the commands are known
in advance, a run is one call of ``mujoco.rollout`` (C speed). Otherwise a Python loop steps
without per-step allocation. A run that diverges raises :class:`~mjrotor.errors.SimulationError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from ..model.airframe import Airframe
from ..model.cas import cas_matrix
from ..model.mjcf import build_model
from ..util.errors import InputError, SimulationError
from ..util.rotations import quat_to_euler
from .commands import HeldCommands, Policy
from .disturbance import NO_DISTURBANCE, Disturbance
from .state import VehicleState
from .trajectory import Trajectory

STATE_SPEC = (
    mujoco.mjtState.mjSTATE_TIME
    | mujoco.mjtState.mjSTATE_QPOS
    | mujoco.mjtState.mjSTATE_QVEL
    | (mujoco.mjtState.mjSTATE_ACT)
)
CONTROL_SPEC = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED
BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)


@dataclass(frozen=True)
class Bounds:
    """The box a run must stay in; leaving it stops the run."""

    position_m: float = 1.0e4
    speed_m_s: float = 1.0e3
    rate_rad_s: float = 1.0e4


def steps_for(duration: float, dt: float) -> int:
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration!r}")
    n = int(round(duration / dt))
    if n < 1:
        raise InputError(f"duration {duration} s is shorter than one step ({dt} s)")
    return n


class Simulator:
    """One airframe in MuJoCo. Reusable: each :meth:`run` starts from the state it is given."""

    def __init__(
        self,
        airframe: Airframe,
        *,
        integrator: str | None = None,
        timestep: float | None = None,
        gyroscopic: bool = True,
        drag: bool = True,
        bounds: Bounds | None = None,
    ) -> None:
        self.airframe = airframe
        self.integrator = (integrator or airframe.simulation.integrator).lower()
        self.model = build_model(airframe, integrator=self.integrator, timestep=timestep)
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        self.gamma = cas_matrix(airframe)
        self.bounds = bounds or Bounds()
        self.n_rotors = airframe.n_rotors
        self.has_lag = self.model.na > 0
        self.omega2_max = airframe.omega_max**2
        # gyroscopic coefficients: h = sum_i J_i s_i w_i a_i = gyro_matrix @ w  (3 x N), s_i = -P_i
        coef = airframe.rotor_inertias * -airframe.spins
        self.gyro_matrix = (airframe.axes * coef[:, None]).T.copy()
        self.gyroscopic = bool(gyroscopic and np.any(coef))
        self.drag = airframe.drag if (drag and airframe.drag.active) else None
        self.nstate = mujoco.mj_stateSize(self.model, STATE_SPEC)
        self._progress: Callable[[int, int], None] | None = None
        self._row = np.empty(self.nstate)

    # -- state in and out ---------------------------------------------------------------------
    def set_state(self, state: VehicleState) -> None:
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[:3] = state.position
        q = np.asarray(state.quaternion, dtype=float)
        d.qpos[3:7] = q / np.linalg.norm(q)
        d.qvel[:3] = state.velocity
        d.qvel[3:6] = state.omega_body
        if self.has_lag:
            d.act[:] = np.clip(state.rotor_omega2, 0.0, self.omega2_max)
        d.time = state.time

    def get_state(self) -> VehicleState:
        d = self.data
        omega2 = d.act.copy() if self.has_lag else np.clip(d.ctrl, 0.0, self.omega2_max)
        return VehicleState(
            d.qpos[:3].copy(), d.qpos[3:7].copy(), d.qvel[:3].copy(), d.qvel[3:6].copy(), omega2, float(d.time)
        )

    def accelerations(self, state: VehicleState, omega2: np.ndarray | None = None,
                      disturbance: np.ndarray | None = None) -> np.ndarray:
        """qacc (linear E-frame, angular B-frame) at ``state`` with every applied term of a step:
        rotor forces at the state's (lagged) rotor speeds, gyroscopic torque, drag, disturbance."""
        self.set_state(state)
        d = self.data
        d.ctrl[:] = state.rotor_omega2 if omega2 is None else omega2
        d.qfrc_applied[:] = 0.0 if disturbance is None else disturbance
        if self.gyroscopic:
            h = self.gyro_matrix @ np.sqrt(np.clip(state.rotor_omega2, 0.0, None))
            d.qfrc_applied[3:6] -= np.cross(d.qvel[3:6], h)
        if self.drag is not None:
            self._apply_drag(d.qfrc_applied)
        mujoco.mj_forward(self.model, d)
        return d.qacc.copy()

    # -- running ------------------------------------------------------------------------------
    @property
    def needs_step_loop(self) -> bool:
        """True when an applied force depends on the state (gyroscopic torque, body drag)."""
        return self.gyroscopic or self.drag is not None

    def run(
        self,
        commands: HeldCommands | Policy,
        duration: float,
        initial: VehicleState | None = None,
        disturbance: Disturbance | None = None,
        record_every: int = 1,
        meta: dict | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> Trajectory:
        """Fly ``duration`` seconds from ``initial`` (default: at rest 1 m up, rotors stopped).

        ``commands`` is open-loop :class:`HeldCommands` or a closed-loop policy called once per
        ``policy.period`` with the reported :class:`VehicleState`. Returns the trajectory
        sampled every ``record_every`` physics steps (first and last state included).
        ``progress(done, total)`` is called now and then with the steps flown (for long runs).
        """
        self._progress = progress
        n_steps = steps_for(duration, self.dt)
        if record_every < 1:
            raise InputError(f"record_every must be >= 1, got {record_every}")
        initial = initial or VehicleState.at_rest(self.n_rotors)
        if np.shape(initial.rotor_omega2) != (self.n_rotors,):
            raise InputError(f"initial rotor speeds must have {self.n_rotors} entries")
        disturbance = disturbance or NO_DISTURBANCE
        self.set_state(initial)
        step_times = initial.time + np.arange(n_steps) * self.dt
        dist = disturbance.sample(step_times) if not disturbance.is_zero else np.zeros((n_steps, 6))
        if isinstance(commands, HeldCommands):
            ctrl = np.clip(commands.per_step(n_steps, self.dt), 0.0, self.omega2_max)
            if ctrl.shape[1] != self.n_rotors:
                raise InputError(f"commands have {ctrl.shape[1]} columns, the airframe has {self.n_rotors} rotors")
            if self.needs_step_loop:
                states = self._loop(n_steps, ctrl, dist, None, 1)
            else:
                states = self._rollout(ctrl, dist)
        else:
            ctrl = np.empty((n_steps, self.n_rotors))
            k = self._steps_per_tick(commands.period)
            if not (self.needs_step_loop or np.any(dist)) and record_every % k == 0:
                states = self._ticks(n_steps, ctrl, commands, k)
            else:
                states = self._loop(n_steps, ctrl, dist, commands, k)
        traj = self.trajectory_from_states(states, ctrl, dist, record_every, meta)
        return traj

    def _steps_per_tick(self, period: float) -> int:
        k = int(round(period / self.dt))
        if k < 1 or abs(k * self.dt - period) > 1e-9 * max(period, 1.0):
            raise InputError(f"control period {period} s must be a whole number of physics steps ({self.dt} s)")
        return k

    def _initial_row(self) -> np.ndarray:
        row = np.empty(self.nstate)
        mujoco.mj_getState(self.model, self.data, row, STATE_SPEC)
        return row

    def _rollout(self, ctrl: np.ndarray, dist: np.ndarray) -> np.ndarray:
        m, d = self.model, self.data
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        init = np.empty(mujoco.mj_stateSize(m, full))
        mujoco.mj_getState(m, d, init, full)
        first = self._initial_row()  # before rollout: it uses self.data as scratch
        controls = np.concatenate([ctrl, dist], axis=1)[None]
        out, _ = rollout.rollout(m, d, init, controls, control_spec=CONTROL_SPEC)
        # FULLPHYSICS = time, qpos, qvel, act (+ history, plugin state: none here)
        states = np.concatenate([first[None], out[0][:, : self.nstate]], axis=0)
        mujoco.mj_setState(m, d, out[0][-1], full)
        self._check(states, ctrl, len(states) - 1)
        return states

    def _loop(self, n_steps: int, ctrl: np.ndarray, dist: np.ndarray, policy: Policy | None, k: int) -> np.ndarray:
        """Step one at a time, applying the state-dependent forces before each step.

        Written for speed: no allocation per step, the command is written only when it
        changes, and the checks run once per chunk of steps.
        """
        m, d = self.model, self.data
        states = np.empty((n_steps + 1, self.nstate))
        mujoco.mj_getState(m, d, states[0], STATE_SPEC)
        qfrc, qvel, act, d_ctrl = d.qfrc_applied, d.qvel, d.act, d.ctrl
        omega = np.empty(self.n_rotors)
        h = np.empty(3)
        gyro, drag = self.gyroscopic, self.drag
        G = self.gyro_matrix
        flat = gyro and not np.any(G[:2])
        gz = G[2].copy()
        rotor_source = act if self.has_lag else d_ctrl
        has_dist = bool(np.any(dist))
        reset = has_dist or drag is not None  # qfrc is rebuilt each step (else only gyro entries change)
        if policy is None:
            changes = np.ones(n_steps, dtype=bool)
            changes[1:] = np.any(ctrl[1:] != ctrl[:-1], axis=1)
        step, get_state, sqrt, dot = mujoco.mj_step, mujoco.mj_getState, np.sqrt, np.dot
        chunk = k if policy is not None else 200
        check_every = 200  # steps between divergence checks (a closed loop checks every ~200 steps, not every tick)
        checked = 0
        qfrc[:] = 0.0
        for start in range(0, n_steps, chunk):
            stop = min(start + chunk, n_steps)
            if policy is not None:
                cmd = self._policy_command(policy, d)
                ctrl[start:stop] = cmd
                d_ctrl[:] = cmd
            for i in range(start, stop):
                if policy is None and changes[i]:
                    d_ctrl[:] = ctrl[i]
                # qfrc starts each step from d (or 0) and the state-dependent terms are added; with
                # only the flat gyroscopic torque, its two entries are simply overwritten
                if has_dist:
                    qfrc[:] = dist[i]
                elif reset:
                    qfrc[:] = 0.0
                if flat:
                    # tau = -omega^B x (0, 0, H), H = sum_i J_i s_i w_i  (eq. 10)
                    H = float(dot(gz, sqrt(rotor_source, out=omega)))
                    if reset:
                        qfrc[3] -= qvel[4] * H
                        qfrc[4] += qvel[3] * H
                    else:
                        qfrc[3] = -qvel[4] * H
                        qfrc[4] = qvel[3] * H
                elif gyro:
                    if not reset:
                        qfrc[3:6] = 0.0
                    dot(G, sqrt(rotor_source, out=omega), out=h)
                    wx, wy, wz = qvel[3], qvel[4], qvel[5]
                    qfrc[3] -= wy * h[2] - wz * h[1]
                    qfrc[4] -= wz * h[0] - wx * h[2]
                    qfrc[5] -= wx * h[1] - wy * h[0]
                if drag is not None:
                    self._apply_drag(qfrc)
                step(m, d)
                get_state(m, d, states[i + 1], STATE_SPEC)
            if stop - checked >= check_every or stop == n_steps:
                self._check(states, ctrl, stop, checked)
                checked = stop
                if self._progress is not None:
                    self._progress(stop, n_steps)
        return states

    def _ticks(self, n_steps: int, ctrl: np.ndarray, policy: Policy, k: int) -> np.ndarray:
        """Closed loop with nothing applied per step: each control tick is one ``mj_step(nstep=k)``.

        Only the rows at the ticks (and the last) are written, which is all a trajectory
        recorded every multiple of k steps reads; the rest stay NaN."""
        m, d = self.model, self.data
        states = np.full((n_steps + 1, self.nstate), np.nan)
        mujoco.mj_getState(m, d, states[0], STATE_SPEC)
        for start in range(0, n_steps, k):
            stop = min(start + k, n_steps)
            cmd = self._policy_command(policy, d)
            ctrl[start:stop] = cmd
            d.ctrl[:] = cmd
            mujoco.mj_step(m, d, nstep=stop - start)
            mujoco.mj_getState(m, d, states[stop], STATE_SPEC)
            if stop % 200 < k or stop == n_steps:
                self._check(states[[start, stop]], ctrl, 1)
                if self._progress is not None:
                    self._progress(stop, n_steps)
        return states

    def _policy_command(self, policy: Policy, d: mujoco.MjData) -> np.ndarray:
        cmd = np.asarray(policy(float(d.time), self.get_state()), dtype=float)
        if cmd.shape != (self.n_rotors,):
            raise InputError(f"policy returned shape {cmd.shape}, expected ({self.n_rotors},)")
        if not np.isfinite(cmd).all():
            raise SimulationError(
                f"the controller returned a non-finite rotor command at t = {d.time:.6g} s: {cmd.tolist()}",
                time=float(d.time),
            )
        return np.minimum(np.maximum(cmd, 0.0), self.omega2_max)

    def _apply_drag(self, qfrc: np.ndarray) -> None:
        """Linear body drag F = -c v^B (applied in the E-frame), T = -k omega^B."""
        d, drag = self.data, self.drag
        R = _quat_R(d.qpos[3:7])
        qfrc[:3] -= R @ (drag.linear * (R.T @ d.qvel[:3]))
        qfrc[3:6] -= drag.angular * d.qvel[3:6]

    def _check(self, states: np.ndarray, ctrl: np.ndarray, upto: int, since: int = 0) -> None:
        """Stop with a clear error at a non-finite state, a MuJoCo warning, or out of bounds.

        Checks rows ``since`` .. ``upto`` (the ones written since the last check)."""
        d = self.data
        warned = [w for w in BAD_WARNINGS if d.warning[w].number > 0]
        block = states[since : upto + 1]
        time = block[:, 0]
        bad = ~np.all(np.isfinite(block), axis=1)
        reset = np.flatnonzero(np.diff(time) <= 0)  # MuJoCo resets the state after a bad acceleration
        pos = block[:, 1:4]
        vel = block[:, 8:11]
        rate = block[:, 11:14]
        b = self.bounds
        with np.errstate(invalid="ignore"):
            outside = (
                (np.abs(pos).max(axis=1) > b.position_m)
                | (np.linalg.norm(vel, axis=1) > b.speed_m_s)
                | (np.linalg.norm(rate, axis=1) > b.rate_rad_s)
            )
        if not (warned or bad.any() or reset.size or outside.any()):
            return
        candidates = []
        if bad.any():
            candidates.append((since + int(np.argmax(bad)), "the state became non-finite (NaN or inf)"))
        if reset.size:
            candidates.append((since + int(reset[0]) + 1, "MuJoCo reported a bad acceleration and reset the state"))
        if outside.any():
            candidates.append((since + int(np.argmax(outside)), f"the vehicle left the bounding box ({b})"))
        if warned and not candidates:
            name = ", ".join(mujoco.mjtWarning(w).name for w in warned)
            candidates.append((upto, f"MuJoCo warned {name}"))
        index, why = min(candidates)
        last_good = max(index - 1, 0)
        row = states[last_good]
        state = {
            "time": float(row[0]),
            "position": row[1:4].tolist(),
            "euler_deg": np.degrees(quat_to_euler(row[4:8])).tolist(),
            "velocity": row[8:11].tolist(),
            "omega_body": row[11:14].tolist(),
        }
        t_bad = float(self.data.time if index >= len(states) else states[index, 0])
        if not math.isfinite(t_bad) or (reset.size and index == since + int(reset[0]) + 1):
            t_bad = float(states[last_good, 0]) + self.dt
        r6 = lambda key, digits=6: np.round(state[key], digits).tolist()  # noqa: E731
        raise SimulationError(
            f"simulation diverged at t = {t_bad:.6g} s: {why}; last good state at t = {state['time']:.6g} s: "
            f"position {r6('position')} m, euler {r6('euler_deg', 3)} deg, "
            f"velocity {r6('velocity')} m/s, omega^B {r6('omega_body')} rad/s",
            time=t_bad,
            state=state,
        )

    def trajectory_from_states(
        self, states: np.ndarray, ctrl: np.ndarray, dist: np.ndarray, every: int = 1, meta: dict | None = None
    ) -> Trajectory:
        """The Trajectory of raw state rows (STATE_SPEC, initial row first) flown under per-step
        commands ``ctrl`` and disturbance ``dist``, sampled every ``every`` steps."""
        n = len(states)
        idx = np.arange(0, n, every)
        if idx[-1] != n - 1:
            idx = np.append(idx, n - 1)
        s = states[idx]
        na = self.model.na
        cmd_idx = np.minimum(idx, len(ctrl) - 1)
        omega2_cmd = ctrl[cmd_idx]
        omega2 = s[:, 14 : 14 + na] if na else omega2_cmd
        info = {
            "airframe": self.airframe.name,
            "integrator": self.integrator,
            "timestep": self.dt,
            "n_steps": n - 1,
            "record_every": every,
            "gyroscopic": self.gyroscopic,
        }
        info.update(meta or {})
        return Trajectory.from_arrays(
            self.gamma,
            s[:, 0],
            s[:, 1:4],
            s[:, 4:8],
            s[:, 8:11],
            s[:, 11:14],
            omega2,
            omega2_cmd,
            dist[cmd_idx],
            info,
        )


def _quat_R(q: np.ndarray) -> np.ndarray:
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, q)
    return R.reshape(3, 3)
