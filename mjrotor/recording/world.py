"""A flight in a world, in the recording: the scene's geometry, every vehicle, the collisions.

The scene comes as data (:class:`~mjrotor.world.geometry.SceneGeometry`, read from the model by
the world layer; the recording never reads MuJoCo): each geom is a static entity under
``world/scene/<body>/<geom>`` with its pose (Transform3D) and its primitive (Boxes3D,
Cylinders3D, Capsules3D, Ellipsoids3D for spheres and ellipsoids, Mesh3D for meshes and for
planes as a quad). The first vehicle is the recording's own (``world/vehicle``: the body-frame
view follows it); every other one has its mesh, its pose over time under
``world/vehicles/<name>`` and its growing path under ``world/paths/<name>``. Each collision is an
event in the text log (level WARN) and a point at the contact under ``world/collisions`` from its
time on.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

from ..model.airframe import Airframe
from ..physics.contacts import ContactEvent
from ..types.trajectory import Trajectory
from ..world.geometry import SceneGeom, SceneGeometry
from .blocks import row_blocks
from .convert import quat_wxyz_to_xyzw
from .entities import COLLISIONS, OTHER_PATHS, OTHER_VEHICLES, SCENE, TIMELINE
from .events import Event
from .scene import PATH_WIDTH_UI, _rgba8, mesh_arrays, path_samples, ui_radius

COLLISION_RGBA = (0.9, 0.1, 0.1, 1.0)
COLLISION_MARKER_UI = 6.0
OTHER_PATH_RGBA = (0.35, 0.35, 0.35, 1.0)  # the other vehicles' paths: grey (the first one's is vermillion)


@dataclass
class WorldRecording:
    """What a world adds to a recording (all of it data)."""

    geometry: SceneGeometry
    others: Sequence[tuple[str, Airframe, Trajectory]] = ()  # the vehicles after the first
    collisions: Sequence[ContactEvent] = field(default_factory=list)
    points: Sequence[np.ndarray] = field(default_factory=list)  # the contact point of each collision

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """A box around the scene's geoms (no planes) and the other vehicles' paths."""
        parts = [b for b in [self.geometry.bounds()] if b is not None]
        for _, _, t in self.others:
            parts.append((t.position.min(axis=0), t.position.max(axis=0)))
        if not parts:
            return None
        return np.min([p[0] for p in parts], axis=0), np.max([p[1] for p in parts], axis=0)


def entity_name(text: str) -> str:
    """A name as one or more Rerun path parts (anything but letters, digits, -_. and / becomes _)."""
    return re.sub(r"[^A-Za-z0-9_\-./]", "_", text).strip("/") or "unnamed"


def log_scene_geometry(rec: rr.RecordingStream, geometry: SceneGeometry) -> None:
    """Every geom of the scene, static."""
    for g in geometry.geoms:
        path = f"{SCENE}/{entity_name(g.name)}"
        q = rr.Quaternion(xyzw=quat_wxyz_to_xyzw(g.quaternion))
        rec.log(path, rr.Transform3D(translation=g.position, quaternion=q), static=True)
        rec.log(path, primitive(g), static=True)


def primitive(g: SceneGeom):
    """The Rerun archetype of a geom, in the geom's own frame."""
    color = [_rgba8(g.rgba)]
    solid = rr.components.FillMode.Solid
    if g.kind == "box":
        return rr.Boxes3D(half_sizes=[g.size], colors=color, fill_mode=solid)
    if g.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * g.size[1]], radii=[g.size[0]], colors=color, fill_mode=solid)
    if g.kind == "capsule":  # Rerun's capsule starts at its translation and runs along +z
        return rr.Capsules3D(lengths=[2 * g.size[1]], radii=[g.size[0]], translations=[[0.0, 0.0, -g.size[1]]],
                             colors=color, fill_mode=solid)
    if g.kind in ("sphere", "ellipsoid"):
        half = [g.size[0]] * 3 if g.kind == "sphere" else list(g.size)
        return rr.Ellipsoids3D(half_sizes=[half], colors=color, fill_mode=solid)
    if g.kind == "plane":
        x, y = g.size[0], g.size[1]
        quad = np.array([[-x, -y, 0.0], [x, -y, 0.0], [x, y, 0.0], [-x, y, 0.0]], dtype=np.float32)
        return rr.Mesh3D(vertex_positions=quad, triangle_indices=[[0, 1, 2], [0, 2, 3]],
                         vertex_normals=[[0.0, 0.0, 1.0]] * 4, albedo_factor=color[0])
    if g.kind == "mesh":
        assert g.vertices is not None and g.faces is not None
        return rr.Mesh3D(vertex_positions=g.vertices.astype(np.float32), triangle_indices=g.faces.astype(np.uint32),
                         albedo_factor=color[0])
    raise ValueError(f"no drawing for a geom of kind {g.kind!r}")


