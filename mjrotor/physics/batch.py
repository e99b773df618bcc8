"""Many vehicles at once: B simulations stepped together through ``mujoco.batch.Batch``.

States and commands are arrays shaped (B, ...); nothing loops over vehicles in Python. The
vehicles of one batch share a rotor count (one MJCF layout) and may differ in every
parameter the model holds (mass, inertia, rotor positions, b, d, w_max, time constants):
give one airframe per vehicle and each simulation runs on its own compiled model.

Per physics step the same terms are applied as in :class:`mjrotor.sim.Simulator`
(gyroscopic torque of eq. 10, disturbance, body drag) — vectorised over B — so a batch gives
the same trajectories as B single runs. A closed-loop policy is called once per control period
with a batched :class:`~mjrotor.state.VehicleState` and returns Omega (B, N). Steps run on
``nthread`` threads (0: every core).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from ..model.airframe import Airframe
from ..model.cas import cas_columns
from ..model.mjcf import build_model
from ..util.errors import InputError, SimulationError
from .commands import HeldCommands, Policy
from .disturbance import Disturbance
from .simulator import BAD_WARNINGS, Bounds, steps_for
from .state import VehicleState
from .trajectory import Trajectory

S = mujoco.mjtState
CHECK_EVERY = 200  # physics steps between divergence checks


@dataclass
class BatchTrajectory:
    """Recorded states of B vehicles: arrays (B, T, ...) and each vehicle's commands."""

    time: np.ndarray  # (T,)
    qpos: np.ndarray  # (B, T, 7)
    qvel: np.ndarray  # (B, T, 6)
    omega2: np.ndarray  # (B, T, N) actual (lagged)
    omega2_cmd: np.ndarray  # (B, T, N)
    disturbance: np.ndarray  # (B, T, 6)
    gammas: np.ndarray  # (B, 6, N)
    meta: dict

    @property
    def n_vehicles(self) -> int:
        return int(self.qpos.shape[0])

    def vehicle(self, i: int) -> Trajectory:
        """Vehicle i's trajectory, as a single run would have returned it."""
        info = dict(self.meta)
        info["vehicle"] = i
        return Trajectory.from_arrays(
            self.gammas[i],
            self.time,
            self.qpos[i, :, :3],
            self.qpos[i, :, 3:7],
            self.qvel[i, :, :3],
            self.qvel[i, :, 3:6],
            self.omega2[i],
            self.omega2_cmd[i],
            self.disturbance[i],
            info,
        )


class GroupedPolicy:
    """One batched policy from several: policy g drives the vehicles ``groups[g]`` (index arrays).

    For a batch of different airframes, each flown by its own controller (gains derived from
    its own mass and inertia). The loop runs over the groups, not the vehicles; vehicles that
    share an airframe share one call."""

    def __init__(self, policies: Sequence, groups: Sequence[Sequence[int]], n_vehicles: int, n_rotors: int) -> None:
        periods = {float(p.period) for p in policies}
        if len(periods) != 1:
            raise InputError(f"grouped policies must share a control period, got {sorted(periods)}")
        self.period = periods.pop()
        self.policies = list(policies)
        self.groups = [np.asarray(g, dtype=int) for g in groups]
        self.shape = (n_vehicles, n_rotors)

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        out = np.empty(self.shape)
        for policy, idx in zip(self.policies, self.groups, strict=True):
            if len(idx) == 1:  # one vehicle: its policy's unbatched (fast) path
                i = int(idx[0])
                one = VehicleState(
                    state.position[i],
                    state.quaternion[i],
                    state.velocity[i],
                    state.omega_body[i],
                    state.rotor_omega2[i],
                    state.time,
                )
                out[i] = policy(t, one)
                continue
            sub = VehicleState(
                state.position[idx],
                state.quaternion[idx],
                state.velocity[idx],
                state.omega_body[idx],
                state.rotor_omega2[idx],
                state.time,
            )
            out[idx] = policy(t, sub)
        return out


