"""The 3D scene: Z-up world, the vehicle mesh and its pose, the flown path, thrust arrows.

The mesh (from :mod:`mjrotor.model.geometry`, rotors coloured by spin) is logged once, static, in the
body frame under ``world/vehicle``; the pose of ``world/vehicle`` over time moves it. Thrust
arrows are drawn in the body frame from each rotor along its axis, of length
``thrust_scale * b_i w_i^2`` (m per N; :func:`thrust_scale` makes the hover thrust half an arm).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from ..model.airframe import Airframe
from ..model.geometry import CCW_RGBA, CW_RGBA, NOSE_RGBA, vehicle_meshes
from ..physics.trajectory import Trajectory
from .blocks import row_blocks
from .convert import quat_wxyz_to_xyzw
from .entities import PATH, TARGET_PATH, THRUST, TIMELINE, VEHICLE, VEHICLE_MARKER, VEHICLE_MESH, WORLD

PATH_RGBA = (0.9, 0.9, 0.9, 1.0)
TARGET_RGBA = (0.3, 0.85, 0.4, 1.0)


def arm_length(airframe: Airframe) -> float:
    """Largest horizontal distance of a rotor from the centre of gravity (m)."""
    r = np.linalg.norm(airframe.positions[:, :2], axis=1)
    return float(r.max()) if r.size and r.max() > 0 else 0.1


def thrust_scale(airframe: Airframe) -> float:
    """Arrow length per newton (m/N): each rotor's share of the weight is drawn half an arm long."""
    hover_share = airframe.weight / max(airframe.n_rotors, 1)
    return 0.5 * arm_length(airframe) / hover_share


def rotor_thrust(airframe: Airframe, traj: Trajectory) -> np.ndarray:
    """(T, N) thrust of each rotor, b_i w_i^2 (N), from the actual rotor speeds (eq. 13)."""
    return airframe.b[None, :] * traj.omega**2


def _rgba8(rgba: tuple[float, ...]) -> list[int]:
    return [int(round(255 * c)) for c in rgba]


def log_world(rec: rr.RecordingStream) -> None:
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)


def mesh_arrays(airframe: Airframe) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The vehicle (body frame) as flat-shaded triangle soup: positions (3F, 3), triangles (F, 3),
    normals (3F, 3) and colours (3F, 4) - each face with its own vertices, normal and part colour.

    Unshared vertices keep every part's colour exact and need no vertex-normal averaging
    (which in trimesh wants scipy).
    """
    positions, normals, colors = [], [], []
    for part in vehicle_meshes(airframe):
        tri = np.asarray(part.triangles, dtype=float).reshape(-1, 3)  # (3F, 3)
        positions.append(tri)
        normals.append(np.repeat(np.asarray(part.face_normals, dtype=float), 3, axis=0))
        colors.append(np.repeat(np.asarray(part.visual.face_colors, dtype=np.uint8), 3, axis=0))
    pos = np.concatenate(positions).astype(np.float32)
    triangles = np.arange(len(pos), dtype=np.uint32).reshape(-1, 3)
    return pos, triangles, np.concatenate(normals).astype(np.float32), np.concatenate(colors)


def log_vehicle_mesh(rec: rr.RecordingStream, airframe: Airframe) -> None:
    pos, triangles, normals, colors = mesh_arrays(airframe)
    rec.log(
        VEHICLE_MESH,
        rr.Mesh3D(vertex_positions=pos, triangle_indices=triangles, vertex_normals=normals, vertex_colors=colors),
        static=True,
    )


def log_vehicle_marker(rec: rr.RecordingStream) -> None:
    """A dot of constant screen size at the COG, so the vehicle stays visible when the flight is large."""
    rec.log(
        VEHICLE_MARKER,
        rr.Points3D([[0.0, 0.0, 0.0]], radii=rr.components.Radius.ui_points(5.0), colors=[_rgba8(NOSE_RGBA)]),
        static=True,
    )


def send_pose(rec: rr.RecordingStream, traj: Trajectory) -> None:
    """The vehicle's pose over time: translation xi, rotation body -> E-frame (x y z w for Rerun)."""
    quat = quat_wxyz_to_xyzw(traj.quaternion)
    for rows in row_blocks(traj.n_samples):
        rec.send_columns(
            VEHICLE,
            indexes=[rr.TimeColumn(TIMELINE, duration=traj.time[rows])],
            columns=rr.Transform3D.columns(translation=traj.position[rows], quaternion=quat[rows]),
        )


def log_path(rec: rr.RecordingStream, entity: str, positions: np.ndarray, rgba: tuple[float, ...]) -> None:
    rec.log(
        entity,
        rr.LineStrips3D([np.asarray(positions, dtype=np.float32)], colors=[_rgba8(rgba)], radii=[0.004]),
        static=True,
    )


def send_thrust_arrows(rec: rr.RecordingStream, airframe: Airframe, traj: Trajectory) -> float:
    """Per-rotor thrust arrows over time; returns the scale used (m/N).

    Origins, colours and radii do not change and are logged once (static); the vectors are
    temporal, one batch of N arrows per sample.
    """
    n = airframe.n_rotors
    scale = thrust_scale(airframe)
    colors = [_rgba8(CW_RGBA[:3] + (1.0,)) if s > 0 else _rgba8(CCW_RGBA[:3] + (1.0,)) for s in airframe.spins]
    rec.log(
        THRUST,
        rr.Arrows3D.from_fields(
            origins=airframe.positions.astype(np.float32),
            colors=colors,
            radii=[0.004] * n,
            labels=[r.name for r in airframe.rotors],
            show_labels=False,
        ),
        static=True,
    )
    vectors = scale * rotor_thrust(airframe, traj)[:, :, None] * airframe.axes[None, :, :]  # (T, N, 3)
    for rows in row_blocks(traj.n_samples):
        block = vectors[rows]
        rec.send_columns(
            THRUST,
            indexes=[rr.TimeColumn(TIMELINE, duration=traj.time[rows])],
            columns=rr.Arrows3D.columns(vectors=block.reshape(-1, 3)).partition([n] * len(block)),
        )
    return scale


def log_scene(
    rec: rr.RecordingStream, airframe: Airframe, traj: Trajectory, target_position: np.ndarray | None = None
) -> float:
    """Everything in the 3D views; returns the thrust arrow scale (m/N)."""
    log_world(rec)
    log_vehicle_mesh(rec, airframe)
    log_vehicle_marker(rec)
    send_pose(rec, traj)
    log_path(rec, PATH, traj.position, PATH_RGBA)
    if target_position is not None:
        log_path(rec, TARGET_PATH, target_position, TARGET_RGBA)
    return send_thrust_arrows(rec, airframe, traj)
