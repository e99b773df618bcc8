"""Fly a scenario in a world: a scene, one or many vehicles, each with its own controller.

Each vehicle flies the scenario as it would alone, in the scenario's own frame, and that frame is
placed at the vehicle's spawn pose in the scene (moved to its position and turned by its yaw): the
initial state is carried into the world, and the controller sees the vehicle's state carried back
into the scenario's frame (:class:`FramedPolicy`), so its reference is offset (and turned) per
vehicle without being rebuilt. Metrics are those of the scenario, per vehicle, computed in the
scenario's frame. The first vehicle's flight is the result's ``trajectory`` (world frame), so that
everything that reads one flight (the summary, ``--json``, the recording) reads it; the others
are in ``world.trajectories``.

    result = fly_in_world("room", [af], [Spawn(site="spawn")], "hover_hold")
    result.world.events  # collisions: which vehicle body hit which body, when, how fast; crashes

A crash (:mod:`mjrotor.physics.contacts`: a rotor strike, an impact above the crash speed, a
tip-over) is an outcome, not an error: in closed loop the crashed vehicle's controller is disarmed
(its rotors are commanded to stop from the next control tick), and the flight ends when every
vehicle of the world has crashed (``result.world.ended_at``); the run returns normally.

**A spawn point in a scene is a surface** (a site on a landing pad, a point on the floor): a
scenario that starts on the ground (``takeoff_land``, ``mission_land``) stands there on its gear.
A free-flight scenario starts in a hover at its reference, and the paper's ``mission`` starts at
z = 0, which in free air is no problem but in a scene would put the landing gear into the floor.
So in a scene (not in an empty world, which has no floor) a free-flight scenario whose start is
lower than that has its **origin lifted** (:func:`start_lift`) until the vehicle's lowest
collision point, level, is ``START_CLEARANCE_M`` above the spawn point: it starts hovering just
clear of the surface, and its whole reference is lifted with it (one frame), so that it flies the
scenario exactly as it would alone, its metrics (computed in the scenario's frame) unchanged. A
scenario that starts higher (``hover_hold``, ``step_xyz`` ... at 1 m) is not moved. The lift is
relative to the spawn point, not to whatever lies there, so a spawn inside an obstacle (a pillar
taller than the lift) is still refused as "no room at the spawn pose". Without a scene nothing
changes: the paper's free flight stays bit for bit as it was.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..control.reference import Reference
from ..estimation.errors import estimation_errors
from ..model.airframe import Airframe
from ..model.collision import lowest_collision_point
from ..model.paper import check_wind, with_model
from ..physics.checks import steps_for
from ..physics.contacts import ContactEvent
from ..physics.crosscheck import StreamingCrossCheck
from ..physics.engine import MujocoEngine
from ..types.commands import GroupedPolicy, HeldCommands, Policy
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.errors import InputError
from ..world.compose import World, compose
from ..world.geometry import SceneGeometry, scene_geometry
from ..world.scene import Pose, Spawn, as_spawn, default_spawn, grid_offsets
from .assembly import FlightOptions, Flown, Timed, battery_of, command_chain, stack
from .flight import FlightResult, check_estimator, check_onboard_memory, flight_options, plan
from .onboard import world_onboard
from .registry import Scenario, ScenarioSetup, get_scenario

GRID_SPACING_ARMS = 5.0  # a formation's spacing: this many arm lengths (rotor distance + disc), at least 0.5 m
START_CLEARANCE_M = 0.01  # m: a lifted free-flight start has the gear's bottom this far above the spawn point


def start_lift(airframe: Airframe, setup: ScenarioSetup) -> float:
    """How far (m, >= 0) a scenario's origin is raised in a scene so that its start, a hover, is
    clear of the spawn surface: the vehicle's lowest collision point (level: the bottom of its
    landing gear, :func:`~mjrotor.model.collision.lowest_collision_point`) ``START_CLEARANCE_M``
    above the spawn point. 0 for a start that is that high already, and for a scenario that starts
    on the ground (it stands on the surface, feet in contact). See the module docstring."""
    if setup.info.get("needs_ground"):
        return 0.0
    z0 = float(np.min(np.asarray(setup.initial.position, dtype=float)[..., 2]))
    need = START_CLEARANCE_M - lowest_collision_point(airframe)
    return max(0.0, need - z0)


def _lifted(pose: Pose, lift: float) -> Pose:
    if lift == 0.0:
        return pose
    x, y, z = pose.position
    return Pose((x, y, z + lift), pose.yaw)


# --- frames -------------------------------------------------------------------------------------


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions w, x, y, z (..., 4)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], axis=-1)


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def to_world(state: VehicleState, pose: Pose) -> VehicleState:
    """A state in the scenario's frame carried to the world (one vehicle's or a batch's)."""
    R = _rz(pose.yaw)
    return VehicleState(
        state.position @ R.T + np.asarray(pose.position), _quat_mul(_yaw_quat(pose.yaw), state.quaternion),
        state.velocity @ R.T, state.omega_body.copy(), state.rotor_omega2.copy(), state.time,
    )


