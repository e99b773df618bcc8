"""A scene's geometry as plain data, for the recording (which never reads MuJoCo).

Every geom of the world that is not a vehicle's and is visible (alpha > 0) becomes a
:class:`SceneGeom` in the world frame at the start: its MuJoCo type (plane, box, sphere, capsule,
ellipsoid, cylinder, mesh), its sizes, centre, orientation and colour, and for a mesh its vertices
(in the geom's frame) and triangles. A scene body that moves (a free obstacle) is drawn where it
starts. A plane of size 0 (infinite in MuJoCo) is drawn ``INFINITE_PLANE_HALF_M`` across.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .compose import World

INFINITE_PLANE_HALF_M = 25.0

KINDS = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}


@dataclass(frozen=True)
class SceneGeom:
    """One geom of a scene, world frame. ``size`` is MuJoCo's: box half extents, sphere (r,),
    capsule and cylinder (r, half length), ellipsoid semi-axes, plane (half x, half y)."""

    name: str  # body/geom, unique in the scene
    kind: str
    size: tuple[float, ...]
    position: np.ndarray  # (3,) m
    quaternion: np.ndarray  # (4,) w x y z, geom -> world
    rgba: tuple[float, float, float, float]
    vertices: np.ndarray | None = None  # (V, 3) mesh vertices in the geom's frame
    faces: np.ndarray | None = None  # (F, 3) mesh triangles


@dataclass(frozen=True)
class SceneGeometry:
    name: str
    geoms: tuple[SceneGeom, ...]

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Corners of a box around every geom but the planes (None without such geoms)."""
        lo, hi = [], []
        for g in self.geoms:
            if g.kind == "plane":
                continue
            r = float(np.linalg.norm(g.size)) if g.kind != "mesh" or g.vertices is None else float(
                np.max(np.linalg.norm(g.vertices, axis=1)))
            lo.append(g.position - r)
            hi.append(g.position + r)
        if not lo:
            return None
        return np.min(lo, axis=0), np.max(hi, axis=0)


def scene_geometry(world: World) -> SceneGeometry:
    """The visible geoms of ``world`` that belong to no vehicle, where they are at the start."""
    m = world.model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    owner = world.vehicle_of_body()
    geoms = []
    for g in range(m.ngeom):
        if owner[m.geom_bodyid[g]] >= 0:
            continue
        kind = KINDS.get(int(m.geom_type[g]))
        if kind is None:
            continue  # height fields, SDFs ... are not drawn
        rgba = np.array(m.geom_rgba[g], dtype=float)
        mat = int(m.geom_matid[g])
        if mat >= 0 and np.allclose(rgba, [0.5, 0.5, 0.5, 1.0]):
            rgba = np.array(m.mat_rgba[mat], dtype=float)
        if rgba[3] <= 0:
            continue
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, d.geom_xmat[g])
        size = [float(x) for x in m.geom_size[g]]
        if kind == "plane":
            size = [s if s > 0 else INFINITE_PLANE_HALF_M for s in size[:2]]
        elif kind in ("capsule", "cylinder"):
            size = size[:2]
        elif kind == "sphere":
            size = size[:1]
        verts = faces = None
        if kind == "mesh":
            mid = int(m.geom_dataid[g])
            v0, nv = int(m.mesh_vertadr[mid]), int(m.mesh_vertnum[mid])
            f0, nf = int(m.mesh_faceadr[mid]), int(m.mesh_facenum[mid])
            verts = np.array(m.mesh_vert[v0 : v0 + nv], dtype=float)
            faces = np.array(m.mesh_face[f0 : f0 + nf], dtype=np.int64)
        body = m.body(int(m.geom_bodyid[g])).name or "world"
        label = m.geom(g).name or f"geom{g}"
        geoms.append(SceneGeom(f"{body}/{label}", kind, tuple(size), d.geom_xpos[g].copy(), quat,
                               tuple(float(c) for c in rgba), verts, faces))  # type: ignore[arg-type]
    return SceneGeometry(world.scene_name, tuple(geoms))
