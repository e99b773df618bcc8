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

A crash (:mod:`mjrotor.world.contacts`: a rotor strike, an impact above the crash speed, a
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

import numpy as np

from ..control.battery import BatteryInLoop
from ..control.reference import Reference
from ..estimation.errors import estimation_errors
from ..model.airframe import Airframe
from ..model.collision import lowest_collision_point
from ..physics.contacts import ContactEvent
from ..physics.crosscheck import CrossCheck, StreamingCrossCheck
from ..physics.engine import MujocoEngine
from ..physics.wind import Wind
from ..types.commands import GroupedPolicy, HeldCommands, Policy
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.errors import InputError
from ..world.compose import World, compose
from ..world.geometry import SceneGeometry, scene_geometry
from ..world.scene import Pose, Spawn, as_spawn, default_spawn, grid_offsets
from .flight import FlightResult, Timed, check_estimator, check_onboard_memory, plan
from .onboard import WorldOnboard, world_onboard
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
    spawns: Sequence[Spawn | Pose | str | _GridSpawn],
    scenario: str | Scenario,
    *,
    duration: float | None = None,
    params: dict | None = None,
    integrator: str | None = None,
    timestep: float | None = None,
    with_crosscheck: bool = True,
    wind: Wind | None = None,
    record_every: int | None = None,
    crosscheck_seconds: float | None = None,
    keep_analytic: bool = False,
    battery: bool = True,
    progress=None,
    on_start=None,
    estimator: str = "truth",
    seed: int = 0,
) -> FlightResult:
    """Fly ``scenario`` with ``airframes[i]`` spawned at ``spawns[i]`` in ``scene`` (a shipped name,
    an MJCF path, or None for an empty world with contacts on); see the module docstring."""
    start = time.perf_counter()
    if len(airframes) < 1:
        raise InputError("a world needs at least one vehicle (N >= 1)")
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    if sc.on_ground and scene is None:
        raise InputError(f"scenario {sc.name!r} starts on the ground, and an empty world has none: give a scene "
                         "with a floor (--scene room, --scene field or an MJCF file)")
    p = sc.params(params)
    dur = sc.duration if duration is None else duration
    base = [s if isinstance(s, _GridSpawn) else as_spawn(s) for s in spawns]
    world = compose(scene, list(airframes), [_first_pass(s) for s in base], integrator=integrator,
                    timestep=timestep)
    poses = [v.pose for v in world.vehicles]
    if any(isinstance(s, _GridSpawn) for s in base):  # a grid around a site: place it now that the site is known
        poses = [_place(s, pose) for s, pose in zip(base, poses, strict=True)]
        world = compose(scene, list(airframes), poses, integrator=integrator, timestep=timestep)
    engine = MujocoEngine(world)
    if record_every not in (None, 1):  # a world's metrics are computed from the kept samples
        raise InputError(f"a flight in a world keeps every step: record_every must be 1, got {record_every!r}")
    fp = plan(sc, sum(a.n_rotors for a in airframes), dur, engine.dt, 1,
              analytic=with_crosscheck and keep_analytic)  # refuses a flight beyond the limits
    every = fp.record_every
    setups = [sc.build(a, p, dur) for a in airframes]
    lifts = [start_lift(a, s) if scene is not None else 0.0 for a, s in zip(airframes, setups, strict=True)]
    spawned = poses
    if any(lifts):  # a free-flight start below the gear's height: lift its origin (module docstring)
        poses = [_lifted(pose, lift) for pose, lift in zip(poses, lifts, strict=True)]
        world = compose(scene, list(airframes), poses, integrator=integrator, timestep=timestep)
        engine = MujocoEngine(world)
        engine.start_lifts = lifts
    check_estimator(estimator, sc, setups[0], airframes)
    check_onboard_memory(airframes, fp, dur, estimator, 1.0 / getattr(setups[0].commands, "period", engine.dt))
    onboard = world_onboard(engine, airframes, [v.prefix for v in world.vehicles], dur, seed)
    try:
        commands = _commands(setups, poses, airframes, engine, dur, battery, onboard, estimator)
    except BaseException:
        onboard.close()
        raise
    initial = _stack([to_world(s.initial, pose) for s, pose in zip(setups, poses, strict=True)])
    try:
        engine.set_state(initial)  # refuses a vehicle that starts inside something, before the flight is announced
    except BaseException:
        onboard.close()
        raise
    if on_start is not None:  # everything checked and built: the flight starts now
        on_start()
    air = wind if wind is not None else setups[0].wind
    if isinstance(commands, GroupedPolicy):
        commands = _DisarmCrashed(commands, engine)
    check, observers = None, []
    if with_crosscheck and len({id(a) for a in airframes}) == 1:
        check = StreamingCrossCheck(engine, initial, record_every=every if keep_analytic else None,
                                    max_seconds=crosscheck_seconds)
        observers.append(Timed(check))  # over the airborne intervals (StreamingCrossCheck)
    t0 = time.perf_counter()
    try:
        traj = engine.run(commands, dur, initial, setups[0].disturbance, record_every=every,
                          meta={"scenario": sc.name, "params": p}, progress=progress, wind=air,
                          observers=[*observers, *onboard.observers, _EndWhenAllCrashed(engine)])
    finally:
        onboard.close()
    sim_time = time.perf_counter() - t0
    cc_time = observers[0].seconds if observers else 0.0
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
        t.streams.update(onboard.streams(i))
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
    cc = check.result() if check is not None else None
    analytic = None
    if check is not None and keep_analytic:
        analytic = check.analytic_trajectory().vehicle(0)
    return FlightResult(
        airframes[0], sc, p, shown, trajs[0], cc, metrics[0], time.perf_counter() - start, sim_time - cc_time,
        analytic, cc_time, air, _first_pack(commands), world=info, estimator=estimator,
    )