def to_local(state: VehicleState, pose: Pose) -> VehicleState:
    """A world state carried back into the scenario's frame at ``pose`` (the inverse of :func:`to_world`)."""
    if pose.yaw == 0.0:
        return VehicleState(state.position - np.asarray(pose.position), state.quaternion, state.velocity,
                            state.omega_body, state.rotor_omega2, state.time)
    R = _rz(pose.yaw)
    return VehicleState(
        (state.position - np.asarray(pose.position)) @ R, _quat_mul(_yaw_quat(-pose.yaw), state.quaternion),
        state.velocity @ R, state.omega_body, state.rotor_omega2, state.time,
    )


def trajectory_to_local(traj: Trajectory, pose: Pose) -> Trajectory:
    """A one-vehicle world trajectory seen in the scenario's frame at ``pose`` (for its metrics)."""
    R = _rz(pose.yaw)
    q = _quat_mul(_yaw_quat(-pose.yaw)[None], traj.quaternion)
    euler = traj.euler.copy()
    euler[:, 2] = np.angle(np.exp(1j * (euler[:, 2] - pose.yaw)))
    return replace(
        traj, position=(traj.position - np.asarray(pose.position)) @ R, quaternion=q, euler=euler,
        velocity=traj.velocity @ R, wind=traj.wind @ R, meta=dict(traj.meta),
    )


class FramedPolicy:
    """``policy`` flown at ``pose``: it sees the vehicle's state in the scenario's frame."""

    def __init__(self, policy: Policy, pose: Pose) -> None:
        self.policy, self.pose = policy, pose
        self.period = policy.period

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        return self.policy(t, to_local(state, self.pose))

    def pilot(self, engine, vehicles=None, one=None):
        """The framed policy's part of a compiled closed loop (mjrotor.control.loop): the policy's
        own, seeing its vehicle in the scenario's frame."""
        make = getattr(self.policy, "pilot", None)
        if type(self).__call__ is not FramedPolicy.__call__ or make is None:
            return None
        p = make(engine, vehicles, one)
        if p is not None:
            p.frame = self.pose
        return p


class FramedReference(Reference):
    """A scenario's reference seen from the world: moved and turned to ``pose`` (for plots and the
    recording's target; the controller itself tracks the original in its own frame)."""

    def __init__(self, reference: Reference, pose: Pose) -> None:
        self.reference, self.pose = reference, pose
        self.duration = reference.duration
        self._R = _rz(pose.yaw)

    def samples(self, times: np.ndarray) -> np.ndarray:
        rows = self.reference.samples(times).copy()
        for at in (0, 3, 6):  # position, velocity, acceleration turned; the position moved too
            rows[:, at : at + 3] = rows[:, at : at + 3] @ self._R.T
        rows[:, 0:3] += np.asarray(self.pose.position)
        rows[:, 9] += self.pose.yaw
        return rows

    def phases(self) -> list[tuple[float, str]]:
        return self.reference.phases()


# --- results -------------------------------------------------------------------------------------