class BatchSimulator:
    """B vehicles of one rotor count in one ``mujoco.batch.Batch``."""

    def __init__(
        self,
        airframes: Airframe | Sequence[Airframe],
        n_vehicles: int | None = None,
        *,
        integrator: str | None = None,
        timestep: float | None = None,
        gyroscopic: bool = True,
        nthread: int = 0,
        bounds: Bounds | None = None,
    ) -> None:
        if isinstance(airframes, Airframe):
            if not n_vehicles or n_vehicles < 1:
                raise InputError("give the number of vehicles for a batch of one airframe")
            self.airframes = [airframes] * n_vehicles
            distinct = [airframes]
        else:
            self.airframes = list(airframes)
            if not self.airframes:
                raise InputError("a batch needs at least one airframe")
            if n_vehicles is not None and n_vehicles != len(self.airframes):
                raise InputError(f"{len(self.airframes)} airframes given for {n_vehicles} vehicles")
            distinct = list({id(a): a for a in self.airframes}.values())
        first = self.airframes[0]
        n_rotors = {a.n_rotors for a in self.airframes}
        if len(n_rotors) != 1:
            raise InputError(f"vehicles of one batch must share a rotor count, got {sorted(n_rotors)}")
        self.n_rotors = first.n_rotors
        self.B = len(self.airframes)
        self.integrator = (integrator or first.simulation.integrator).lower()
        models = {id(a): build_model(a, integrator=self.integrator, timestep=timestep) for a in distinct}
        self.model = models[id(first)]
        self.dt = float(self.model.opt.timestep)
        sizes = {(m.nq, m.nv, m.nu, m.na, m.nbody, m.ngeom, m.nsite) for m in models.values()}
        if len(sizes) != 1:
            raise InputError(
                "vehicles of one batch must give MuJoCo the same model layout (same rotor count, "
                "and motor lag on all or none)"
            )
        if {float(m.opt.timestep) for m in models.values()} != {self.dt}:
            raise InputError("vehicles of one batch must share a timestep")
        self.batch = mjbatch.Batch(self.model, self.B, nthread=nthread)
        if len(models) > 1:
            self.batch.set_models([models[id(a)] for a in self.airframes])
        self.bounds = bounds or Bounds()
        self.has_lag = self.model.na > 0
        stack = np.stack
        self.omega2_max = stack([a.omega_max**2 for a in self.airframes])  # (B, N)
        self.gammas = stack([cas_columns(a.positions, a.axes, a.spins, a.b, a.d) for a in self.airframes])
        coef = stack([a.rotor_inertias * -a.spins for a in self.airframes])  # (B, N) J_i s_i
        axes = stack([a.axes for a in self.airframes])  # (B, N, 3)
        self.gyro_matrix = np.swapaxes(axes * coef[:, :, None], 1, 2).copy()  # (B, 3, N)
        self.gyroscopic = bool(gyroscopic and np.any(coef))
        self.flat_gyro = self.gyroscopic and not np.any(self.gyro_matrix[:, :2])
        drags = [a.drag for a in self.airframes]
        self.drag_active = any(d.active for d in drags)
        self.drag_linear = stack([d.linear for d in drags])
        self.drag_angular = stack([d.angular for d in drags])
        b = self.batch
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self.act = b.bind("act") if self.has_lag else None
        self.qfrc = b.bind("qfrc_applied")
        self.time_view = b.bind("time")

    # ------------------------------------------------------------------------------------------
    def set_state(self, state: VehicleState) -> None:
        B = self.B
        self.batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        self.qpos[:, :3] = np.broadcast_to(state.position, (B, 3))
        q = np.broadcast_to(state.quaternion, (B, 4))
        self.qpos[:, 3:7] = q / np.linalg.norm(q, axis=1, keepdims=True)
        self.qvel[:, :3] = np.broadcast_to(state.velocity, (B, 3))
        self.qvel[:, 3:6] = np.broadcast_to(state.omega_body, (B, 3))
        if self.has_lag:
            self.act[:] = np.clip(np.broadcast_to(state.rotor_omega2, (B, self.n_rotors)), 0.0, self.omega2_max)
        self.time_view[:] = state.time
        self.qfrc[:] = 0.0
        self.ctrl[:] = 0.0

    def get_state(self) -> VehicleState:
        omega2 = self.act.copy() if self.has_lag else np.clip(self.ctrl, 0.0, self.omega2_max)
        return VehicleState(
            self.qpos[:, :3].copy(),
            self.qpos[:, 3:7].copy(),
            self.qvel[:, :3].copy(),
            self.qvel[:, 3:6].copy(),
            omega2,
            float(self.time_view[0]),
        )

    def _apply_step_forces(self, dist_row: np.ndarray | None) -> None:
        """qfrc_applied for the coming step: disturbance + gyroscopic torque (10) + drag."""
        qfrc, qvel = self.qfrc, self.qvel
        if dist_row is not None:
            qfrc[:] = dist_row
        elif self.drag_active:
            qfrc[:] = 0.0
        rotor_w = np.sqrt(self.act if self.has_lag else self.ctrl)
        if self.flat_gyro:
            H = np.einsum("bn,bn->b", self.gyro_matrix[:, 2], rotor_w)
            if dist_row is not None or self.drag_active:
                qfrc[:, 3] -= qvel[:, 4] * H
                qfrc[:, 4] += qvel[:, 3] * H
            else:
                qfrc[:, 3] = -qvel[:, 4] * H
                qfrc[:, 4] = qvel[:, 3] * H
        elif self.gyroscopic:
            h = np.einsum("bkn,bn->bk", self.gyro_matrix, rotor_w)
            if dist_row is None and not self.drag_active:
                qfrc[:, 3:6] = 0.0
            qfrc[:, 3:6] -= np.cross(qvel[:, 3:6], h)
        if self.drag_active:
            from ..util.rotations import quat_to_matrix

            R = quat_to_matrix(self.qpos[:, 3:7])
            v_body = np.einsum("bji,bj->bi", R, self.qvel[:, :3])
            qfrc[:, :3] -= np.einsum("bij,bj->bi", R, self.drag_linear * v_body)
            qfrc[:, 3:6] -= self.drag_angular * qvel[:, 3:6]

    def run(
        self,
        commands: HeldCommands | Policy | np.ndarray,
        duration: float,
        initial: VehicleState | None = None,
        disturbance: Disturbance | None = None,
        record_every: int | None = 1,
        meta: dict | None = None,
    ) -> BatchTrajectory:
        """Fly every vehicle ``duration`` seconds. ``commands``: a batched policy
        (``policy(t, state) -> (B, N)`` every ``policy.period``), :class:`HeldCommands` shared by
        all, or per-vehicle per-step commands (B, n_steps, N). ``record_every=None`` keeps only
        the first and last states (for long fleet runs)."""
        n_steps = steps_for(duration, self.dt)
        B, N = self.B, self.n_rotors
        initial = initial or VehicleState.at_rest(N)
        self.set_state(initial)
        t0 = float(initial.time)
        dist = None
        if disturbance is not None and not disturbance.is_zero:
            dist = disturbance.sample(t0 + np.arange(n_steps) * self.dt)  # (n_steps, 6), shared
        policy = None
        if isinstance(commands, HeldCommands):
            per_step = np.broadcast_to(commands.per_step(n_steps, self.dt)[None], (B, n_steps, N))
            k = n_steps
        elif isinstance(commands, np.ndarray):
            per_step = np.broadcast_to(commands, (B, n_steps, N))
            k = n_steps
        else:
            policy = commands
            k = int(round(policy.period / self.dt))
            if k < 1 or abs(k * self.dt - policy.period) > 1e-9 * max(policy.period, 1.0):
                raise InputError(f"control period {policy.period} s must be a whole number of steps ({self.dt} s)")
            per_step = np.empty((B, n_steps, N))
        per_step_cmd = per_step if policy is None else per_step
        every = record_every
        keep = list(range(0, n_steps + 1, every)) if every else [0]
        if keep[-1] != n_steps:
            keep.append(n_steps)
        keep_set = {i: j for j, i in enumerate(keep)}
        rec = np.empty((len(keep), B, 7 + 6 + N))
        self._record(rec[0])
        step_forces = self.gyroscopic or self.drag_active or dist is not None
        times = np.empty(len(keep))
        times[0] = float(self.time_view[0])
        chunk = k if policy is not None else min(200, n_steps)
        checked = 0  # divergence is checked every ~200 steps (and at the end), not every control tick
        for start in range(0, n_steps, chunk):
            stop = min(start + chunk, n_steps)
            if policy is not None:
                cmd = np.asarray(policy(float(self.time_view[0]), self.get_state()), dtype=float)
                if cmd.shape != (B, N):
                    raise InputError(f"policy returned shape {cmd.shape}, expected ({B}, {N})")
                if not np.isfinite(cmd).all():
                    raise SimulationError(
                        f"the controller returned a non-finite rotor command at t = {self.time_view[0]:.6g} s"
                    )
                np.minimum(np.maximum(cmd, 0.0), self.omega2_max, out=cmd)
                per_step_cmd[:, start:stop] = cmd[:, None]
                self.ctrl[:] = cmd
            whole_tick = (
                policy is not None and not step_forces and not any(start < j < stop for j in keep_set)
            )  # nothing to do between the steps of this tick: one call steps them all
            for i in [stop - 1] if whole_tick else range(start, stop):
                if policy is None:
                    self.ctrl[:] = np.minimum(np.maximum(per_step_cmd[:, i], 0.0), self.omega2_max)
                if step_forces:
                    self._apply_step_forces(None if dist is None else dist[i])
                self._step(stop - start if whole_tick else 1, t0, i + 1)
                j = keep_set.get(i + 1)
                if j is not None:
                    self._record(rec[j])
                    times[j] = float(self.time_view[0])
            if stop - checked >= CHECK_EVERY or stop == n_steps:
                self._check(rec, keep, stop, t0)
                checked = stop
        time = times
        rec = np.ascontiguousarray(np.swapaxes(rec, 0, 1))  # (B, T, ...)
        cmd_idx = np.minimum(np.array(keep), n_steps - 1)
        omega2_cmd = np.minimum(np.maximum(per_step_cmd[:, cmd_idx], 0.0), self.omega2_max[:, None])
        omega2 = rec[:, :, 13:] if self.has_lag else omega2_cmd
        d_rec = np.zeros((B, len(keep), 6)) if dist is None else np.broadcast_to(dist[cmd_idx][None], (B, len(keep), 6))
        info = {
            "integrator": self.integrator,
            "timestep": self.dt,
            "n_steps": n_steps,
            "n_vehicles": B,
            "record_every": every or n_steps,
            "gyroscopic": self.gyroscopic,
        }
        info.update(meta or {})
        return BatchTrajectory(
            time, rec[:, :, :7], rec[:, :, 7:13], omega2, omega2_cmd, np.array(d_rec), self.gammas, info
        )

    def _step(self, nstep: int, t0: float, upto: int) -> None:
        try:
            self.batch.step(nstep=nstep)
        except mjbatch.SimulationError as exc:
            raise SimulationError(f"MuJoCo failed by t = {t0 + upto * self.dt:.6g} s: {exc}") from None

    def _record(self, row: np.ndarray) -> None:
        row[:, :7] = self.qpos
        row[:, 7:13] = self.qvel
        if self.has_lag:
            row[:, 13:] = self.act

    def _check(self, rec: np.ndarray, keep: list[int], stop: int, t0: float) -> None:
        # warning rows: (nsim, mjNWARNING, [lastinfo, number])
        warned = [w for w in BAD_WARNINGS if np.any(self.batch.warning[:, int(w), 1] > 0)]
        qpos, qvel = self.qpos, self.qvel
        finite = np.all(np.isfinite(qpos), axis=1) & np.all(np.isfinite(qvel), axis=1)
        b = self.bounds
        with np.errstate(invalid="ignore"):
            inside = (
                (np.abs(qpos[:, :3]).max(axis=1) <= b.position_m)
                & (np.linalg.norm(qvel[:, :3], axis=1) <= b.speed_m_s)
                & (np.linalg.norm(qvel[:, 3:], axis=1) <= b.rate_rad_s)
            )
        bad = ~(finite & inside)
        if bad.any() or warned:
            i = int(np.argmax(bad)) if bad.any() else 0
            t = t0 + stop * self.dt
            why = (
                "non-finite state" if not finite[i] else "left the bounding box" if not inside[i] else "MuJoCo warning"
            )
            raise SimulationError(
                f"vehicle {i} of the batch diverged by t = {t:.6g} s: {why}; position {qpos[i, :3].tolist()} m, "
                f"velocity {qvel[i, :3].tolist()} m/s, omega^B {qvel[i, 3:].tolist()} rad/s",
                time=t,
                state={"vehicle": i, "position": qpos[i, :3].tolist()},
            )


def memory_per_vehicle_bytes(sim: BatchSimulator, n_samples: int) -> dict:
    """State row, per-simulation model share and recording buffer, in bytes per vehicle."""
    state = sim.batch.state.nbytes / sim.B
    record = n_samples * (7 + 6 + sim.n_rotors) * 8
    return {
        "state_row": int(state),
        "recording": int(record),
        "model": int(sim.model.nbuffer) if sim.batch.models else int(math.ceil(sim.model.nbuffer / sim.B)),
    }
