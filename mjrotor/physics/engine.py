"""The MuJoCo engine: vehicles flown in free flight (each in its own world) or together in one world.

Free flight: B vehicles, each on the airframe's own model (actuator gear = CAS column, ctrl = w^2)
with the force model's parameters in it (:mod:`mjrotor.physics.forcemodel`), one simulation per
vehicle; one vehicle is B = 1. A world (:class:`~mjrotor.world.compose.World`: a scene with one
or many vehicles attached) is one simulation holding every vehicle, with contacts between them
and with the scene; each vehicle's state row is laid out as a one-vehicle model's (time, free
joint, rotor states), which is what the rest reads. mjrotor's compiled physics callbacks
(:mod:`mjrotor.physics.forces`) evaluate every state-dependent force at every integrator stage.

The steps run compiled (:mod:`mjrotor.physics.stepper`: a MuJoCo batch, ``mj_step`` called from
a compiled loop), in chunks: ``OPEN_CHUNK_STEPS`` steps of commands given per step or held, up
to ``CHUNK_STEPS`` of a closed-loop policy that offers a compiled form (the cascade controller
and its wrappers: :mod:`mjrotor.control.loop`), or one control tick per chunk for a Python
policy (called with the reported state). After each chunk the engine checks for divergence,
keeps the samples ``record_every`` asks for, hands the chunk to its observers (the streaming
cross-check, the sensors, the contact events) and reports progress. Memory is bounded by the
chunk and the kept samples, not by the length of the flight.

:class:`Simulator` (one airframe; states and trajectories without a vehicle axis) and
:class:`BatchSimulator` (B vehicles; a leading vehicle axis) are the two faces of it.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np

from ..model.airframe import Airframe, check_timestep_for_motors
from ..model.cas import cas_matrix
from ..model.mjcf import MOTOR_OFF, ROOT_JOINT, build_model
from ..types.commands import HeldCommands, Policy
from ..types.state import VehicleState
from ..util.errors import InputError, SimulationError
from ..world.compose import World, fill_parameters, overlaps
from . import forcemodel as fm
from .checks import Bounds, describe_state, diverged, first_bad, steps_for, steps_per_tick
from .contacts import CollisionWatch, ContactEvent
from .disturbance import Disturbance
from .forcemodel import ALL_EFFECTS, Effects
from .forces import install
from .stepper import B_BEFORE, INTEGRATION, STATE_SPEC, Batch, Stepping
from .wind import Wind, as_wind

OPEN_CHUNK_STEPS = 1000  # steps per chunk of commands given per step or held (the inputs of time are sampled per chunk)
CHUNK_STEPS = 10_000  # at most this many steps per chunk of a compiled closed loop (its inputs are sampled per tick)
CHUNK_VALUES = 1 << 21  # and at most about this many floats of state rows per such chunk (B vehicles x steps x row)
BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)
_INTEGRATORS = {int(mujoco.mjtIntegrator.mjINT_RK4): "rk4", int(mujoco.mjtIntegrator.mjINT_EULER): "euler"}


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
    """Sees every chunk of a run (e.g. the streaming cross-check). An observer with a ``stop``
    attribute sees each chunk first; one whose ``stop`` is true after it ends the run there, at
    its ``stop_time`` (a crash: an outcome, not an error), and the others see the chunk up to then."""

    def on_chunk(self, chunk: Chunk) -> None: ...


@dataclass
class Buffers:
    """Where a chunk's steps land (arrays (B, k, ...), C-contiguous): the state after each step, the
    command applied over it, and with contacts the contact count and the free joint's constraint force;
    ``suspect`` (B,): the first step of each vehicle whose state the checks must look at (-1: none)
    and ``bounds`` what the stepping compares against (:data:`mjrotor.physics.stepper.B_SIZE`)."""

    states: np.ndarray
    ctrl: np.ndarray
    ncon: np.ndarray | None
    force: np.ndarray | None
    suspect: np.ndarray
    bounds: np.ndarray


class CompiledLoop(Protocol):
    """A closed-loop policy flown inside the engine's compiled stepping (:mod:`mjrotor.control.loop`):
    its ticks every ``tick`` steps; :meth:`fly` flies steps ``step`` .. ``step + k`` (a chunk whose
    steps start at ``starts``, its wind (B, k, 9) and disturbance (k, 6) or None) into ``buffers`` and
    returns how many it flew (k, or fewer where it must hand back: a non-finite command, then
    ``failure``, or a contact in a world whose crashed vehicles it disarms)."""

    tick: int
    failure: Exception | None

    def fly(self, engine: MujocoEngine, step: int, k: int, starts: np.ndarray, wind: np.ndarray | None,
            dist: np.ndarray | None, buffers: Buffers) -> int: ...


class MujocoEngine:
    """Vehicles of one rotor count and motor model: B in free flight, or the vehicles of a world.

    ``airframes``: one airframe (``n_vehicles`` copies of it), a list of them, or a
    :class:`~mjrotor.world.compose.World`. ``effects`` switches terms of the force model off (the
    older ``gyroscopic=`` / ``drag=`` keywords too); ``ground`` is the height of a ground plane
    (ground effect and, with ``contacts`` (the default when there is a ground), MuJoCo's contacts
    with the vehicle's collision geometry), None for free air; with a ground and
    ``contacts=False`` the plane is drawn only, and a vehicle whose COG passes below it is a
    SimulationError; ``nthread`` the threads (default: 1 for one vehicle, every core for more).
    A world's contacts are always on; ``check_start`` refuses a start with a vehicle inside
    something (an InputError naming both bodies and the depth)."""

    def __init__(
        self,
        airframes: Airframe | Sequence[Airframe] | World,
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
        check_start: bool = True,
    ) -> None:
        if gyroscopic is not None or drag is not None:  # the older keyword form of `effects`
            effects = Effects(
                gyroscopic=effects.gyroscopic if gyroscopic is None else gyroscopic,
                rotor_reaction=effects.rotor_reaction,
                rotor_aero=effects.rotor_aero,
                ground_effect=effects.ground_effect,
                body_drag=effects.body_drag if drag is None else drag,
            )
        self.world: World | None = airframes if isinstance(airframes, World) else None
        if self.world is not None:
            self.airframes = [v.airframe for v in self.world.vehicles]
        elif isinstance(airframes, Airframe):
            count = 1 if n_vehicles is None else n_vehicles
            if not (isinstance(count, int) and count >= 1):
                raise InputError(f"the number of vehicles must be a whole number >= 1, got {n_vehicles!r}")
            self.airframes = [airframes] * count
        else:
            self.airframes = list(airframes)  # type: ignore[arg-type]  # a sequence of airframes here
            if not self.airframes:
                raise InputError("a batch needs at least one airframe")
            if n_vehicles is not None and n_vehicles != len(self.airframes):
                raise InputError(f"{len(self.airframes)} airframes given for {n_vehicles} vehicles")
        which = "the vehicles of one world" if self.world is not None else "vehicles of one batch"
        rotor_counts = {a.n_rotors for a in self.airframes}
        if len(rotor_counts) != 1:
            raise InputError(f"{which} must share a rotor count, got {sorted(rotor_counts)}")
        self.batched = batched or self.world is not None
        self.B = len(self.airframes)
        self.n_rotors = self.airframes[0].n_rotors
        self.effects = effects
        self.ground = None if ground is None else float(ground)
        self.bounds = bounds or Bounds()
        distinct = list({id(a): a for a in self.airframes}.values())
        self.forces = {id(a): fm.vehicle_forces(a, effects) for a in distinct}
        modes = {f.mode for f in self.forces.values()}
        if len(modes) != 1:
            raise InputError(f"{which} must share a motor model (omega, omega2 or no lag)")
        self.mode = modes.pop()
        if self.world is not None:
            self._build_world(self.world, check_start)
        else:
            self._build_free(distinct, integrator, timestep, contacts)
        self.dt = float(self.model.opt.timestep)
        for a in distinct:
            why = check_timestep_for_motors(a.rotors, self.dt)
            if why is not None:
                raise InputError(f"{a.source}: {why}")
        self.omega_max = np.stack([a.omega_max for a in self.airframes])  # (B, N)
        self.omega2_max = self.omega_max**2
        self.gammas = np.stack([cas_matrix(a) for a in self.airframes])  # (B, 6, N)
        if self.world is None:  # the force model (compiled on first use), once every argument has been checked
            install()  # (a world's at its first step: its inputs are checked around its engine, up to set_state)
        sims = 1 if self.world is not None else self.B
        threads = (1 if sims == 1 else 0) if nthread is None else nthread
        per_sim = None if self.world is not None or len(self.models) == 1 else self._vehicle_models
        self._batch = Batch(self.model, sims, threads, per_sim)
        if self.world is not None:
            n_act = self.layout.size - 14
            placements = [[(v.qposadr, v.dofadr, v.actadr[0] if n_act else 0, n_act, v.first_actuator, self.n_rotors,
                            1 + fm.WIND_VALUES * v.index) for v in self.world.vehicles]]
        else:
            m = self.model
            placements = [[(0, self.layout.dof, 0, m.na, 0, m.nu, 1)] for _ in range(self.B)]
        self.stepping = Stepping(self._batch, placements, whole=self.world is None,
                                 models=[self.model] if self.world is not None else self._vehicle_models)
        if self.stepping.row_size != self.layout.size:
            raise InputError("a vehicle's state row differs from the engine's layout")  # a model mjrotor did not build
        self._scratch = mujoco.MjData(self.model)
        self._step_calls: dict[tuple, tuple[Buffers, Any]] = {}  # step()'s, by (steps, wind, disturbance)
        b = self.bounds  # what the compiled stepping marks for the checks to look at
        self._bounds = np.array([b.position_m, b.speed_m_s, b.rate_rad_s, 0.0 if self.ground is None else self.ground,
                                 1.0 if self.ground is not None and not self.contacts else 0.0, 0.0])
        self._state = np.zeros((self.B, self.layout.size))
        self._t_origin: float | None = None  # the time set_state started from (None: not yet set)
        self._warned: np.ndarray = np.zeros(sims, dtype=int)  # MuJoCo's bad-state warnings so far
        self._warning_vehicle: int | None = None
        self._contacts: tuple[np.ndarray, np.ndarray] | None = None  # of the last chunk
        self._probes: list[tuple[mujoco.MjModel, mujoco.MjData, float]] | None = None  # for in_contact
        self.stopped_at: float | None = None  # the time an observer ended the last run (None: it ran to the end)

    # --- models --------------------------------------------------------------------------------
    def _build_free(self, distinct: list[Airframe], integrator: str | None, timestep: float | None,
                    contacts: bool | None) -> None:
        self.integrator = (integrator or self.airframes[0].simulation.integrator).lower()
        self.contacts = self.ground is not None and (contacts is None or bool(contacts))
        self.models = {id(a): self._compile(a, timestep) for a in distinct}
        self.model = self.models[id(self.airframes[0])]
        layouts = {(m.nq, m.nv, m.nu, m.na, m.nuserdata, m.nnumericdata) for m in self.models.values()}
        if len(layouts) != 1:
            raise InputError("vehicles of one batch must give MuJoCo the same model layout (rotor count, motor lag)")
        if {float(m.opt.timestep) for m in self.models.values()} != {float(self.model.opt.timestep)}:
            raise InputError("vehicles of one batch must share a timestep")
        self.layout = StateLayout.of(self.model)
        self._vehicle_models = [self.models[id(a)] for a in self.airframes]
        self.watch: CollisionWatch | None = None

    def _build_world(self, world: World, check_start: bool) -> None:
        m = world.model
        self.integrator = _INTEGRATORS.get(int(m.opt.integrator), "implicitfast")
        self.contacts = True  # a world's contacts are on (the scene's geoms, the other vehicles)
        fill_parameters(world, [self.forces[id(a)] for a in self.airframes], self.ground)
        self.model = m
        self.models = {id(a): m for a in self.airframes}
        n_act = len(world.vehicles[0].actadr) if m.na else 0
        self.layout = StateLayout(size=14 + n_act, time=0, position=slice(1, 4), quaternion=slice(4, 8),
                                  velocity=slice(8, 11), omega_body=slice(11, 14), act=slice(14, 14 + n_act))
        # where each vehicle's row sits in the world's state row (STATE_SPEC: time, qpos, qvel, act)
        nq, nv = m.nq, m.nv
        if nq != 7 * self.B or nv != 6 * self.B:
            raise InputError(f"scene {world.scene_source}: a scene with joints of its own is not supported "
                             "(its bodies must be fixed; the vehicles are the world's only joints)")
        self._gather = np.array(
            [[0, *range(1 + v.qposadr, 1 + v.qposadr + 7), *range(1 + nq + v.dofadr, 1 + nq + v.dofadr + 6),
              *([1 + nq + nv + a for a in v.actadr] if n_act else [])] for v in world.vehicles],
            dtype=int,
        )
        self._ctrl_cols = np.concatenate([v.first_actuator + np.arange(self.n_rotors) for v in world.vehicles])
        rest = mujoco.MjData(m)
        self._rest = np.empty(mujoco.mj_stateSize(m, STATE_SPEC))
        mujoco.mj_getState(m, rest, self._rest, STATE_SPEC)
        self._vehicle_models = [m] * self.B
        self.watch = CollisionWatch(world)
        self.check_start = check_start
        self._step_count = 0
        # m per vehicle: how far a caller lifted each start above its spawn (in_world.start_lift), for the
        # no-room message (a vehicle spawned at z = 0 is reported at the height it was lifted to)
        self.start_lifts: list[float] | None = None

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
        self._t_origin = float(rows[0, L.time])  # step 0 of what follows (Chunk.start of step())
        self._steps_done = 0  # steps step() has flown since
        self._omega2_now = np.clip(np.asarray(s.rotor_omega2, dtype=float), 0.0, self.omega2_max)
        self._warned = self._batch.warnings(BAD_WARNINGS)
        self._warning_vehicle = None

    def _load(self, rows: np.ndarray) -> None:
        """The simulations' state rows (MuJoCo's integration state: everything else at its reset value)."""
        if self.world is not None:
            full = self.full_row(rows)
            if self.check_start:
                self._refuse_overlaps(full)
            self.watch.reset(full)  # type: ignore[union-attr]
            self._step_count = 0
            sims = [(self.model, full)]
        else:
            sims = list(zip(self._vehicle_models, rows, strict=True))
        d = self._scratch
        for i, (m, row) in enumerate(sims):
            mujoco.mj_resetData(m, d)
            mujoco.mj_setState(m, d, row, STATE_SPEC)
            mujoco.mj_getState(m, d, self._batch.state[i], INTEGRATION)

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

    def get_state(self) -> VehicleState:
        """The current state (a batch's, or one vehicle's without the vehicle axis)."""
        state = self.state_of_rows(self._state, self._omega2_now.copy())
        return state if self.batched else state[0]

    def rotor_omega2(self, rows: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """Squared rotor speeds of state rows (..., size); ``cmd`` for a model without lag."""
        act = rows[..., self.layout.act]
        if self.mode == fm.MODE_OMEGA:
            return np.maximum(act, 0.0) ** 2
        if self.mode == fm.MODE_OMEGA2_FILTER:
            return np.maximum(act, 0.0)
        return np.clip(cmd, 0.0, self.omega2_max[..., None, :] if cmd.ndim == 3 else self.omega2_max)

    # --- a world's rows -------------------------------------------------------------------------
    def full_row(self, rows: np.ndarray) -> np.ndarray:
        """A world's state row with every vehicle's row (B, size) put in its place."""
        full = self._rest.copy()
        for v in range(self.B):
            full[self._gather[v]] = rows[v]
        return full

    def full_rows(self, states: np.ndarray) -> np.ndarray:
        """A world's state rows (k, full size) of vehicle rows (B, k, size)."""
        full = np.repeat(self._rest[None], states.shape[1], axis=0)
        for v in range(self.B):
            full[:, self._gather[v]] = states[v]
        return full

    def full_ctrl(self, omega2: np.ndarray) -> np.ndarray:
        """A world's ctrl (nu,) with every vehicle's command (B, N) on its actuators."""
        c = np.zeros(self.model.nu)
        c[self._ctrl_cols] = np.asarray(omega2, dtype=float).reshape(-1)
        return c

    def _refuse_overlaps(self, full: np.ndarray) -> None:
        assert self.world is not None
        m = self.model
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, full, STATE_SPEC)
        mujoco.mj_forward(m, d)
        found = overlaps(self.world, d)
        if found:
            worst = max(found, key=lambda o: o.depth_m)
            v = self.world.vehicles[worst.vehicle]
            x, y, z = (float(c) for c in full[self._gather[worst.vehicle]][1:4])
            lift = self.start_lifts[worst.vehicle] if self.start_lifts else 0.0
            lifted = f", its start lifted {lift * 100:.3g} cm clear of the spawn surface" if lift else ""
            raise InputError(
                f"scene {self.world.scene_source}: {v.name} starts inside {worst.bodies[1]!r} "
                f"({worst.depth_m * 100:.3g} cm deep, the vehicle at ({x:.3g}, {y:.3g}, {z:.3g}) m{lifted}): "
                "no room at the spawn pose; move the spawn (--spawn) or start the scenario higher"
            )

    # --- contacts -------------------------------------------------------------------------------
    def in_contact(self, states: np.ndarray) -> np.ndarray:
        """(B, k) whether at each state row (B, k, size) a collision geom of the vehicle touches
        another or is within one step's travel of it (:func:`near_contact`); all False without
        contacts. The engine's recorded ``ncon`` is that of a step's last evaluation (RK4's fourth
        stage), so a contact that acted only at an earlier stage of a step shows here, at a state
        the step starts or ends at. Only states within reach of the ground are looked at; in a
        world, whose contacts are shared by its vehicles (as its ``ncon`` is), every state."""
        B, k = states.shape[:2]
        out = np.zeros((B, k), dtype=bool)
        L = self.layout
        if self.world is not None:
            if self._probes is None:
                self._probes = [contact_probe(self.model)]
            m, d, _ = self._probes[0]
            reach = max(float(np.max(np.linalg.norm(a.positions, axis=1), initial=0.0)) for a in self.airframes) + 0.5
            travel = self.dt * np.max(np.linalg.norm(states[:, :, L.velocity], axis=2)
                                      + reach * np.linalg.norm(states[:, :, L.omega_body], axis=2), axis=0)
            hit = np.array([near_contact(m, d, self.full_row(states[:, j]), float(travel[j])) for j in range(k)],
                           dtype=bool)
            return np.broadcast_to(hit, (B, k)).copy()
        if not self.contacts or self.ground is None:
            return out
        if self._probes is None:
            self._probes = [contact_probe(m) for m in self._vehicle_models]
        z = states[:, :, L.position.start + 2] - self.ground
        for b in range(B):
            m, d, reach = self._probes[b]
            travel = self.dt * (np.linalg.norm(states[b, :, L.velocity], axis=1)
                                + reach * np.linalg.norm(states[b, :, L.omega_body], axis=1))
            for j in np.flatnonzero(z[b] <= reach + travel):
                out[b, j] = near_contact(m, d, states[b, j], float(travel[j]))
        return out

    @property
    def events(self) -> list[ContactEvent]:
        """A world's collision and crash events of the last run, in time order."""
        return self.collisions()[0]

    def collisions(self) -> tuple[list[ContactEvent], list[np.ndarray]]:
        """A world's collision events of the last run in time order, and the contact point of each."""
        if self.watch is None:
            return [], []
        ev = self.watch.events
        end = math.inf if self.stopped_at is None else self.stopped_at + 0.5 * self.dt  # a run ended at a crash
        order = sorted((i for i in range(len(ev)) if ev[i].time_s <= end), key=lambda i: (ev[i].time_s, ev[i].vehicle))
        return [ev[i] for i in order], [self.watch.points[i] for i in order]

    @property
    def first_contact_time(self) -> float | None:
        """When a vehicle of a world first touched anything in the last run (None: never)."""
        step = None if self.watch is None else self.watch.first_contact_step
        return None if step is None else float(step * self.dt)

    def accelerations(
        self, state: VehicleState, omega2: np.ndarray | None = None, disturbance: np.ndarray | None = None
    ) -> np.ndarray:
        """qacc of the first vehicle's model (linear E-frame, angular B-frame) at one vehicle's
        ``state`` with every term of the force model, the rotors at the state's speeds and the
        command ``omega2`` (default: the state's), in still air."""
        if self.world is not None:
            raise InputError("accelerations() is defined for one vehicle in free air: use a Simulator")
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
        install()  # (a world's engine installs the force model at its first step)
        mujoco.mj_forward(m, d)
        return d.qacc.copy()

    # --- stepping ------------------------------------------------------------------------------
    def buffers(self, k: int) -> Buffers:
        """New buffers for a chunk of k steps."""
        B, N, S = self.B, self.n_rotors, self.layout.size
        ncon = np.zeros((B, k), dtype=np.int32) if self.contacts else None
        force = np.zeros((B, k, 6)) if self.contacts else None
        bounds = self._bounds.copy()
        bounds[B_BEFORE] = self._state[0, self.layout.time]
        return Buffers(np.empty((B, k, S)), np.empty((B, k, N)), ncon, force, np.full(B, -1, dtype=np.int64), bounds)

    def _advance(self, starts: np.ndarray, k: int, buf: Buffers, wind: np.ndarray | None,
                 dist: np.ndarray | None) -> None:
        """Step every vehicle k times with the commands in ``buf.ctrl`` (B, k, N)."""
        call = self.stepping.call(k, starts, buf.ctrl, buf.states, wind=wind, dist=dist, ncon=buf.ncon, force=buf.force,
                                  suspect=buf.suspect, bounds=buf.bounds)
        self.stepping.advance(call)

    def _after(self, start: int, buf: Buffers, k: int) -> None:
        """What every chunk of k steps needs once flown: MuJoCo's warnings, a world's collision watch,
        the contacts for the chunk."""
        warned = self._batch.warnings(BAD_WARNINGS)
        if np.any(warned > self._warned) and self._warning_vehicle is None:
            if self.world is not None:
                self._warning_vehicle = self._worst_vehicle(buf.states[:, k - 1])
            else:
                self._warning_vehicle = int(np.argmax(warned > self._warned))
        self._warned = warned
        if self.contacts:
            assert buf.ncon is not None and buf.force is not None
            self._contacts = (buf.ncon[:, :k], buf.force[:, :k])
        if self.watch is not None:
            assert buf.ncon is not None
            self.watch.on_chunk(self._step_count, self.full_rows(buf.states[:, :k]), buf.ncon[0, :k])
            self._step_count += k

    def _worst_vehicle(self, rows: np.ndarray) -> int:
        bad = ~np.all(np.isfinite(rows), axis=1)
        if bad.any():
            return int(np.argmax(bad))
        return int(np.argmax(np.linalg.norm(rows[:, self.layout.velocity], axis=1)))

    def _step_starts(self, t0: float, step: int, k: int) -> np.ndarray:
        """The time each of steps ``step`` .. ``step + k`` of a run from ``t0`` starts at, as the
        inputs of time (wind, disturbance) are sampled: t0 + j dt for step j, however the run is
        cut into chunks and control ticks."""
        return t0 + (step + np.arange(k)) * self.dt

    def _step_inputs(self, starts: np.ndarray, winds: list[Wind] | None, disturbance: Disturbance | None):
        """The per-step inputs of the steps that start at ``starts`` (k,) besides the commands: the
        wind at each step's RK4 stage times (B, k, 3, 3) and as the stepping takes it (B, k, 9),
        and the disturbance held over each step (k, 6); None where absent."""
        stage_wind = wind9 = dist = None
        k = len(starts)
        if winds is not None:
            samples = np.stack([w.stage_samples(float(starts[0]), self.dt, k, starts) for w in winds])
            stage_wind = np.broadcast_to(samples, (self.B, k, 3, 3))
            wind9 = np.ascontiguousarray(stage_wind.reshape(self.B, k, 9))
        if disturbance is not None:
            dist = np.ascontiguousarray(disturbance.sample(starts), dtype=float)
        return stage_wind, wind9, dist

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
        stopped) and return the :class:`~mjrotor.types.trajectory.Trajectory`.

        ``commands``: open-loop :class:`HeldCommands` (shared), per-step commands (B or 1,
        n_steps, N) or (n_steps, N), or a closed-loop policy called once per ``policy.period``
        with the reported state (batched, or one vehicle's for a :class:`Simulator`) returning
        Omega (flown compiled when it offers ``compiled_loop``). ``wind``: a
        :class:`~mjrotor.physics.wind.Wind`, a constant (wx, wy, wz), or one Wind per vehicle.
        ``record_every``: keep every k-th state (None: the first and the last).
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
        policy, per_step, held, loop, chunk, tick = None, None, None, None, OPEN_CHUNK_STEPS, None
        if isinstance(commands, HeldCommands):
            held = commands
        elif isinstance(commands, np.ndarray):
            arr = np.asarray(commands, dtype=float)
            if arr.ndim == 2:
                arr = arr[None]
            if arr.ndim != 3 or arr.shape[1] < n_steps or arr.shape[2] != N or arr.shape[0] not in (1, B):
                raise InputError(f"per-step commands must be (B, n_steps, {N}) with n_steps >= {n_steps}, "
                                 f"got {np.shape(commands)}")
            per_step = arr
        else:
            tick = steps_per_tick(commands.period, self.dt)
            make = getattr(commands, "compiled_loop", None)
            loop = make(self) if make is not None else None
            if loop is None:
                policy, chunk = commands, tick
        if loop is not None:  # a chunk of many ticks, bounded in steps and in memory
            assert tick is not None
            chunk = max(1, min(CHUNK_STEPS, CHUNK_VALUES // (B * (self.layout.size + N))))
            chunk = tick * max(1, chunk // tick)
        elif policy is None:
            chunk = OPEN_CHUNK_STEPS
        self.stopped_at = None
        keep = _Recorder(every, n_steps, self._state)
        step = 0
        while step < n_steps:
            k = min(chunk, n_steps - step)
            starts = self._step_starts(t0, step, k)
            stage_wind, wind9, dist = self._step_inputs(starts, winds, dist_of)
            buf = self.buffers(k)
            if loop is not None:
                flown = loop.fly(self, step, k, starts, wind9, dist, buf)
                if flown < k:  # the loop handed back early: the rest of the chunk was not flown
                    k = flown
                    stage_wind = None if stage_wind is None else stage_wind[:, :k]
                    dist = None if dist is None else dist[:k]
                    buf = Buffers(buf.states[:, :k], buf.ctrl[:, :k], None if buf.ncon is None else buf.ncon[:, :k],
                                  None if buf.force is None else buf.force[:, :k], buf.suspect, buf.bounds)
            else:
                if policy is not None:
                    buf.ctrl[:] = self._policy_command(policy)[:, None, :]
                elif held is not None:
                    rows = held.per_step(step + k, self.dt, start=step)
                    if rows.shape[1] != N:
                        raise InputError(f"commands have {rows.shape[1]} columns, the airframe has {N} rotors")
                    buf.ctrl[:] = self.clamp(np.broadcast_to(rows[None], (B, k, N)), self.omega2_max[:, None, :])
                else:
                    assert per_step is not None
                    buf.ctrl[:] = self.clamp(np.broadcast_to(per_step[:, step : step + k], (B, k, N)),
                                             self.omega2_max[:, None, :])
                self._advance(starts, k, buf, wind9, dist)
            states, ctrl = buf.states, buf.ctrl
            if k:
                self._after(step, buf, k)
                self._check(states, self._state, buf.suspect)
            if loop is not None and loop.failure is not None:
                raise loop.failure  # a non-finite command, once the states are checked
            omega2 = self.rotor_omega2(states, ctrl)
            ncon, force = self._contacts if self.contacts and self._contacts is not None else (None, None)
            deciders = [obs for obs in observers if hasattr(obs, "stop")]  # those that may end the run: first
            chunk_ = Chunk(step, states, ctrl, dist, stage_wind, self.layout, ncon, force)
            for obs in deciders:
                obs.on_chunk(chunk_)
            stop = any(getattr(obs, "stop", False) for obs in deciders)
            if stop:  # the run ends at the first step an observer named (stop_time), else with the chunk
                times = [getattr(obs, "stop_time", None) for obs in deciders if getattr(obs, "stop", False)]
                at = min((t for t in times if t is not None), default=None)
                if at is not None:
                    k = int(np.searchsorted(states[0, :, self.layout.time], at - 0.5 * self.dt)) + 1
                    k = min(max(k, 1), states.shape[1])
                    states, ctrl, omega2 = states[:, :k], ctrl[:, :k], omega2[:, :k]
                    stage_wind = None if stage_wind is None else stage_wind[:, :k]
                    dist = None if dist is None else dist[:k]
                    ncon = None if ncon is None else ncon[:, :k]
                    force = None if force is None else force[:, :k]
                    chunk_ = Chunk(step, states, ctrl, dist, stage_wind, self.layout, ncon, force)
                keep.n_steps = step + k
            for obs in observers:  # the others see the steps the run keeps
                if obs not in deciders:
                    obs.on_chunk(chunk_)
            if k:
                keep.add(step, states, ctrl, stage_wind, dist)
                self._state = states[:, -1].copy()
                self._omega2_now = omega2[:, -1].copy()
            step += k
            if progress is not None:
                progress(step, n_steps)
            if stop:
                self.stopped_at = float(self._state[0, self.layout.time])
                break
        info = {
            "airframe": self.airframes[0].name,
            "integrator": self.integrator,
            "timestep": self.dt,
            "n_steps": step,
            "record_every": every,
            "gyroscopic": bool(self.forces[id(self.airframes[0])].flags & fm.F_GYRO),
            "n_vehicles": B,
            "ground": self.ground,
            "contacts": self.contacts,
        }
        info.update(meta or {})
        traj = keep.trajectory(self, info)
        if self.world is not None:
            traj.meta["world"] = {
                "scene": self.world.scene_name,
                "scene_source": self.world.scene_source,
                "vehicles": [{"name": v.name, "airframe": v.airframe.name, "spawn": v.pose.describe()}
                             for v in self.world.vehicles],
            }
            traj.meta["events"] = [e.as_dict() for e in self.events]
        return traj if self.batched else traj.vehicle(0)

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
        dist_of = None if disturbance is None or disturbance.is_zero else disturbance
        done = self._steps_done
        starts = self._step_starts(self._t_origin, done, k)
        stage_wind, wind9, dist = self._step_inputs(starts, self._winds(wind), dist_of)
        buf, call = self._step_call(k, wind9 is not None, dist is not None)
        buf.ctrl[:] = self.clamp(cmd, self.omega2_max[:, None, :])
        call.starts[:] = starts
        if wind9 is not None:
            assert call.wind is not None
            call.wind[:] = wind9
        if dist is not None:
            assert call.dist is not None
            call.dist[:] = dist
        buf.suspect[:] = -1
        buf.bounds[B_BEFORE] = self._state[0, self.layout.time]
        self.stepping.advance(call)
        buf = Buffers(buf.states.copy(), buf.ctrl.copy(), None if buf.ncon is None else buf.ncon.copy(),
                      None if buf.force is None else buf.force.copy(), buf.suspect, buf.bounds)  # the caller's own
        self._after(done, buf, k)
        self._check(buf.states, self._state, buf.suspect)
        self._steps_done += k
        if observers:
            ncon, force = self._contacts if self.contacts and self._contacts is not None else (None, None)
            chunk = Chunk(done, buf.states, buf.ctrl, dist, stage_wind, self.layout, ncon, force)
            for obs in observers:
                obs.on_chunk(chunk)
        self._state = buf.states[:, -1].copy()
        self._omega2_now = self.rotor_omega2(buf.states[:, -1:], buf.ctrl[:, -1:])[:, 0]
        return buf.states if self.batched else buf.states[0]

    def _step_call(self, k: int, wind: bool, dist: bool) -> tuple[Buffers, Any]:
        """The buffers and the compiled call :meth:`step` flies k steps through (made once for each k
        and set of inputs, filled anew each time: a firmware steps one tick at a time)."""
        key = (k, wind, dist)
        cached = self._step_calls.get(key)
        if cached is None:
            buf = self.buffers(k)
            call = self.stepping.call(k, np.zeros(k), buf.ctrl, buf.states, wind=np.zeros((self.B, k, 9)) if wind
                                      else None, dist=np.zeros((k, 6)) if dist else None, ncon=buf.ncon,
                                      force=buf.force, suspect=buf.suspect, bounds=buf.bounds)
            if len(self._step_calls) > 8:
                self._step_calls.clear()
            cached = self._step_calls[key] = (buf, call)
        return cached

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
            raise self.nonfinite_command(t, cmd)
        return self.clamp(cmd.reshape(self.B, self.n_rotors), self.omega2_max)

    @staticmethod
    def nonfinite_command(t: float, cmd: Any) -> SimulationError:
        return SimulationError(f"the controller returned a non-finite rotor command at t = {t:.6g} s: "
                               f"{np.asarray(cmd).tolist()}", time=t)

    def _check(self, states: np.ndarray, before: np.ndarray, suspect: np.ndarray | None = None) -> None:
        """A SimulationError at the first state of ``states`` (B, k, size) that is bad, ``before`` the
        states the chunk started from; with ``suspect`` (the compiled stepping's marks, a superset of
        what is bad) none marked and no warning of MuJoCo's is a good chunk."""
        if suspect is not None and not (suspect >= 0).any() and self._warning_vehicle is None:
            return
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
            self.steps.extend(ends[kept].tolist())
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