@dataclass
class WorldInfo:
    """What a flight in a world adds to a :class:`~mjrotor.scenarios.flight.FlightResult`."""

    world: World
    names: list[str]  # the vehicles' prefixes without the slash: h6, or h6_1, h6_2 ...
    airframes: list[Airframe]
    poses: list[Pose]  # where each scenario's origin is: its spawn, lifted by lifts[i]
    trajectories: list[Trajectory]  # world frame, one per vehicle
    metrics: list[dict]  # the scenario's metrics per vehicle (in its own frame)
    targets: list[Reference | None]  # each vehicle's reference in the world frame (closed loop)
    geometry: SceneGeometry
    lifts: list[float] = field(default_factory=list)  # m: each vehicle's origin above its spawn (start_lift)
    spawned: list[Pose] = field(default_factory=list)  # each vehicle's spawn pose as placed, before a lift
    events: list[ContactEvent] = field(default_factory=list)  # collisions, in time order
    collision_points: list[np.ndarray] = field(default_factory=list)  # the contact point of each (world frame)
    first_contact_s: float | None = None
    ended_at: float | None = None  # s: when the last vehicle's crash ended the flight (None: it flew its duration)

    def _lifts(self) -> list[float]:
        return self.lifts if self.lifts else [0.0] * len(self.poses)

    def _spawned(self) -> list[Pose]:
        return self.spawned if self.spawned else self.poses

    @property
    def crashes(self) -> list[ContactEvent]:
        return [e for e in self.events if e.kind == "crash"]

    def describe(self) -> dict:
        return {
            "scene": self.world.scene_name,
            "scene_source": self.world.scene_source,
            "vehicles": [
                {"name": n, "airframe": a.name, "spawn": p.describe(), "lift_m": lift,
                 "metrics": m, "final_position_m": t.position[-1].tolist()}
                for n, a, p, lift, t, m in zip(self.names, self.airframes, self._spawned(), self._lifts(),
                                               self.trajectories, self.metrics, strict=True)
            ],
            "first_contact_s": self.first_contact_s,
            "crashed": [self.names[e.vehicle] for e in self.crashes],
            "ended_at_s": self.ended_at,
        }


class _EndWhenAllCrashed:
    """Ends the run at the crash of the last vehicle still flying (an engine observer)."""

    def __init__(self, engine: MujocoEngine) -> None:
        self.engine = engine

    def on_chunk(self, chunk) -> None:
        pass

    @property
    def stop(self) -> bool:
        assert self.engine.watch is not None  # a world's engine
        return len(self.engine.watch.crashed) == self.engine.B

    @property
    def stop_time(self) -> float | None:
        assert self.engine.watch is not None
        return max(self.engine.watch.crashed.values()) if self.stop else None


class _DisarmCrashed:
    """A world's policy with each crashed vehicle's commands set to zero (rotors stopped)."""

    def __init__(self, policy: Policy, engine: MujocoEngine) -> None:
        self.policy, self.engine = policy, engine
        self.period = policy.period

    def compiled_loop(self, engine):
        """The policy flown compiled, the crashed vehicles disarmed at each segment of ticks (a chunk
        handed back at every tick with a contact, so that the watch has judged it)."""
        make = getattr(self.policy, "compiled_loop", None)
        loop = None if type(self).__call__ is not _DisarmCrashed.__call__ or make is None else make(engine)
        if loop is not None:
            loop.disarm_crashed = True
        return loop

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        out = np.asarray(self.policy(t, state), dtype=float)
        assert self.engine.watch is not None  # a world's engine
        crashed = list(self.engine.watch.crashed)
        if crashed:
            out = out.copy()
            out[crashed] = 0.0
        return out


def formation(n: int, spawn: Spawn | Pose, airframe: Airframe,
              spacing: float | None = None) -> list[Spawn | Pose | _GridSpawn]:
    """``n`` spawn poses on a grid centred on ``spawn`` (a pose, or a site resolved later)."""
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise InputError(f"--vehicles must be a whole number >= 1, got {n!r}")
    if n == 1:
        return [spawn]
    if spacing is None:
        reach = float(np.max(np.linalg.norm(airframe.positions[:, :2], axis=1), initial=0.1))
        spacing = max(0.5, GRID_SPACING_ARMS * reach)
    offsets = grid_offsets(n, spacing)
    return [_GridSpawn(spawn, float(dx), float(dy)) for dx, dy in offsets]


@dataclass(frozen=True)
class _GridSpawn:
    """A grid place relative to a spawn that may be a site (resolved once the scene is loaded)."""

    base: Spawn | Pose
    dx: float
    dy: float


