"""A world: a scene with one or many vehicles attached, compiled into one MuJoCo model.

Each vehicle is its own ``mujoco.MjSpec`` (:func:`vehicle_spec`; a fresh one per attach: an
attached body is moved, not copied) attached at its spawn pose with a prefix (``h6/`` for one
vehicle, ``h6_1/``, ``h6_2/`` ... for many), so its bodies, geoms, sites, joint and actuators are
``h6_1/vehicle``, ``h6_1/root``, ``h6_1/front_right`` and so on. The world takes the airframe's
timestep, integrator and gravity (mjrotor's physics), no fluid (density and viscosity 0: the
force model has its own drag) and contacts on; everything else of the scene (its contact
parameters, lights, materials) is kept.

mjrotor's force model finds each vehicle through one custom numeric ``mjrotor`` of the world
(:func:`mjrotor.physics.forcemodel.parameter_block`: every vehicle's free joint and first rotor
actuator), filled in after the compile from the prefixed names.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..model.airframe import Airframe
from ..model.mounts import offscreen_size
from ..model.spec import MJ_INTEGRATORS, ROOT_JOINT, VEHICLE_BODY
from ..model.spec import vehicle_spec as model_vehicle_spec
from ..physics import forcemodel as fm
from ..util.constants import GRAVITY
from ..util.errors import InputError
from .scene import Pose, Spawn, load_scene, resolve_spawn

# a contact deeper than this at the start is a vehicle spawned inside something (a vehicle placed
# standing on its gear sinks mjrotor.model.collision.STANDING_DEPTH_M = 1e-5 m into the ground)
PENETRATION_TOLERANCE_M = 1e-4


def vehicle_spec(airframe: Airframe) -> mujoco.MjSpec:
    """The vehicle as a spec to attach into a world: mjrotor's engine model (the motor on w as
    user dynamics; :func:`mjrotor.model.spec.vehicle_spec` with its collision geometry), with no
    parameter block of its own (the world has one for every vehicle)."""
    return model_vehicle_spec(airframe, engine=(0, 0))


@dataclass(frozen=True)
class VehicleSlot:
    """One vehicle in a compiled world: where its state, its bodies and its actuators sit."""

    index: int
    prefix: str  # "h6/" or "h6_3/"
    airframe: Airframe
    pose: Pose  # where its scenario's origin is
    body: int  # the vehicle body's id
    bodies: tuple[int, ...]  # its body and every body below it
    qposadr: int
    dofadr: int
    first_actuator: int
    actadr: tuple[int, ...]  # act index of each rotor

    @property
    def name(self) -> str:
        return self.prefix.rstrip("/")


@dataclass
class World:
    """A compiled world: the model, its vehicles, and where it came from."""

    model: mujoco.MjModel
    vehicles: list[VehicleSlot]
    scene_name: str
    scene_source: str

    @property
    def n_vehicles(self) -> int:
        return len(self.vehicles)

    def body_name(self, body: int) -> str:
        return self.model.body(body).name or f"body{body}"

    def vehicle_of_body(self) -> np.ndarray:
        """(nbody,) the vehicle index of each body, -1 for the scene's."""
        out = np.full(self.model.nbody, -1, dtype=int)
        for v in self.vehicles:
            out[list(v.bodies)] = v.index
        return out


def vehicle_prefixes(airframes: Sequence[Airframe]) -> list[str]:
    """``name/`` for one vehicle, ``name_1/`` .. ``name_N/`` (numbered across the world) for many."""
    if len(airframes) == 1:
        return [f"{_safe(airframes[0].name)}/"]
    return [f"{_safe(a.name)}_{i + 1}/" for i, a in enumerate(airframes)]


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "_-." else "_" for c in name) or "vehicle"


def compose(
    scene: str | Path | None,
    airframes: Sequence[Airframe],
    spawns: Sequence[Spawn | Pose],
    *,
    integrator: str | None = None,
    timestep: float | None = None,
) -> World:
    """Attach ``airframes[i]`` at ``spawns[i]`` into ``scene`` (a shipped name or an MJCF path;
    None: an empty world) and compile. Spawn sites are looked up in the scene (an unknown one is
    an InputError with a suggestion)."""
    if len(airframes) < 1:
        raise InputError("a world needs at least one vehicle (N >= 1)")
    if len(spawns) != len(airframes):
        raise InputError(f"{len(spawns)} spawn poses given for {len(airframes)} vehicles")
    if scene is None:
        spec, source, scene_name = mujoco.MjSpec(), "<empty world>", "empty"
    else:
        spec, path = load_scene(scene)
        source, scene_name = str(path), path.stem
    bare = spec.compile()
    poses = [s if isinstance(s, Pose) else resolve_spawn(s, bare, source) for s in spawns]
    first = airframes[0]
    sim = first.simulation
    opt = spec.option
    opt.timestep = float(timestep if timestep is not None else sim.timestep)
    opt.integrator = MJ_INTEGRATORS[(integrator or sim.integrator).lower()]  # MuJoCo's enum (model.spec)
    opt.gravity = [0.0, 0.0, -GRAVITY]
    opt.density, opt.viscosity = 0.0, 0.0
    opt.disableflags = int(opt.disableflags) & ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    _onboard_options(spec, airframes)
    prefixes = vehicle_prefixes(airframes)
    for airframe, pose, prefix in zip(airframes, poses, prefixes, strict=True):
        child = vehicle_spec(airframe)
        child.option.timestep, child.option.integrator = opt.timestep, opt.integrator
        child.option.gravity = opt.gravity
        child.option.disableflags = opt.disableflags
        x, y, z = pose.position
        frame = spec.worldbody.add_frame(pos=[x, y, z], quat=[math.cos(pose.yaw / 2), 0.0, 0.0, math.sin(pose.yaw / 2)])
        spec.attach(child, frame=frame, prefix=prefix)
    forces = [fm.vehicle_forces(a) for a in airframes]
    if any(n.name == fm.NUMERIC_NAME for n in spec.numerics):
        raise InputError(f"scene {source}: a custom numeric named {fm.NUMERIC_NAME!r} is mjrotor's own; rename it")
    spec.add_numeric(name=fm.NUMERIC_NAME, size=fm.block_size(forces))
    spec.nuserdata = fm.userdata_size(len(airframes))
    try:
        model = spec.compile()
    except ValueError as exc:
        text = " ".join(str(exc).split())[:300]
        raise InputError(f"scene {source}: MuJoCo cannot compile it with the vehicles attached: {text}") from None
    slots = [_slot(model, i, p, a, pose) for i, (a, p, pose) in enumerate(zip(airframes, prefixes, poses, strict=True))]
    world = World(model, slots, scene_name, source)
    fill_parameters(world, forces, ground=None)
    return world


