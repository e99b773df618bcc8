"""The MuJoCo engine: B vehicles, each in its own world, stepped together; one vehicle is B = 1.

Every vehicle's model is the airframe's MJCF (actuator gear = CAS column, ctrl = w^2) with the
force model's parameters in it (:mod:`mjrotor.physics.forcemodel`); mjrotor's physics callbacks
(:mod:`mjrotor.physics.native`) evaluate every state-dependent force at every integrator stage.
Steps run in C through ``mujoco.batch`` (``Batch.rollout``: the commands, the disturbance and the
wind of each step go in as per-step controls), in chunks: a control tick of a closed-loop policy,
or up to ``CHUNK_STEPS`` steps open loop. After each chunk the engine checks for divergence,
keeps the samples ``record_every`` asks for, hands the chunk to its observers (the streaming
cross-check) and reports progress. Memory is bounded by the chunk and the kept samples, not by the
length of the flight.

:class:`Simulator` (one airframe; states and trajectories without a vehicle axis) and
:class:`BatchSimulator` (B vehicles; a leading vehicle axis) are the two faces of it.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from ..model.airframe import Airframe, check_timestep_for_motors
from ..model.cas import cas_matrix
from ..model.mjcf import MOTOR_OFF, ROOT_JOINT, build_model
from ..types.commands import HeldCommands, Policy
from ..types.state import VehicleState
from ..util.errors import InputError, SimulationError
from . import forcemodel as fm
from .checks import Bounds, describe_state, diverged, first_bad, steps_for, steps_per_tick
from .disturbance import Disturbance
from .forcemodel import ALL_EFFECTS, Effects
from .native import Backend, install
from .wind import Wind, as_wind

STATE_SPEC = (
    mujoco.mjtState.mjSTATE_TIME
    | mujoco.mjtState.mjSTATE_QPOS
    | mujoco.mjtState.mjSTATE_QVEL
    | mujoco.mjtState.mjSTATE_ACT
)
CHUNK_STEPS = 1000  # open-loop steps per C call
CHECK_EVERY = 200  # physics steps between divergence checks (a closed loop's ticks are checked together)
BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)


@dataclass(frozen=True)
class StateLayout:
    """Where time, the vehicle's pose and velocity and the rotor states sit in a state row
    (``STATE_SPEC``), derived from the model with ``mj_stateSize``."""

    size: int
    time: int
    position: slice
    quaternion: slice
    velocity: slice
    omega_body: slice
    act: slice
    dof: int = 0  # the vehicle's first dof (qvel, qfrc_* index)

    @classmethod
    def of(cls, model: mujoco.MjModel, joint: str = ROOT_JOINT) -> StateLayout:
        S = mujoco.mjtState
        size = mujoco.mj_stateSize(model, STATE_SPEC)
        n_time = mujoco.mj_stateSize(model, S.mjSTATE_TIME)
        nq = mujoco.mj_stateSize(model, S.mjSTATE_QPOS)
        nv = mujoco.mj_stateSize(model, S.mjSTATE_QVEL)
        jid = model.joint(joint).id
        qadr, dadr = int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])
        q0, v0, a0 = n_time, n_time + nq, n_time + nq + nv
        return cls(
            size=size,
            time=0,
            position=slice(q0 + qadr, q0 + qadr + 3),
            quaternion=slice(q0 + qadr + 3, q0 + qadr + 7),
            velocity=slice(v0 + dadr, v0 + dadr + 3),
            omega_body=slice(v0 + dadr + 3, v0 + dadr + 6),
            act=slice(a0, size),
            dof=dadr,
        )


@dataclass
class Chunk:
    """Steps ``start`` .. ``start + k`` of a run, as the engine flew them (arrays (B, k, ...))."""

    start: int
    states: np.ndarray  # (B, k, layout.size) the state after each step
    omega2_cmd: np.ndarray  # (B, k, N) the command applied over each step
    disturbance: np.ndarray | None  # (k, 6) held over each step
    wind: np.ndarray | None  # (B, k, 3, 3) at each step's start, middle and end
    layout: StateLayout
    ncon: np.ndarray | None = None  # (B, k) contacts in each world after each step (a world with contacts)
    contact_force: np.ndarray | None = None  # (B, k, 6) constraint force on the vehicle's free joint
    #   (linear part world frame, angular part body frame) after each step: the contacts' total


class Observer(Protocol):
    """Sees every chunk of a run (e.g. the streaming cross-check). An observer whose ``stop``
    attribute is true after a chunk ends the run there (a crash: an outcome, not an error)."""

    def on_chunk(self, chunk: Chunk) -> None: ...


class MujocoEngine:
    """B vehicles of one rotor count and motor model, each in its own world.

    ``effects`` switches terms of the force model off (the older ``gyroscopic=`` / ``drag=``
    keywords too); ``ground`` is the height of a ground plane (ground effect and, with
    ``contacts`` (the default when there is a ground), MuJoCo's contacts with the vehicle's
    collision geometry), None for free air; with a ground and ``contacts=False`` the plane is
    drawn only, and a vehicle whose COG passes below it is a SimulationError;
    ``nthread`` the batch's threads (default: 1 for one vehicle, every core for more);
    ``per_data`` steps each vehicle's MjData from Python instead of in ``mujoco.batch`` (what the
    engine does when the force model runs as Python callbacks)."""

    def __init__(
        self,
        airframes: Airframe | Sequence[Airframe],
        n_vehicles: int | None = None,
        *,
        integrator: str | None = None,
        timestep: float | None = None,
        effects: Effects = ALL_EFFECTS,
        ground: float | None = None,
        contacts: bool | None = None,
        nthread: int | None = None,
        bounds: Bounds | None = None,
        batched: bool = True,
        gyroscopic: bool | None = None,
        drag: bool | None = None,
        per_data: bool = False,
    ) -> None:
        if gyroscopic is not None or drag is not None:  # the older keyword form of `effects`
            effects = Effects(
                gyroscopic=effects.gyroscopic if gyroscopic is None else gyroscopic,
                rotor_reaction=effects.rotor_reaction,
                rotor_aero=effects.rotor_aero,
                ground_effect=effects.ground_effect,
                body_drag=effects.body_drag if drag is None else drag,
            )
        if isinstance(airframes, Airframe):
            count = 1 if n_vehicles is None else n_vehicles
            if not (isinstance(count, int) and count >= 1):
                raise InputError(f"the number of vehicles must be a whole number >= 1, got {n_vehicles!r}")
            self.airframes = [airframes] * count
        else:
            self.airframes = list(airframes)
            if not self.airframes:
                raise InputError("a batch needs at least one airframe")
            if n_vehicles is not None and n_vehicles != len(self.airframes):
                raise InputError(f"{len(self.airframes)} airframes given for {n_vehicles} vehicles")
        first = self.airframes[0]
        rotor_counts = {a.n_rotors for a in self.airframes}
        if len(rotor_counts) != 1:
            raise InputError(f"vehicles of one batch must share a rotor count, got {sorted(rotor_counts)}")
        self.batched = batched
        self.B = len(self.airframes)
        self.n_rotors = first.n_rotors
        self.integrator = (integrator or first.simulation.integrator).lower()
        self.effects = effects
        self.ground = None if ground is None else float(ground)
        self.contacts = self.ground is not None and (contacts is None or bool(contacts))
        self.bounds = bounds or Bounds()
        self.backend: Backend = install()
        distinct = list({id(a): a for a in self.airframes}.values())
        self.forces = {id(a): fm.vehicle_forces(a, effects) for a in distinct}
        modes = {f.mode for f in self.forces.values()}
        if len(modes) != 1:
            raise InputError("vehicles of one batch must share a motor model (omega, omega2 or no lag)")
        self.mode = modes.pop()
        self.models = {id(a): self._compile(a, timestep) for a in distinct}
        self.model = self.models[id(first)]
        self.dt = float(self.model.opt.timestep)
        for a in distinct:
            why = check_timestep_for_motors(a.rotors, self.dt)
            if why is not None:
                raise InputError(f"{a.source}: {why}")
        layouts = {(m.nq, m.nv, m.nu, m.na, m.nuserdata, m.nnumericdata) for m in self.models.values()}
        if len(layouts) != 1:
            raise InputError("vehicles of one batch must give MuJoCo the same model layout (rotor count, motor lag)")
        if {float(m.opt.timestep) for m in self.models.values()} != {self.dt}:
            raise InputError("vehicles of one batch must share a timestep")
        self.layout = StateLayout.of(self.model)
        self.omega_max = np.stack([a.omega_max for a in self.airframes])  # (B, N)
        self.omega2_max = self.omega_max**2
        self.gammas = np.stack([cas_matrix(a) for a in self.airframes])  # (B, 6, N)
        per_vehicle = [self.models[id(a)] for a in self.airframes]
        if self.backend.batch_capable and not per_data:
            threads = (1 if self.B == 1 else 0) if nthread is None else nthread
            self._batch = mjbatch.Batch(self.model, self.B, nthread=threads)
            if len(self.models) > 1:
                self._batch.set_models(per_vehicle)
            self._datas: list[mujoco.MjData] | None = None
        else:
            self._batch = None
            self._datas = [mujoco.MjData(m) for m in per_vehicle]
        self._vehicle_models = per_vehicle
        self._state = np.zeros((self.B, self.layout.size))
        self._t_origin: float | None = None  # the time set_state started from (None: not yet set)
        self._steps_done = 0
        self._warned: np.ndarray = np.zeros(self.B, dtype=int)  # MuJoCo's bad-state warnings so far
        self._warning_vehicle: int | None = None
        self._pending: list[np.ndarray] = []  # states flown since the last divergence check
        self._pending_steps = 0
        self._checked = self._state.copy()  # the state before them
        self._record = (STATE_SPEC, "ncon", "qfrc_constraint") if self.contacts else (STATE_SPEC,)
        self._contacts: tuple[np.ndarray, np.ndarray] | None = None  # of the last chunk
        self._probes: list[tuple[mujoco.MjModel, mujoco.MjData, float]] | None = None  # for in_contact
        self.stopped_at: float | None = None  # the time an observer ended the last run (None: it ran to the end)

    # --- models --------------------------------------------------------------------------------
    def _compile(self, airframe: Airframe, timestep: float | None) -> mujoco.MjModel:
        forces = self.forces[id(airframe)]
        size = fm.block_size([forces])
        model = build_model(
            airframe, integrator=self.integrator, timestep=timestep, engine=(size, fm.userdata_size(1)),
            ground=self.ground, contacts=self.contacts,
        )
        jid = model.joint(ROOT_JOINT).id
        placement = fm.Placement(int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid]), 0, 1)
        model.numeric(fm.NUMERIC_NAME).data[:] = fm.parameter_block([forces], [placement], self.ground)
        return model

    # --- state in and out ----------------------------------------------------------------------
    def _rotor_act(self, omega2: np.ndarray) -> np.ndarray:
        omega2 = np.clip(omega2, 0.0, self.omega2_max)
        if self.mode == fm.MODE_OMEGA:
            return np.sqrt(omega2)
        return omega2

    def set_state(self, state: VehicleState) -> None:
        """Start every vehicle from ``state`` (one vehicle's, broadcast, or a batch's)."""
        s = state.batched(self.B) if state.n_vehicles is None else state
        if s.n_vehicles != self.B:
            raise InputError(f"the initial state holds {s.n_vehicles} vehicles, the engine {self.B}")
        if s.rotor_omega2.shape[-1] != self.n_rotors:
            raise InputError(f"initial rotor speeds must have {self.n_rotors} entries")
        q = np.asarray(s.quaternion, dtype=float)
        norm = np.linalg.norm(q, axis=1, keepdims=True)
        if not np.all(np.isfinite(q)) or np.any(norm == 0):
            raise InputError("the initial quaternion must be finite and non-zero")
        rows = np.zeros((self.B, self.layout.size))
        L = self.layout
        rows[:, L.time] = s.time
        rows[:, L.position] = s.position
        rows[:, L.quaternion] = q / norm
        rows[:, L.velocity] = s.velocity
        rows[:, L.omega_body] = s.omega_body
        if self.mode != fm.MODE_DIRECT:
            rows[:, L.act] = self._rotor_act(np.asarray(s.rotor_omega2, dtype=float))
        if not np.all(np.isfinite(rows)):
            raise InputError("the initial state must be finite")
        self._load(rows)
        self._state = rows
        self._t_origin = float(rows[0, L.time])  # step 0 of what step() flies next starts here
        self._steps_done = 0  # steps step() has flown since
        self._omega2_now = np.clip(np.asarray(s.rotor_omega2, dtype=float), 0.0, self.omega2_max)

    def _load(self, rows: np.ndarray) -> None:
        if self._batch is not None:
            b = self._batch
            b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
            nq, nv = self.model.nq, self.model.nv
            b.bind("time")[:] = rows[:, self.layout.time]
            b.bind("qpos")[:] = rows[:, 1 : 1 + nq]
            b.bind("qvel")[:] = rows[:, 1 + nq : 1 + nq + nv]
            if self.model.na:
                b.bind("act")[:] = rows[:, self.layout.act]
            for name in ("ctrl", "qfrc_applied", "userdata"):
                b.bind(name)[:] = 0.0
        else:
            assert self._datas is not None
            for m, d, row in zip(self._vehicle_models, self._datas, rows, strict=True):
                mujoco.mj_resetData(m, d)
                mujoco.mj_setState(m, d, row, STATE_SPEC)

    def state_of_rows(self, rows: np.ndarray, omega2: np.ndarray) -> VehicleState:
        """The (batched) VehicleState of state rows (B, size) with rotor speeds^2 ``omega2``."""
        L = self.layout
        return VehicleState(
            rows[:, L.position].copy(),
            rows[:, L.quaternion].copy(),
            rows[:, L.velocity].copy(),
            rows[:, L.omega_body].copy(),
            omega2,
            float(rows[0, L.time]),
        )

    def in_contact(self, states: np.ndarray) -> np.ndarray:
        """(B, k) whether at each state row (B, k, size) a collision geom of the vehicle touches
        another or is within one step's travel of it (:func:`near_contact`); all False without
        contacts. The engine's recorded ``ncon`` is that of a step's last evaluation (RK4's fourth
        stage), so a contact that acted only at an earlier stage of a step shows here, at a state
        the step starts or ends at. Only states within reach of the ground are looked at."""
        B, k = states.shape[:2]
        out = np.zeros((B, k), dtype=bool)
        if not self.contacts or self.ground is None:
            return out
        if self._probes is None:
            self._probes = [contact_probe(m) for m in self._vehicle_models]
        L = self.layout
        z = states[:, :, L.position.start + 2] - self.ground
        for b in range(B):
            m, d, reach = self._probes[b]
            travel = self.dt * (np.linalg.norm(states[b, :, L.velocity], axis=1)
                                + reach * np.linalg.norm(states[b, :, L.omega_body], axis=1))
            for j in np.flatnonzero(z[b] <= reach + travel):
                out[b, j] = near_contact(m, d, states[b, j], float(travel[j]))
        return out

    def rotor_omega2(self, rows: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """Squared rotor speeds of state rows (..., size); ``cmd`` for a model without lag."""
        act = rows[..., self.layout.act]
        if self.mode == fm.MODE_OMEGA:
            return np.maximum(act, 0.0) ** 2
        if self.mode == fm.MODE_OMEGA2_FILTER:
            return np.maximum(act, 0.0)
        return np.clip(cmd, 0.0, self.omega2_max[..., None, :] if cmd.ndim == 3 else self.omega2_max)

    def accelerations(
        self, state: VehicleState, omega2: np.ndarray | None = None, disturbance: np.ndarray | None = None
    ) -> np.ndarray:
        """qacc of the first vehicle's model (linear E-frame, angular B-frame) at one vehicle's
        ``state`` with every term of the force model, the rotors at the state's speeds and the
        command ``omega2`` (default: the state's), in still air."""
        m = self._vehicle_models[0]
        d = mujoco.MjData(m)
        L = self.layout
        row = np.zeros(L.size)
        row[L.time] = state.time
        row[L.position] = state.position
        q = np.asarray(state.quaternion, dtype=float)
        row[L.quaternion] = q / np.linalg.norm(q)
        row[L.velocity] = state.velocity
        row[L.omega_body] = state.omega_body
        if self.mode != fm.MODE_DIRECT:
            row[L.act] = self._rotor_act(np.asarray(state.rotor_omega2, dtype=float))[0]
        mujoco.mj_setState(m, d, row, STATE_SPEC)
        d.ctrl[:] = state.rotor_omega2 if omega2 is None else omega2
        if disturbance is not None:
            d.qfrc_applied[:] = disturbance
        mujoco.mj_forward(m, d)
        return d.qacc.copy()

    def get_state(self) -> VehicleState:
        """The current state (a batch's, or one vehicle's without the vehicle axis)."""
        state = self.state_of_rows(self._state, self._omega2_now.copy())
        return state if self.batched else state[0]

    # --- stepping ------------------------------------------------------------------------------
    def _advance(self, ctrl: np.ndarray, userdata: np.ndarray | None, qfrc: np.ndarray | None) -> np.ndarray:
        """Step every vehicle k times with per-step inputs (B, k, ...); the states after each step."""
        B, k, _ = ctrl.shape
        S = mujoco.mjtState
        if self._batch is not None:
            spec = S.mjSTATE_CTRL
            parts = [ctrl]
            if qfrc is not None:
                spec |= S.mjSTATE_QFRC_APPLIED
                parts.append(qfrc)
            if userdata is not None:
                spec |= S.mjSTATE_USERDATA
                parts.append(userdata)
            control = parts[0] if len(parts) == 1 else np.concatenate(parts, axis=2)
            try:
                out = self._batch.rollout(k, control, control_spec=int(spec), record=self._record)
            except mjbatch.SimulationError as exc:
                raise SimulationError(f"MuJoCo failed: {exc}") from None
            states = out[STATE_SPEC]
            if self.contacts:
                dof = self.layout.dof
                self._contacts = (out["ncon"], out["qfrc_constraint"][:, :, dof : dof + 6])
            warned = self._batch.warning[:, [int(w) for w in BAD_WARNINGS], 1].sum(axis=1)
            if np.any(warned > self._warned):
                self._warning_vehicle = int(np.argmax(warned > self._warned))
            self._warned = warned.copy()
            return states
        assert self._datas is not None
        states = np.empty((B, k, self.layout.size))
        ncon = np.zeros((B, k), dtype=np.int32)
        force = np.zeros((B, k, 6))
        dof = self.layout.dof
        for b, (m, d) in enumerate(zip(self._vehicle_models, self._datas, strict=True)):
            for j in range(k):
                d.ctrl[:] = ctrl[b, j]
                if qfrc is not None:
                    d.qfrc_applied[:] = qfrc[b, j]
                if userdata is not None:
                    d.userdata[:] = userdata[b, j]
                mujoco.mj_step(m, d)
                mujoco.mj_getState(m, d, states[b, j], STATE_SPEC)
                if self.contacts:
                    ncon[b, j] = d.ncon
                    force[b, j] = d.qfrc_constraint[dof : dof + 6]
            if any(d.warning[w].number for w in BAD_WARNINGS) and self._warning_vehicle is None:
                self._warning_vehicle = b
        if self.contacts:
            self._contacts = (ncon, force)
        return states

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
        wind: Wind | Sequence[float] | Sequence[Wind] | None = None,
        observers: Sequence[Observer] = (),
    ):
        """Fly every vehicle ``duration`` seconds from ``initial`` (default: at rest 1 m up, rotors
        stopped) and return the :class:`~mjrotor.trajectory.Trajectory`.

        ``commands``: open-loop :class:`HeldCommands` (shared), per-step commands (B or 1,
        n_steps, N) or (n_steps, N), or a closed-loop policy called once per ``policy.period``
        with the reported state (batched, or one vehicle's for a :class:`Simulator`) returning
        Omega. ``wind``: a :class:`~mjrotor.physics.wind.Wind`, a constant (wx, wy, wz), or one
        Wind per vehicle. ``record_every``: keep every k-th state (None: the first and the last).
        ``progress(done, total)`` is called after each chunk."""
        n_steps = steps_for(duration, self.dt)
        every = n_steps if record_every is None else record_every
        if not (isinstance(every, int) and every >= 1):
            raise InputError(f"record_every must be a whole number >= 1, got {record_every!r}")
        B, N = self.B, self.n_rotors
        self.set_state(initial or VehicleState.at_rest(N))
        t0 = float(self._state[0, self.layout.time])
        winds = self._winds(wind)
        dist_of = None if disturbance is None or disturbance.is_zero else disturbance
        policy, per_step, tick = None, None, CHUNK_STEPS
        if isinstance(commands, HeldCommands):
            held = commands
            per_step = None
        elif isinstance(commands, np.ndarray):
            arr = np.asarray(commands, dtype=float)
            if arr.ndim == 2:
                arr = arr[None]
            if arr.ndim != 3 or arr.shape[1] < n_steps or arr.shape[2] != N or arr.shape[0] not in (1, B):
                raise InputError(f"per-step commands must be (B, n_steps, {N}) with n_steps >= {n_steps}, "
                                 f"got {np.shape(commands)}")
            per_step, held = arr, None
        else:
            policy, held = commands, None
            tick = steps_per_tick(policy.period, self.dt)
        self._warned = np.zeros(B, dtype=int)
        self._warning_vehicle = None
        self.stopped_at = None
        self._pending = []
        self._pending_steps = 0
        self._checked = self._state.copy()
        keep = _Recorder(every, n_steps, self._state)
        step = 0
        while step < n_steps:
            k = min(tick, n_steps - step)
            if policy is not None:
                cmd = self._policy_command(policy)
                ctrl = np.broadcast_to(cmd[:, None, :], (B, k, N))
            elif held is not None:
                rows = held.per_step(step + k, self.dt, start=step)
                if rows.shape[1] != N:
                    raise InputError(f"commands have {rows.shape[1]} columns, the airframe has {N} rotors")
                ctrl = self.clamp(np.broadcast_to(rows[None], (B, k, N)), self.omega2_max[:, None, :])
            else:
                assert per_step is not None
                ctrl = np.broadcast_to(per_step[:, step : step + k], (B, k, N))
                ctrl = self.clamp(ctrl, self.omega2_max[:, None, :])
            ctrl = np.ascontiguousarray(ctrl, dtype=float)
            stage_wind, ud, dist, qf = self._step_inputs(t0, step, k, winds, dist_of)
            states = self._advance(ctrl, ud, qf)
            self._pending.append(states)
            self._pending_steps += k
            if self._pending_steps >= CHECK_EVERY or step + k == n_steps or self._warning_vehicle is not None:
                self._check_pending()
            omega2 = self.rotor_omega2(states, ctrl)
            ncon, force = self._contacts if self.contacts and self._contacts is not None else (None, None)
            chunk = Chunk(step, states, ctrl, dist, stage_wind, self.layout, ncon, force)
            for obs in observers:
                obs.on_chunk(chunk)
            stop = any(getattr(obs, "stop", False) for obs in observers)
            if stop:  # the run ends at the first step an observer named (stop_time), else with the chunk
                times = [getattr(obs, "stop_time", None) for obs in observers if getattr(obs, "stop", False)]
                at = min((t for t in times if t is not None), default=None)
                if at is not None:
                    k = int(np.searchsorted(states[0, :, self.layout.time], at - 0.5 * self.dt)) + 1
                    k = min(max(k, 1), states.shape[1])
                    states, ctrl, omega2 = states[:, :k], ctrl[:, :k], omega2[:, :k]
                    stage_wind = None if stage_wind is None else stage_wind[:, :k]
                    dist = None if dist is None else dist[:k]
                keep.n_steps = step + k
            keep.add(step, states, ctrl, stage_wind, dist)
            self._state = states[:, -1].copy()
            self._omega2_now = omega2[:, -1].copy()
            step += k
            if progress is not None:
                progress(step, n_steps)
            if stop:
                self._check_pending()
                self.stopped_at = float(self._state[0, self.layout.time])
                break
        info = {
            "airframe": self.airframes[0].name,
            "integrator": self.integrator,
            "timestep": self.dt,
            "n_steps": step,
            "record_every": every,
            "gyroscopic": bool(self.forces[id(self.airframes[0])].flags & fm.F_GYRO),
            "force_model": self.backend.kind,
            "n_vehicles": B,
            "ground": self.ground,
            "contacts": self.contacts,
        }
        info.update(meta or {})
        traj = keep.trajectory(self, info)
        return traj if self.batched else traj.vehicle(0)

    def _step_inputs(self, t0: float, step: int, k: int, winds: list[Wind] | None, disturbance: Disturbance | None):
        """The per-step inputs of steps ``step`` .. ``step + k`` of a run that started at ``t0``
        besides the commands (step j starts at t0 + j dt, computed so): the wind at each
        step's RK4 stage times (B, k, 3, 3) and the userdata rows that carry it (B, k, size), the
        disturbance held over each step (k, 6) and its qfrc_applied rows (B, k, 6); None where absent."""
        B = self.B
        stage_wind = ud = dist = qf = None
        if winds is not None:
            stage_wind = np.stack([w.stage_samples(t0 + step * self.dt, self.dt, k) for w in winds])
            stage_wind = np.broadcast_to(stage_wind, (B, k, 3, 3))
            ud = np.empty((B, k, fm.userdata_size(1)))
            ud[:, :, fm.USERDATA_T0] = t0 + (step + np.arange(k)) * self.dt
            ud[:, :, 1:] = stage_wind.reshape(B, k, 9)
        if disturbance is not None:
            dist = disturbance.sample(t0 + np.arange(step, step + k) * self.dt)
            qf = np.ascontiguousarray(np.broadcast_to(dist, (B, k, 6)))
        return stage_wind, ud, dist, qf

    def step(
        self,
        commands: np.ndarray,
        n_steps: int = 1,
        *,
        disturbance: Disturbance | None = None,
        wind: Wind | Sequence[float] | Sequence[Wind] | None = None,
        observers: Sequence[Observer] = (),
    ) -> np.ndarray:
        """Advance every vehicle ``n_steps`` physics steps from its current state (:meth:`set_state`,
        or where the last :meth:`step` left it) and return the states after each step, (B, n_steps,
        ``layout.size``) rows of ``STATE_SPEC`` (a :class:`Simulator`: (n_steps, size)).

        This is the engine driven tick by tick from outside, for a firmware in the loop or a logged
        flight replayed: ``commands`` are Omega = w^2 (clamped as :meth:`run` clamps them; below 0
        switches a motor on w off), held over the steps ((N,) or (B, N)) or one row per step
        ((n_steps, N) or (B, n_steps, N)). ``wind`` and ``disturbance`` are sampled at the engine's
        own time, as in :meth:`run`; ``observers`` (a :class:`~mjrotor.sensors.SensorSuite`, the
        streaming cross-check) see the steps as one :class:`Chunk`. A state that leaves the
        bounds is a SimulationError, as in :meth:`run`."""
        if not (isinstance(n_steps, int) and not isinstance(n_steps, bool) and n_steps >= 1):
            raise InputError(f"n_steps must be a whole number >= 1, got {n_steps!r}")
        if self._t_origin is None:
            raise InputError("set the engine's state first (set_state) before stepping it")
        B, N, k = self.B, self.n_rotors, n_steps
        cmd = np.asarray(commands, dtype=float)
        if cmd.shape == (N,) or cmd.shape == (B, N):
            cmd = np.broadcast_to(cmd.reshape(-1, 1, N), (B, k, N))
        elif cmd.shape == (k, N) or cmd.shape == (B, k, N):
            cmd = np.broadcast_to(cmd.reshape(-1, k, N), (B, k, N))
        else:
            raise InputError(f"commands must be (N,), (B, N), (n_steps, N) or (B, n_steps, N) with N = {N}, "
                             f"B = {B}, n_steps = {k}; got shape {np.shape(commands)}")
        if not np.isfinite(cmd).all():
            raise InputError("commands must be finite numbers (rad^2/s^2)")
        ctrl = np.ascontiguousarray(self.clamp(cmd, self.omega2_max[:, None, :]))
        dist_of = None if disturbance is None or disturbance.is_zero else disturbance
        first = self._steps_done
        stage_wind, ud, dist, qf = self._step_inputs(self._t_origin, first, k, self._winds(wind), dist_of)
        self._checked = self._state.copy()
        self._pending, self._pending_steps = [], 0
        states = self._advance(ctrl, ud, qf)
        self._check(states, self._checked)
        self._checked = states[:, -1].copy()
        omega2 = self.rotor_omega2(states, ctrl)
        if observers:
            ncon, force = self._contacts if self.contacts and self._contacts is not None else (None, None)
            chunk = Chunk(first, states, ctrl, dist, stage_wind, self.layout, ncon, force)
            for obs in observers:
                obs.on_chunk(chunk)
        self._state = states[:, -1].copy()
        self._omega2_now = omega2[:, -1].copy()
        self._steps_done += k
        return states if self.batched else states[0]

    def _winds(self, wind) -> list[Wind] | None:
        if wind is None:
            return None
        if isinstance(wind, (list, tuple)) and wind and isinstance(wind[0], Wind):
            if len(wind) != self.B:
                raise InputError(f"{len(wind)} winds given for {self.B} vehicles")
            return list(wind)
        w = as_wind(wind)
        return None if w is None else [w]

    def clamp(self, omega2: np.ndarray, omega2_max: np.ndarray) -> np.ndarray:
        """Commands within [0, w_max^2]; below 0 (``MOTOR_OFF``) a motor on w is switched off."""
        clipped = np.minimum(np.maximum(omega2, 0.0), omega2_max)
        if self.mode == fm.MODE_OMEGA:
            return np.where(omega2 < 0.0, MOTOR_OFF, clipped)
        return clipped

    def _policy_command(self, policy: Policy) -> np.ndarray:
        state = self.state_of_rows(self._state, self._omega2_now.copy())
        t = state.time
        raw = policy(t, state if self.batched else state[0])
        cmd = np.asarray(raw, dtype=float)
        expected = (self.B, self.n_rotors) if self.batched else (self.n_rotors,)
        if cmd.shape != expected:
            raise InputError(f"policy returned shape {cmd.shape}, expected {expected}")
        if not np.isfinite(cmd).all():
            self._check_pending()  # a state that went bad says so first
            raise SimulationError(
                f"the controller returned a non-finite rotor command at t = {t:.6g} s: {cmd.tolist()}", time=t
            )
        return self.clamp(cmd.reshape(self.B, self.n_rotors), self.omega2_max)

    def _check_pending(self) -> None:
        """Check the states flown since the last check (every CHECK_EVERY steps, and at the end)."""
        if not self._pending:
            return
        states = self._pending[0] if len(self._pending) == 1 else np.concatenate(self._pending, axis=1)
        before = self._checked
        self._pending, self._pending_steps = [], 0
        self._checked = states[:, -1].copy()
        self._check(states, before)

    def _check(self, states: np.ndarray, before: np.ndarray) -> None:
        L = self.layout
        found = first_bad(
            states[:, :, L.time], states[:, :, L.position], states[:, :, L.quaternion],
            states[:, :, L.velocity], states[:, :, L.omega_body], self.bounds,
        )
        time = states[:, :, L.time]
        reset = np.diff(np.concatenate([before[:, None, L.time], time], axis=1), axis=1) <= 0
        candidates = []
        if found is not None:
            candidates.append((found[1], found[0], found[2]))
        if reset.any():
            j = int(np.argmax(reset.any(axis=0)))
            why = "MuJoCo reported a bad acceleration and reset the state"
            candidates.append((j, int(np.argmax(reset[:, j])), why))
        if self.ground is not None and not self.contacts:
            below = states[:, :, L.position][:, :, 2] < self.ground
            if below.any():
                j = int(np.argmax(below.any(axis=0)))
                why = (f"the vehicle left through the ground (its COG below the ground plane at z = {self.ground:g} m) "
                       "with contacts off; a world with contacts (ground: true) stops it there")
                candidates.append((j, int(np.argmax(below[:, j])), why))
        if self._warning_vehicle is not None and not candidates:
            candidates.append((states.shape[1] - 1, self._warning_vehicle, "MuJoCo warned of a bad state"))
        if not candidates:
            return
        j, b, why = min(candidates)
        prev = before[b] if j == 0 else states[b, j - 1]
        last = describe_state(prev[L.time], prev[L.position], prev[L.quaternion], prev[L.velocity], prev[L.omega_body])
        raise diverged(why, last["time"] + self.dt, last, b if self.batched else None)