def fly_in_world(
    scene: str | None,
    airframes: Sequence[Airframe],
    spawns: Sequence[Spawn | Pose | str | _GridSpawn | None],
    scenario: str | Scenario,
    *,
    duration: float | None = None,
    with_crosscheck: bool = True,
    params: dict | None = None,
    setups: Sequence[ScenarioSetup] | None = None,
    integrator: str | None = None,
    timestep: float | None = None,
    record_every: int | None = None,
    model: str | None = None,
    **options: Any,
) -> FlightResult:
    """Fly ``scenario`` with ``airframes[i]`` spawned at ``spawns[i]`` in ``scene`` (a shipped name,
    an MJCF path, or None for an empty world with contacts on; a spawn None: the scene's site
    ``spawn`` if it has one, else the origin); see the module docstring. ``setups``: the scenario
    already built for each vehicle (a sweep point's, perturbed). ``model``: as
    :func:`~mjrotor.scenarios.flight.fly`'s. The options are
    :class:`~mjrotor.scenarios.assembly.FlightOptions`' (the flight assembled as
    :func:`~mjrotor.scenarios.flight.fly` assembles one)."""
    start = time.perf_counter()
    if len(airframes) < 1:
        raise InputError("a world needs at least one vehicle (N >= 1)")
    if model is not None:
        airframes = [with_model(a, model) for a in airframes]
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    if sc.on_ground and scene is None:
        raise InputError(f"scenario {sc.name!r} starts on the ground, and an empty world has none: give a scene "
                         "with a floor (--scene room, --scene field or an MJCF file)")
    p = sc.params(params)
    dur = sc.duration if duration is None else duration
    opts = flight_options(with_crosscheck, options)
    base = [s if isinstance(s, _GridSpawn) else (default_spawn(scene) if s is None else as_spawn(s)) for s in spawns]
    world = compose(scene, list(airframes), [_first_pass(s) for s in base], integrator=integrator,
                    timestep=timestep)
    poses = [v.pose for v in world.vehicles]
    if any(isinstance(s, _GridSpawn) for s in base):  # a grid around a site: place it now that the site is known
        poses = [_place(s, pose) for s, pose in zip(base, poses, strict=True)]
        world = compose(scene, list(airframes), poses, integrator=integrator, timestep=timestep)
    if record_every not in (None, 1):  # a world's metrics are computed from the kept samples
        raise InputError(f"a flight in a world keeps every step: record_every must be 1, got {record_every!r}")
    dt = float(world.model.opt.timestep)
    fp = plan(sc, sum(a.n_rotors for a in airframes), dur, dt, 1,
              analytic=opts.crosscheck and opts.keep_analytic)  # refuses a flight beyond the limits
    setups = list(setups) if setups is not None else [sc.build(a, p, dur) for a in airframes]
    lifts = [start_lift(a, s) if scene is not None else 0.0 for a, s in zip(airframes, setups, strict=True)]
    spawned = poses
    if any(lifts):  # a free-flight start below the gear's height: lift its origin (module docstring)
        poses = [_lifted(pose, lift) for pose, lift in zip(poses, lifts, strict=True)]
        world = compose(scene, list(airframes), poses, integrator=integrator, timestep=timestep)
    engine = MujocoEngine(world)
    engine.start_lifts = lifts
    check_estimator(opts.estimator, sc, setups[0], airframes)
    check_onboard_memory(airframes, fp, dur, opts.estimator, 1.0 / getattr(setups[0].commands, "period", engine.dt))
    flight = WorldFlight(engine, list(airframes), setups, poses, sc, p, dur, opts)
    flown = flight.fly()
    traj = flown.trajectory
    trajs = [traj.vehicle(i) for i in range(engine.B)]
    for t in trajs:
        t.meta.pop("vehicle", None)
    for i, s in enumerate(setups):  # each vehicle's contacts, for the metrics of a landing
        s.info["contact_events"] = [e for e in engine.events if e.vehicle == i]
    metrics = [
        sc.metrics(a, trajectory_to_local(t, pose), s, p) if sc.metrics else {}
        for a, t, pose, s in zip(airframes, trajs, poses, setups, strict=True)
    ]
    for i, t in enumerate(trajs):
        t.streams.update(flown.streams[i])
        if "estimate.time" in t.streams:
            metrics[i].update(estimation_errors(t))
    targets: list[Reference | None] = []
    for s, pose in zip(setups, poses, strict=True):
        ref = s.info.get("reference")
        targets.append(FramedReference(ref, pose) if isinstance(ref, Reference) else None)
    info = WorldInfo(
        world, [v.name for v in world.vehicles], list(airframes), poses, trajs, metrics, targets,
        scene_geometry(world), lifts, spawned, *engine.collisions(), engine.first_contact_time, engine.stopped_at,
    )
    first = setups[0]
    shown = replace(first, info={**first.info, "reference": targets[0]} if targets[0] is not None else first.info)
    analytic = flown.analytic.vehicle(0) if flown.analytic is not None else None
    return FlightResult(
        airframes[0], sc, p, shown, trajs[0], flown.crosscheck, metrics[0], time.perf_counter() - start, flown.sim_s,
        analytic, flown.crosscheck_s, opts.wind if opts.wind is not None else setups[0].wind, flown.packs[0],
        world=info, estimator=opts.estimator,
    )