def _onboard_options(spec: mujoco.MjSpec, airframes: Sequence[Airframe]) -> None:
    """The world's magnetic field (the first magnetometer's) and an offscreen buffer that holds
    the scene's and every onboard camera's frame."""
    fields = [a.sensors.magnetometer.field for a in airframes if a.sensors is not None and a.sensors.magnetometer]
    if fields:
        spec.option.magnetic = np.asarray(fields[0], dtype=float)
    vis = spec.visual.global_
    for a in airframes:
        w, h = offscreen_size(a)
        vis.offwidth, vis.offheight = max(int(vis.offwidth), w), max(int(vis.offheight), h)


def _slot(model: mujoco.MjModel, index: int, prefix: str, airframe: Airframe, pose: Pose) -> VehicleSlot:
    body = model.body(prefix + VEHICLE_BODY).id
    bodies = tuple(b for b in range(model.nbody) if _below(model, b, body))
    jid = model.joint(prefix + ROOT_JOINT).id
    first = model.actuator(prefix + airframe.rotors[0].name).id
    for i, rotor in enumerate(airframe.rotors):
        if model.actuator(prefix + rotor.name).id != first + i:
            raise InputError(f"{prefix}: the rotor actuators of a vehicle must be consecutive in the world")
    actadr = tuple(int(model.actuator_actadr[first + i]) for i in range(airframe.n_rotors))
    return VehicleSlot(index, prefix, airframe, pose, body, bodies, int(model.jnt_qposadr[jid]),
                       int(model.jnt_dofadr[jid]), first, actadr)


def _below(model: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(model.body_parentid[b])
    return root == 0


def fill_parameters(world: World, forces: Sequence[fm.VehicleForces], ground: float | None) -> None:
    """Write the force model's parameter block of every vehicle into the world's numeric."""
    placements = [
        fm.Placement(v.qposadr, v.dofadr, v.first_actuator, 1 + fm.WIND_VALUES * v.index) for v in world.vehicles
    ]
    world.model.numeric(fm.NUMERIC_NAME).data[:] = fm.parameter_block(list(forces), placements, ground)


@dataclass(frozen=True)
class Overlap:
    """A contact found at a pose where there should be none."""

    vehicle: int
    bodies: tuple[str, str]
    depth_m: float


def vehicle_side(m: mujoco.MjModel, owner: np.ndarray, geom1: int, geom2: int) -> tuple[int, int, int] | None:
    """(vehicle, its geom, the other geom) of a contact between ``geom1`` and ``geom2``; None when
    no vehicle takes part. Between two vehicles the first is the lower-numbered one."""
    v1, v2 = owner[m.geom_bodyid[geom1]], owner[m.geom_bodyid[geom2]]
    if v1 < 0 and v2 < 0:
        return None
    if v1 < 0 or (v2 >= 0 and v2 < v1):
        return int(v2), geom2, geom1
    return int(v1), geom1, geom2


def overlaps(world: World, data: mujoco.MjData) -> list[Overlap]:
    """Contacts of vehicle geoms deeper than the tolerance in ``data`` (after mj_forward)."""
    m = world.model
    owner = world.vehicle_of_body()
    found = []
    for i in range(data.ncon):
        c = data.contact[i]
        if c.exclude != 0 or c.dist >= -PENETRATION_TOLERANCE_M:
            continue
        side = vehicle_side(m, owner, int(c.geom1), int(c.geom2))
        if side is not None:
            v, mine, other = side
            found.append(Overlap(v, (geom_owner_name(m, mine), geom_owner_name(m, other)), float(-c.dist)))
    return found


def geom_owner_name(m: mujoco.MjModel, geom: int) -> str:
    """The name a contact reports for a geom: its body's, or for a geom of the world body its own
    (a floor or a wall written straight into <worldbody>), else ``world``."""
    body = int(m.geom_bodyid[geom])
    if body == 0:
        return m.geom(geom).name or "world"
    return m.body(body).name or f"body{body}"