def log_other_vehicles(rec: rr.RecordingStream, others: Sequence[tuple[str, Airframe, Trajectory]]) -> None:
    """Every vehicle but the first: its mesh (static), its pose over time, its path up to now."""
    meshes: dict[int, tuple] = {}
    for name, airframe, traj in others:
        base = f"{OTHER_VEHICLES}/{entity_name(name)}"
        if id(airframe) not in meshes:
            meshes[id(airframe)] = mesh_arrays(airframe)
        pos, triangles, normals, colors = meshes[id(airframe)]
        rec.log(f"{base}/mesh", rr.Mesh3D(vertex_positions=pos, triangle_indices=triangles, vertex_normals=normals,
                                          vertex_colors=colors), static=True)
        quat = quat_wxyz_to_xyzw(traj.quaternion)
        for rows in row_blocks(traj.n_samples):
            rec.send_columns(
                base,
                indexes=[rr.TimeColumn(TIMELINE, duration=traj.time[rows])],
                columns=rr.Transform3D.columns(translation=traj.position[rows], quaternion=quat[rows]),
            )
        path = other_path_entities(WorldRecording(SceneGeometry("", ()), [(name, airframe, traj)]))[0]
        rec.log(path, rr.LineStrips3D.from_fields(colors=[_rgba8(OTHER_PATH_RGBA)], radii=[ui_radius(PATH_WIDTH_UI)]),
                static=True)
        idx = path_samples(traj.n_samples)
        if len(idx) < 2:
            continue
        p = traj.position[idx].astype(np.float32)
        segments = np.stack([p[:-1], p[1:]], axis=1)
        times = traj.time[idx[1:]]
        for rows in row_blocks(len(segments)):
            rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=times[rows])],
                             columns=rr.LineStrips3D.columns(strips=segments[rows]))


def send_collisions(rec: rr.RecordingStream, collisions: Sequence[ContactEvent], where: Sequence[np.ndarray]) -> None:
    """A point at each contact from the time it happened on (all of them so far at each time)."""
    order = sorted(range(len(collisions)), key=lambda i: collisions[i].time_s)
    if not order:
        return
    hits = [collisions[i] for i in order]
    points = np.array([where[i] for i in order], dtype=np.float32).reshape(-1, 3)
    rec.log(COLLISIONS, rr.Points3D.from_fields(colors=[_rgba8(COLLISION_RGBA)],
                                                radii=[ui_radius(COLLISION_MARKER_UI)]), static=True)
    for k, e in enumerate(hits):
        rec.set_time(TIMELINE, duration=e.time_s)
        rec.log(COLLISIONS, rr.Points3D.from_fields(positions=points[: k + 1]))
    rec.reset_time()


def other_path_entities(world: WorldRecording) -> list[str]:
    """The entity paths of the other vehicles' flown paths (shown up to the time cursor)."""
    return [f"{OTHER_PATHS}/{entity_name(name)}" for name, _, _ in world.others]


def followed_vehicles(world: WorldRecording) -> list[tuple[str, str, tuple[float, ...]]]:
    """(entity, name, start position) of the other vehicles, for the 3D views that follow each."""
    return [(f"{OTHER_VEHICLES}/{entity_name(name)}", name, tuple(float(x) for x in t.position[0]))
            for name, _, t in world.others]


def collision_log_events(collisions: Sequence[ContactEvent]) -> list[Event]:
    """The collisions (WARN) and crashes (ERROR) as lines of the recording's text log."""
    return [Event(e.time_s, e.describe(), "ERROR" if e.kind == "crash" else "WARN") for e in collisions]


def log_world_recording(rec: rr.RecordingStream, world: WorldRecording) -> None:
    log_scene_geometry(rec, world.geometry)
    log_other_vehicles(rec, world.others)
    send_collisions(rec, world.collisions, world.points)
