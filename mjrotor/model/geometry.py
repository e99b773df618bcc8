"""Visual geometry of an airframe: hub, arms, motors and rotor discs, from its own numbers.

One list of parts feeds both the MJCF (as primitives that add no mass and no collisions) and
the Rerun recording (as a trimesh mesh), so the two always show the same vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .airframe import Airframe

CW_RGBA = (0.86, 0.30, 0.24, 0.55)  # rotors spinning clockwise seen from above: red
CCW_RGBA = (0.22, 0.47, 0.86, 0.55)  # counter-clockwise: blue
FRAME_RGBA = (0.18, 0.18, 0.2, 1.0)
MOTOR_RGBA = (0.55, 0.55, 0.58, 1.0)
NOSE_RGBA = (0.95, 0.75, 0.1, 1.0)


@dataclass(frozen=True)
class Part:
    name: str
    kind: str  # "box" (size = half extents), "cylinder" (size = radius, half height), "capsule" (size = radius)
    size: tuple[float, ...]
    pos: np.ndarray  # centre, body frame
    axis: np.ndarray  # cylinder/capsule axis (unit), body frame
    rgba: tuple[float, float, float, float]
    half_length: float = 0.0  # capsule: half the distance between its end centres


MIN_PART_SIZE = 1e-4  # m: no part is drawn smaller (MuJoCo refuses a geom of size <= 0)
SAME_AXIS_M = 1e-6  # rotors closer than this in x-y share an axis (a coaxial pair)


def rotor_disc_radius(airframe: Airframe) -> float:
    """Half the smallest horizontal distance between rotors on distinct axes (max 0.9 arm)."""
    xy = airframe.positions[:, :2]
    arm = float(np.max(np.linalg.norm(xy, axis=1))) if len(xy) else 0.1
    nearest = closest_distinct_distance(xy, SAME_AXIS_M)
    radius = 0.5 * nearest * 0.95 if nearest is not None else 0.5 * arm
    radius = float(min(radius, 0.9 * arm if arm > 0 else radius))
    return max(radius, MIN_PART_SIZE)


def closest_distinct_distance(points: np.ndarray, same: float) -> float | None:
    """The smallest distance between two of the 2-D ``points`` that are more than ``same``
    apart (None if there are no such two): points within ``same`` of a kept point are merged
    first (a spatial hash, linear), then the closest pair of the rest by divide and conquer
    (O(N log^2 N)) instead of comparing every pair."""
    kept: list[tuple[float, float]] = []
    grid: dict[tuple[int, int], list[int]] = {}
    for x, y in np.asarray(points, dtype=float).reshape(-1, 2).tolist():  # Python floats: faster, the same values
        key = (math.floor(x / same), math.floor(y / same))
        near = any(
            np.hypot(x - kept[k][0], y - kept[k][1]) <= same
            for dx in (-1, 0, 1)
            for dy in (-1, 0, 1)
            for k in grid.get((key[0] + dx, key[1] + dy), ())
        )
        if not near:
            grid.setdefault(key, []).append(len(kept))
            kept.append((float(x), float(y)))
    if len(kept) < 2:
        return None
    return _closest(sorted(kept))


def _closest(pts: list[tuple[float, float]]) -> float:
    """Closest-pair distance of points sorted by x (at least two)."""
    n = len(pts)
    if n <= 3:
        return min(float(np.hypot(a[0] - b[0], a[1] - b[1])) for i, a in enumerate(pts) for b in pts[i + 1 :])
    mid = n // 2
    xm = pts[mid][0]
    best = min(_closest(pts[:mid]), _closest(pts[mid:]))
    strip = sorted((p for p in pts if abs(p[0] - xm) < best), key=lambda p: p[1])
    for i, a in enumerate(strip):
        for b in strip[i + 1 :]:
            if b[1] - a[1] >= best:
                break
            best = min(best, float(np.hypot(a[0] - b[0], a[1] - b[1])))
    return best


def vehicle_parts(airframe: Airframe) -> list[Part]:
    pos = airframe.positions
    arm = float(np.max(np.linalg.norm(pos[:, :2], axis=1))) if len(pos) else 0.1
    hub = max(0.25 * arm, 0.02)  # >= 0.02 m: every part below has a positive size
    z = np.array([0.0, 0.0, 1.0])
    parts = [
        Part("hub", "box", (hub, 0.8 * hub, 0.012), np.zeros(3), z, FRAME_RGBA),
        Part("nose", "box", (0.2 * hub, 0.2 * hub, 0.006), np.array([hub, 0.0, 0.014]), z, NOSE_RGBA),
    ]
    disc_r = rotor_disc_radius(airframe)
    for i, rotor in enumerate(airframe.rotors):
        p = rotor.position
        radial = np.array([p[0], p[1], 0.0])
        length = float(np.linalg.norm(radial))
        if length > MIN_PART_SIZE:  # a rotor on the centre line has no arm to draw
            parts.append(
                Part(
                    f"arm{i + 1}",
                    "capsule",
                    (0.005,),
                    0.5 * radial,
                    radial / length,
                    FRAME_RGBA,
                    half_length=0.5 * length,
                )
            )
        a = rotor.axis
        parts.append(Part(f"motor{i + 1}", "cylinder", (0.011, 0.008), p - 0.008 * a, a, MOTOR_RGBA))
        rgba = CW_RGBA if rotor.spin > 0 else CCW_RGBA
        parts.append(Part(f"disc{i + 1}", "cylinder", (disc_r, 0.0015), p + 0.002 * a, a, rgba))
    return parts


def _align_z(axis: np.ndarray) -> np.ndarray:
    """4x4 transform rotating +z onto axis."""
    import trimesh

    return trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis)


def vehicle_meshes(airframe: Airframe) -> list:
    """trimesh meshes of the vehicle in the body frame, one per part, coloured per part."""
    import trimesh

    meshes = []
    for part in vehicle_parts(airframe):
        if part.kind == "box":
            m = trimesh.creation.box(extents=2 * np.array(part.size))
        elif part.kind == "cylinder":
            m = trimesh.creation.cylinder(radius=part.size[0], height=2 * part.size[1], sections=32)
        else:
            m = trimesh.creation.capsule(radius=part.size[0], height=2 * part.half_length, count=[8, 8])
        transform = _align_z(part.axis)
        transform[:3, 3] = part.pos
        m.apply_transform(transform)
        m.visual.face_colors = (np.array(part.rgba) * 255).astype(np.uint8)
        meshes.append(m)
    return meshes


def vehicle_mesh(airframe: Airframe):
    """The whole vehicle as one trimesh mesh (body frame), face colours kept."""
    import trimesh

    return trimesh.util.concatenate(vehicle_meshes(airframe))