def contact_probe(model: mujoco.MjModel) -> tuple[mujoco.MjModel, mujoco.MjData, float]:
    """A scratch copy of ``model`` (its geom margins are set per state by :func:`near_contact`),
    its MjData, and the reach of the vehicle's collision geoms: the largest distance from the
    free body's origin to a point of one (m), plus a millimetre."""
    m = copy.copy(model)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    root = int(m.jnt_bodyid[m.joint(ROOT_JOINT).id]) if _has_joint(m, ROOT_JOINT) else 0
    origin = d.xpos[root]
    colliding = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
    mine = colliding & (m.geom_bodyid != 0)
    dist = np.linalg.norm(d.geom_xpos[mine] - origin, axis=1) + m.geom_rbound[mine]
    return m, d, float(dist.max(initial=0.0)) + 1e-3


def _has_joint(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0


def near_contact(model: mujoco.MjModel, data: mujoco.MjData, row: np.ndarray, margin: float) -> bool:
    """Whether two geoms touch or are within ``margin`` (m) of each other at the state row ``row``
    (STATE_SPEC): MuJoCo's collision detection with every geom's margin set to ``margin`` on a
    probe model (:func:`contact_probe`), the way MuJoCo reports a contact before it acts."""
    if model.geom_margin[0] != margin:
        model.geom_margin[:] = margin
    mujoco.mj_setState(model, data, row, STATE_SPEC)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    n = data.ncon
    return bool(n and np.any(data.contact.dist[:n] <= margin))


class _Recorder:
    """The samples a run keeps: the states after every ``every``-th step (with the first and the
    last), and the command, disturbance and wind of the step that starts at each sample. Only
    these are kept: memory grows with the kept samples, not with the steps flown."""

    def __init__(self, every: int, n_steps: int, first: np.ndarray) -> None:
        self.every, self.n_steps = every, n_steps
        self.rows: list[np.ndarray] = [first[:, None, :].copy()]  # (B, 1, size)
        self.steps: list[int] = [0]  # the step index of each kept sample
        self.cmd: list[np.ndarray] = []  # (B, m, N) commands of the steps starting at kept samples
        self.wind: list[np.ndarray] = []  # (B, m, 3)
        self.dist: list[np.ndarray] = []  # (m, 6) disturbances of the steps starting at kept samples
        self._last_cmd: np.ndarray | None = None
        self._last_wind: np.ndarray | None = None
        self._last_dist: np.ndarray | None = None

    def add(self, start: int, states: np.ndarray, ctrl: np.ndarray, wind: np.ndarray | None,
            dist: np.ndarray | None = None) -> None:
        k = states.shape[1]
        steps = start + np.arange(k)  # the steps of this chunk start at these samples
        starting = np.flatnonzero(steps % self.every == 0)
        if starting.size:  # most chunks of a thinned closed-loop flight (a step or two each) keep nothing
            self.cmd.append(ctrl[:, starting])
            if wind is not None:
                self.wind.append(wind[:, starting, 0])
            if dist is not None:
                self.dist.append(dist[starting])
        if dist is not None:
            self._last_dist = dist[-1:].copy()
        ends = steps + 1  # the states of this chunk are those after these steps
        kept = np.flatnonzero((ends % self.every == 0) | (ends == self.n_steps))
        if kept.size:
            self.rows.append(states[:, kept])
            self.steps.extend(int(x) for x in ends[kept])
        self._last_cmd = ctrl[:, -1:].copy()  # not a view: it would keep the whole chunk alive
        self._last_wind = None if wind is None else wind[:, -1:, 2].copy()

    def trajectory(self, engine: MujocoEngine, meta: dict):
        from ..types.trajectory import Trajectory

        L = engine.layout
        rows = np.concatenate(self.rows, axis=1)  # (B, T, size)
        B, T = rows.shape[0], rows.shape[1]
        assert self._last_cmd is not None
        cmd = np.concatenate([*self.cmd, self._last_cmd], axis=1)[:, :T]  # the last sample repeats the last
        omega2 = engine.rotor_omega2(rows, cmd)
        if not self.dist:
            dist = np.zeros((B, T, 6))
        else:
            assert self._last_dist is not None
            dist = np.broadcast_to(np.concatenate([*self.dist, self._last_dist], axis=0)[:T][None], (B, T, 6))
        wind = None
        if self.wind:
            assert self._last_wind is not None
            wind = np.broadcast_to(np.concatenate([*self.wind, self._last_wind], axis=1)[:, :T], (B, T, 3))
        return Trajectory.from_arrays(
            engine.gammas,
            rows[0, :, L.time],
            rows[:, :, L.position],
            rows[:, :, L.quaternion],
            rows[:, :, L.velocity],
            rows[:, :, L.omega_body],
            omega2,
            cmd,
            dist,
            meta,
            wind=wind,
        )


class Simulator(MujocoEngine):
    """One airframe in MuJoCo: states and trajectories without a vehicle axis."""

    def __init__(self, airframe: Airframe, **settings) -> None:
        super().__init__(airframe, None, batched=False, **settings)


class BatchSimulator(MujocoEngine):
    """B vehicles in MuJoCo, stepped together: a leading vehicle axis on states and trajectories."""

    def __init__(self, airframes: Airframe | Sequence[Airframe], n_vehicles: int | None = None, **settings) -> None:
        super().__init__(airframes, n_vehicles, batched=True, **settings)