class WorldFlight:
    """The vehicles of a world's engine, each flying its setup in its scenario's frame at ``poses[i]``
    (:mod:`mjrotor.scenarios.assembly`'s chains, framed; a crash disarms a vehicle, and the flight
    ends when every vehicle has crashed)."""

    def __init__(self, engine: MujocoEngine, airframes: list[Airframe], setups: list[ScenarioSetup],
                 poses: list[Pose], scenario: Scenario, params: dict, duration: float, options: FlightOptions) -> None:
        assert engine.world is not None
        self.engine, self.airframes, self.setups, self.poses = engine, airframes, setups, poses
        self.scenario, self.params, self.duration, self.options = scenario, params, duration, options
        world = engine.world
        self.onboard = world_onboard(engine, airframes, [v.prefix for v in world.vehicles], duration, options.seed)
        try:
            self.commands = self._commands()
            self.initial = stack([to_world(s.initial, pose) for s, pose in zip(setups, poses, strict=True)])
            engine.set_state(self.initial)  # refuses a vehicle that starts inside something, before it is announced
        except BaseException:
            self.onboard.close()
            raise

    def _commands(self):
        """One command source for the world: each vehicle's chain in its own frame, or the open-loop
        commands of each vehicle side by side."""
        e, o = self.engine, self.options
        self.packs: list = [None] * e.B
        held = [s.commands for s in self.setups if isinstance(s.commands, HeldCommands)]
        if len(held) == len(self.setups):
            n = steps_for(self.duration, e.dt)
            return np.stack([c.per_step(n, e.dt) for c in held])
        chains = []
        for i, (s, pose, a) in enumerate(zip(self.setups, self.poses, self.airframes, strict=True)):
            suite = self.onboard.suites[i]

            def framed(policy: Policy, pose: Pose = pose) -> Policy:
                return FramedPolicy(policy, pose)

            chain, estimate = command_chain(replace(s, initial=to_world(s.initial, pose)), a, suite, o, frame=framed)
            if estimate is not None:
                self.onboard.estimates[i] = estimate
            chains.append(chain)
        self.packs = [battery_of(c) for c in chains]
        return _DisarmCrashed(GroupedPolicy(chains, [[i] for i in range(len(chains))], len(chains), e.n_rotors), e)

    def fly(self) -> Flown:
        e, o, sc = self.engine, self.options, self.scenario
        check_wind(self.airframes, o.wind if o.wind is not None else self.setups[0].wind)
        if o.on_start is not None:  # everything checked and built: the flight starts now
            o.on_start()
        check = timed = None
        if o.crosscheck and len({id(a) for a in self.airframes}) == 1:
            check = StreamingCrossCheck(e, self.initial, record_every=o.record_every if o.keep_analytic else None,
                                        max_seconds=o.crosscheck_seconds)
            timed = Timed(check)  # over the airborne intervals (StreamingCrossCheck)
        t0 = time.perf_counter()
        try:
            traj = e.run(self.commands, self.duration, self.initial, self.setups[0].disturbance, record_every=1,
                         meta={"scenario": sc.name, "params": self.params, **(o.meta or {})}, progress=o.progress,
                         wind=o.wind if o.wind is not None else self.setups[0].wind,
                         observers=[*([timed] if timed else []), *self.onboard.observers, _EndWhenAllCrashed(e)])
        finally:
            self.onboard.close()
        wall = time.perf_counter() - t0
        cc_s = timed.seconds if timed is not None else 0.0
        streams = [self.onboard.streams(i) for i in range(e.B)]
        return Flown(traj, check.result() if check is not None else None, check,
                     check.analytic_trajectory() if check is not None and o.keep_analytic else None, streams,
                     self.packs, [], wall - cc_s, cc_s, e.stopped_at, [i in self.onboard.estimates for i in range(e.B)])


def _first_pass(s: Spawn | _GridSpawn) -> Spawn | Pose:
    return s.base if isinstance(s, _GridSpawn) else s


def _place(s: Spawn | _GridSpawn, resolved: Pose) -> Pose:
    return resolved.offset(s.dx, s.dy) if isinstance(s, _GridSpawn) else resolved
