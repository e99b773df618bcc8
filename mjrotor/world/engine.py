"""V vehicles in one MuJoCo world, with the engine's face: a vehicle axis on states and trajectories.

:class:`WorldEngine` is a :class:`~mjrotor.physics.engine.MujocoEngine` whose vehicles share one
model and one ``MjData`` (a scene, contacts between them and with it) instead of each flying in
its own world. Its run loop, policies, divergence checks, recorder, observers and trajectories are
the engine's own: after each chunk the world's state rows are cut into one row per vehicle laid
out as a one-vehicle model's (time, free joint, rotor states), which is what the rest reads. The
force model is the same C callback, which finds every vehicle through the world's parameter
block (:func:`mjrotor.world.compose.fill_parameters`). The steps run in C through
``mujoco.batch`` with one simulation (the world), recording MuJoCo's contact count beside the
states for the collision watch (:mod:`mjrotor.world.contacts`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from ..model.airframe import check_timestep_for_motors
from ..model.cas import cas_matrix
from ..physics import forcemodel as fm
from ..physics.checks import Bounds
from ..physics.contacts import ContactEvent
from ..physics.engine import BAD_WARNINGS, STATE_SPEC, MujocoEngine, StateLayout, contact_probe, near_contact
from ..physics.forcemodel import ALL_EFFECTS, Effects
from ..physics.forces import install
from ..util.errors import InputError, SimulationError
from .compose import World, fill_parameters, overlaps
from .contacts import CollisionWatch


def vehicle_layout(n_act: int) -> StateLayout:
    """The state row of one vehicle of a world, as a one-vehicle model lays it out."""
    return StateLayout(
        size=14 + n_act, time=0, position=slice(1, 4), quaternion=slice(4, 8), velocity=slice(8, 11),
        omega_body=slice(11, 14), act=slice(14, 14 + n_act),
    )


class WorldEngine(MujocoEngine):
    """Every vehicle of ``world`` (one rotor count and motor model), flown together in it.

    ``ground`` is the height of the ground for the ground-effect term (None: none), as for the
    engine; ``check_start`` refuses a start with a vehicle inside something (an InputError naming
    both bodies and the depth)."""

    def __init__(
        self,
        world: World,
        *,
        effects: Effects = ALL_EFFECTS,
        ground: float | None = None,
        bounds: Bounds | None = None,
        check_start: bool = True,
    ) -> None:
        self.world = world
        self.airframes = [v.airframe for v in world.vehicles]
        counts = {a.n_rotors for a in self.airframes}
        if len(counts) != 1:
            raise InputError(f"the vehicles of one world must share a rotor count, got {sorted(counts)}")
        self.batched = True
        self.B = world.n_vehicles
        self.n_rotors = self.airframes[0].n_rotors
        m = world.model
        self.integrator = {
            int(mujoco.mjtIntegrator.mjINT_RK4): "rk4", int(mujoco.mjtIntegrator.mjINT_EULER): "euler",
        }.get(int(m.opt.integrator), "implicitfast")
        self.effects = effects
        self.ground = None if ground is None else float(ground)
        self.contacts = True  # a world's contacts are on (the scene's geoms, the other vehicles)
        self._contacts: tuple[np.ndarray, np.ndarray] | None = None  # the last chunk's (B, k) ncon, (B, k, 6) force
        self.stopped_at: float | None = None
        self.bounds = bounds or Bounds()
        self.check_start = check_start
        distinct = list({id(a): a for a in self.airframes}.values())
        self.forces = {id(a): fm.vehicle_forces(a, effects) for a in distinct}
        modes = {f.mode for f in self.forces.values()}
        if len(modes) != 1:
            raise InputError("the vehicles of one world must share a motor model (omega, omega2 or no lag)")
        self.mode = modes.pop()
        fill_parameters(world, [self.forces[id(a)] for a in self.airframes], ground)
        self.model = m
        self.models = {id(a): m for a in distinct}
        self.dt = float(m.opt.timestep)
        for a in distinct:
            why = check_timestep_for_motors(a.rotors, self.dt)
            if why is not None:
                raise InputError(f"{a.source}: {why}")
        n_act = len(world.vehicles[0].actadr) if m.na else 0
        self.layout = vehicle_layout(n_act)
        self.omega_max = np.stack([a.omega_max for a in self.airframes])
        self.omega2_max = self.omega_max**2
        self.gammas = np.stack([cas_matrix(a) for a in self.airframes])
        # where each vehicle's row sits in the world's state row (STATE_SPEC: time, qpos, qvel, act)
        nq, nv = m.nq, m.nv
        self._gather = np.array(
            [[0, *range(1 + v.qposadr, 1 + v.qposadr + 7), *range(1 + nq + v.dofadr, 1 + nq + v.dofadr + 6),
              *([1 + nq + nv + a for a in v.actadr] if n_act else [])] for v in world.vehicles],
            dtype=int,
        )
        self._ctrl_cols = np.concatenate([v.first_actuator + np.arange(self.n_rotors) for v in world.vehicles])
        self._dof_cols = np.concatenate([v.dofadr + np.arange(6) for v in world.vehicles])
        self._full_size = mujoco.mj_stateSize(m, STATE_SPEC)
        rest = mujoco.MjData(m)
        self._rest = np.empty(self._full_size)
        mujoco.mj_getState(m, rest, self._rest, STATE_SPEC)
        self.watch = CollisionWatch(world)
        self._batch = mjbatch.Batch(m, 1, nthread=1)
        self._vehicle_models = [m] * self.B
        self._state = np.zeros((self.B, self.layout.size))
        self._full = self._rest.copy()
        self._step = 0
        self._warned = np.zeros(self.B, dtype=int)
        self._world_warned = 0
        self._warning_vehicle: int | None = None
        self._pending: list[np.ndarray] = []
        self._pending_steps = 0
        self._checked = self._state.copy()
        self._probe: tuple[mujoco.MjModel, mujoco.MjData, float] | None = None  # for in_contact
        # m per vehicle: how far a caller lifted each start above its spawn (in_world.start_lift), for the
        # no-room message (a vehicle spawned at z = 0 is reported at the height it was lifted to)
        self.start_lifts: list[float] | None = None

    # --- the world's rows and the vehicles' rows ----------------------------------------------
    def full_row(self, rows: np.ndarray) -> np.ndarray:
        """The world's state row with every vehicle's row (B, size) put in its place."""
        full = self._rest.copy()
        for v in range(self.B):
            full[self._gather[v]] = rows[v]
        return full

    def full_ctrl(self, omega2: np.ndarray) -> np.ndarray:
        """The world's ctrl (nu,) with every vehicle's command (B, N) on its actuators."""
        c = np.zeros(self.model.nu)
        c[self._ctrl_cols] = np.asarray(omega2, dtype=float).reshape(-1)
        return c

    def vehicle_rows(self, full: np.ndarray) -> np.ndarray:
        """(B, k, size) vehicle rows of world rows (k, full size)."""
        return np.ascontiguousarray(full[:, self._gather].transpose(1, 0, 2))

    def _load(self, rows: np.ndarray) -> None:
        full = self.full_row(rows)
        if self.check_start:
            self._refuse_overlaps(full)
        self._full = full
        self._step = 0
        self._world_warned = 0
        self.watch.reset(full)
        m = self.model
        b = self._batch
        b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        nq, nv = m.nq, m.nv
        b.bind("time")[:] = full[0]
        b.bind("qpos")[:] = full[1 : 1 + nq]
        b.bind("qvel")[:] = full[1 + nq : 1 + nq + nv]
        if m.na:
            b.bind("act")[:] = full[1 + nq + nv :]
        for name in ("ctrl", "qfrc_applied", "userdata"):
            b.bind(name)[:] = 0.0

    def _refuse_overlaps(self, full: np.ndarray) -> None:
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

    # --- stepping -------------------------------------------------------------------------------
    def _advance(self, ctrl: np.ndarray, userdata: np.ndarray | None, qfrc: np.ndarray | None) -> np.ndarray:
        install()  # at the first step: a world flight's inputs are checked around its engine, up to set_state
        B, k, N = ctrl.shape
        m = self.model
        S = mujoco.mjtState
        c = np.zeros((k, m.nu))
        c[:, self._ctrl_cols] = ctrl.transpose(1, 0, 2).reshape(k, B * N)
        parts, spec = [c], int(S.mjSTATE_CTRL)
        if qfrc is not None:
            q = np.zeros((k, m.nv))
            q[:, self._dof_cols] = qfrc.transpose(1, 0, 2).reshape(k, B * 6)
            parts.append(q)
            spec |= int(S.mjSTATE_QFRC_APPLIED)
        if userdata is not None:
            u = np.zeros((k, m.nuserdata))
            u[:, fm.USERDATA_T0] = userdata[0, :, fm.USERDATA_T0]
            u[:, 1:] = userdata[:, :, 1:].transpose(1, 0, 2).reshape(k, B * fm.WIND_VALUES)
            parts.append(u)
            spec |= int(S.mjSTATE_USERDATA)
        control = parts[0] if len(parts) == 1 else np.concatenate(parts, axis=1)
        try:
            out = self._batch.rollout(k, control[None], control_spec=spec,
                                      record=(STATE_SPEC, "ncon", "qfrc_constraint"))
        except mjbatch.SimulationError as exc:
            raise SimulationError(f"MuJoCo failed: {exc}") from None
        full = out[STATE_SPEC][0]
        ncon = np.asarray(out["ncon"][0]).reshape(k)
        constraint = out["qfrc_constraint"][0]
        warned = int(self._batch.warning[0, [int(w) for w in BAD_WARNINGS], 1].sum())
        if warned > self._world_warned and self._warning_vehicle is None:
            self._warning_vehicle = self._worst_vehicle(full)
        self._world_warned = warned
        self.watch.on_chunk(self._step, full, ncon)
        # for the engine's chunk: the world's contact count (shared by its vehicles) and the
        # constraint force on each vehicle's free joint
        force = constraint[:, self._dof_cols].reshape(k, B, 6).transpose(1, 0, 2)
        self._contacts = (np.broadcast_to(ncon, (B, k)).copy(), np.ascontiguousarray(force))
        self._step += k
        self._full = full[-1].copy()
        return self.vehicle_rows(full)

    def _worst_vehicle(self, full: np.ndarray) -> int:
        rows = full[-1, self._gather]
        bad = ~np.all(np.isfinite(rows), axis=1)
        if bad.any():
            return int(np.argmax(bad))
        speed = np.linalg.norm(rows[:, 8:11], axis=1)
        return int(np.argmax(speed))

    # --- what a world adds ----------------------------------------------------------------------
    @property
    def events(self) -> list[ContactEvent]:
        """The collision and crash events of the last run, in time order."""
        return self.collisions()[0]

    def collisions(self) -> tuple[list[ContactEvent], list[np.ndarray]]:
        """The collision events of the last run in time order, and the contact point of each."""
        ev = self.watch.events
        end = math.inf if self.stopped_at is None else self.stopped_at + 0.5 * self.dt  # a run ended at a crash
        order = sorted((i for i in range(len(ev)) if ev[i].time_s <= end), key=lambda i: (ev[i].time_s, ev[i].vehicle))
        return [ev[i] for i in order], [self.watch.points[i] for i in order]

    @property
    def first_contact_time(self) -> float | None:
        """When a vehicle first touched anything in the last run (None: never)."""
        step = self.watch.first_contact_step
        return None if step is None else float(step * self.dt)

    def in_contact(self, states: np.ndarray) -> np.ndarray:
        """(B, k): whether anything in the world touches, or is within one step's travel of
        touching, at each state (vehicle rows (B, k, size)); the world's contacts are shared by
        its vehicles, as its ``ncon`` is (see the engine's)."""
        B, k = states.shape[:2]
        if self._probe is None:
            self._probe = contact_probe(self.model)
        m, d, _ = self._probe
        L = self.layout
        reach = max(float(np.max(np.linalg.norm(a.positions, axis=1), initial=0.0)) for a in self.airframes) + 0.5
        travel = self.dt * np.max(np.linalg.norm(states[:, :, L.velocity], axis=2)
                                  + reach * np.linalg.norm(states[:, :, L.omega_body], axis=2), axis=0)
        hit = np.array([near_contact(m, d, self.full_row(states[:, j]), float(travel[j])) for j in range(k)],
                       dtype=bool)
        return np.broadcast_to(hit, (B, k)).copy()

    def accelerations(self, state, omega2=None, disturbance=None) -> np.ndarray:
        raise InputError("accelerations() is defined for one vehicle in free air: use a Simulator")

    def run(self, *args, **kwargs):
        traj = super().run(*args, **kwargs)
        traj.meta["world"] = {
            "scene": self.world.scene_name,
            "scene_source": self.world.scene_source,
            "vehicles": [
                {"name": v.name, "airframe": v.airframe.name, "spawn": v.pose.describe()} for v in self.world.vehicles
            ],
        }
        traj.meta["events"] = [e.as_dict() for e in self.events]
        return traj


def yaw_quaternion(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