@dataclass
class SetupFlight:
    """One prepared scenario flown in a scene (:func:`fly_setup_in_world`)."""

    trajectory: Trajectory  # world frame
    local: Trajectory  # the same flight in the scenario's frame (for its metrics and the cross-check)
    pose: Pose
    events: list[ContactEvent]  # collisions and crashes, in time order
    first_contact_s: float | None  # when the vehicle first touched anything (None: never)
    ended_at: float | None  # when its crash ended the flight (None: it flew its duration)
    scene: str  # the scene's name
    geometry: SceneGeometry  # the scene's geoms, for a recording
    points: list[np.ndarray] = field(default_factory=list)  # the contact point of each event
    crosscheck: CrossCheck | None = None  # over the airborne intervals (``crosscheck=True``)
    analytic: Trajectory | None = None  # the analytic model at every sample (world frame), with it
    crosscheck_s: float = 0.0  # its wall time
    lift_m: float = 0.0  # how far the scenario's origin was lifted above the spawn (start_lift)


def fly_setup_in_world(
    airframe: Airframe,
    setup: ScenarioSetup,
    scene: str | None,
    spawn: Spawn | Pose | str | None,
    duration: float,
    *,
    wind: Wind | None = None,
    meta: dict | None = None,
    battery: bool = False,
    crosscheck: bool = False,
    estimator: str = "truth",
    seed: int = 0,
) -> SetupFlight:
    """A scenario already built (``setup``, e.g. a sweep point's, perturbed) flown by one vehicle
    in ``scene`` at ``spawn`` (None: the scene's site ``spawn`` if it has one, else the origin), as
    :func:`fly_in_world` flies it (a free-flight start lifted clear of the spawn surface:
    :func:`start_lift`): a crash disarms it and ends the flight. ``battery``: the pack in
    the loop (the sweep's single-run path flies without, as its free flights do); ``crosscheck``:
    the analytic model flies beside it over the airborne intervals, as in :func:`fly_in_world`;
    ``estimator`` and ``seed`` as for :func:`fly_in_world`. The setup's ``contact_events`` are the
    vehicle's events (a landing's metrics read them)."""
    where = default_spawn(scene) if spawn is None else as_spawn(spawn)
    world = compose(scene, [airframe], [where])
    lift = start_lift(airframe, setup) if scene is not None else 0.0
    if lift:  # a free-flight start below the gear's height: its origin lifted, as fly_in_world does
        world = compose(scene, [airframe], [_lifted(world.vehicles[0].pose, lift)])
    engine = MujocoEngine(world)
    engine.start_lifts = [lift]
    pose = world.vehicles[0].pose
    initial = _stack([to_world(setup.initial, pose)])
    onboard = world_onboard(engine, [airframe], [world.vehicles[0].prefix], duration, seed)
    commands = _commands([setup], [pose], [airframe], engine, duration, battery, onboard, estimator)
    if isinstance(commands, GroupedPolicy):
        commands = _DisarmCrashed(commands, engine)
    check = StreamingCrossCheck(engine, initial, record_every=1) if crosscheck else None
    timed = [Timed(check)] if check is not None else []
    try:
        traj = engine.run(commands, duration, initial, setup.disturbance, meta=meta,
                          wind=wind if wind is not None else setup.wind,
                          observers=[*timed, _EndWhenAllCrashed(engine), *onboard.observers])
    finally:
        onboard.close()
    flown = traj.vehicle(0)
    flown.meta.pop("vehicle", None)
    flown.streams.update(onboard.streams(0))  # world frame: estimation errors are taken against this one
    events, points = engine.collisions()
    setup.info["contact_events"] = list(events)
    return SetupFlight(flown, trajectory_to_local(flown, pose), pose, events, engine.first_contact_time,
                       engine.stopped_at, world.scene_name, scene_geometry(world), points,
                       check.result() if check is not None else None,
                       check.analytic_trajectory().vehicle(0) if check is not None else None,
                       timed[0].seconds if timed else 0.0, lift)


def _first_pack(commands):
    """The first vehicle's battery state when its battery was in the loop."""
    if isinstance(commands, _DisarmCrashed):
        commands = commands.policy
    if isinstance(commands, GroupedPolicy):
        first: object = commands.policies[0]
        first = getattr(first, "controller", first)  # flown on an estimate: EstimatedPolicy(FramedPolicy(...))
        pack = getattr(first, "policy", None)
        if isinstance(pack, BatteryInLoop):
            return pack.state
    return None


def _first_pass(s: Spawn | _GridSpawn) -> Spawn | Pose:
    return s.base if isinstance(s, _GridSpawn) else s


def _place(s: Spawn | _GridSpawn, resolved: Pose) -> Pose:
    return resolved.offset(s.dx, s.dy) if isinstance(s, _GridSpawn) else resolved


def _stack(states: list[VehicleState]) -> VehicleState:
    return VehicleState(
        np.stack([s.position for s in states]), np.stack([s.quaternion for s in states]),
        np.stack([s.velocity for s in states]), np.stack([s.omega_body for s in states]),
        np.stack([s.rotor_omega2 for s in states]), float(states[0].time),
    )


def _commands(setups, poses, airframes, engine: MujocoEngine, duration: float, battery: bool,
              onboard: WorldOnboard | None = None, estimator: str = "truth"):
    """One command source for the world: each vehicle's policy in its own frame (on its
    estimator's estimate, where it has one), or the open-loop commands of each vehicle side by side."""
    kinds = {isinstance(s.commands, HeldCommands) for s in setups}
    if kinds == {True}:
        from ..physics.checks import steps_for

        n = steps_for(duration, engine.dt)
        return np.stack([s.commands.per_step(n, engine.dt) for s in setups])
    policies: list[Policy] = []
    for s, pose, a in zip(setups, poses, airframes, strict=True):
        policy = s.commands
        if battery and a.battery is not None and a.power:
            policy = BatteryInLoop(policy, a)
        framed: Policy = FramedPolicy(policy, pose)
        if onboard is not None:
            framed = onboard.estimated(len(policies), framed, a, to_world(s.initial, pose), estimator)
        policies.append(framed)
    return GroupedPolicy(policies, [[i] for i in range(len(policies))], len(policies), engine.n_rotors)
