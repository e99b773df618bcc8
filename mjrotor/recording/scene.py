"""The 3D scene: Z-up world, the vehicle mesh and its pose, the flown path, the target, thrust arrows.

The mesh (from :mod:`mjrotor.model.geometry`, rotors coloured by spin) is logged once, static, in the
body frame under ``world/vehicle``; the pose of ``world/vehicle`` over time moves it. Thrust
arrows are drawn in the body frame from each rotor along its axis, of length
``thrust_scale * b_i w_i^2`` (m per N; :func:`thrust_scale` makes the hover thrust half an arm).

The flown path grows with time: one short segment per path sample, each logged at the time it
ends, shown by the 3D view with a visible time range that ends at the cursor (the blueprint), so
scrubbing back never shows where the vehicle is going to be. The controller's target path is its
plan and is drawn whole, dotted; a marker shows where the target is now. Colours keep a contrast of
at least 3 against the viewer's light (white) and dark backgrounds alike (relative luminance
0.13-0.30): flown path vermillion and solid, target blue and dotted, vehicle marker bluish green.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from ..model.airframe import Airframe
from ..model.geometry import CCW_RGBA, CW_RGBA, vehicle_meshes
from ..types.trajectory import Trajectory
from .blocks import row_blocks
from .convert import quat_wxyz_to_xyzw
from .entities import (
    PATH,
    TARGET,
    TARGET_PATH,
    THRUST,
    TIMELINE,
    VEHICLE,
    VEHICLE_MARKER,
    VEHICLE_MESH,
    WIND_ARROW,
    WORLD,
)

# Okabe-Ito colours, each with a contrast of >= 3 on white and on the dark viewer background
PATH_RGBA = (213 / 255, 94 / 255, 0.0, 1.0)  # vermillion: the flown path
TARGET_RGBA = (0.0, 114 / 255, 178 / 255, 1.0)  # blue: the controller's target (plan and marker)
MARKER_RGBA = (0.0, 158 / 255, 115 / 255, 1.0)  # bluish green: where the vehicle is
WIND_RGBA = (204 / 255, 121 / 255, 167 / 255, 1.0)  # reddish purple: the wind at the vehicle
PATH_WIDTH_UI = 2.25  # radius in screen points: the same width however large the flight; wider than
# the target's dots, so that the flown part of the plan is covered by the path and the rest stays dotted
TARGET_DOT_UI = 1.1
TARGET_MARKER_UI = 4.5
VEHICLE_MARKER_UI = 4.0
MAX_PATH_SEGMENTS = 1500  # segments of the growing path (samples are thinned evenly to this)
TARGET_DOTS = 400  # dots along the target path, evenly spaced along its length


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


def ui_radius(points: float) -> float:
    """A radius in screen points (Rerun's convention: a negative radius), not in metres."""
    return -abs(float(points))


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
        rr.Points3D(
            [[0.0, 0.0, 0.0]], radii=[ui_radius(VEHICLE_MARKER_UI)], colors=[_rgba8(MARKER_RGBA)]
        ),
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


def path_samples(n_samples: int, max_segments: int = MAX_PATH_SEGMENTS) -> np.ndarray:
    """Indices of the path's vertices: evenly thinned to at most ``max_segments`` segments, first
    and last sample always included."""
    if n_samples < 2:
        return np.arange(n_samples)
    stride = max(1, -(-(n_samples - 1) // max_segments))  # ceil
    idx = np.arange(0, n_samples, stride)
    return idx if idx[-1] == n_samples - 1 else np.append(idx, n_samples - 1)


def send_flown_path(rec: rr.RecordingStream, traj: Trajectory) -> np.ndarray:
    """The flown path as one segment per row, [p(k-1), p(k)] logged at t(k); returns the vertex
    indices. Colour and width are static."""
    rec.log(
        PATH,
        rr.LineStrips3D.from_fields(colors=[_rgba8(PATH_RGBA)], radii=[ui_radius(PATH_WIDTH_UI)]),
        static=True,
    )
    idx = path_samples(traj.n_samples)
    if len(idx) < 2:
        return idx
    p = traj.position[idx].astype(np.float32)
    segments = np.stack([p[:-1], p[1:]], axis=1)  # (S, 2, 3)
    times = traj.time[idx[1:]]
    for rows in row_blocks(len(segments)):
        rec.send_columns(
            PATH,
            indexes=[rr.TimeColumn(TIMELINE, duration=times[rows])],
            columns=rr.LineStrips3D.columns(strips=segments[rows]),  # (S, 2, 3): one strip a row
        )
    return idx


def evenly_along(positions: np.ndarray, n: int = TARGET_DOTS) -> np.ndarray:
    """``n`` points spaced evenly along the polyline ``positions`` (distinct points only)."""
    p = np.asarray(positions, dtype=float)
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(step)])
    if s[-1] <= 0.0:
        return p[:1]
    keep = np.concatenate([[True], step > 0])
    s, p = s[keep], p[keep]
    targets = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(targets, s, p[:, j]) for j in range(3)], axis=1)


def log_target(rec: rr.RecordingStream, traj: Trajectory, target_position: np.ndarray, idx: np.ndarray) -> None:
    """The target path as static dots (the whole plan) and a marker where the target is now."""
    dots = evenly_along(target_position).astype(np.float32)
    color = _rgba8(TARGET_RGBA)
    rec.log(
        TARGET_PATH,
        rr.Points3D(dots, colors=[color], radii=[ui_radius(TARGET_DOT_UI)]),
        static=True,
    )
    rec.log(
        TARGET,
        rr.Points3D.from_fields(colors=[color], radii=[ui_radius(TARGET_MARKER_UI)]),
        static=True,
    )
    for rows in row_blocks(len(idx)):
        rec.send_columns(
            TARGET,
            indexes=[rr.TimeColumn(TIMELINE, duration=traj.time[idx[rows]])],
            columns=rr.Points3D.columns(positions=target_position[idx[rows]].astype(np.float32)),
        )


def wind_scale(wind: np.ndarray, airframe: Airframe) -> float:
    """Arrow length per m/s of wind: the strongest wind is drawn four arm lengths long."""
    top = float(np.max(np.linalg.norm(wind, axis=1)))
    return 4.0 * arm_length(airframe) / top if top > 0 else 0.0


def send_wind_arrow(rec: rr.RecordingStream, airframe: Airframe, traj: Trajectory, idx: np.ndarray) -> bool:
    """An arrow at the vehicle along the wind (E-frame) when the trajectory carries a non-zero
    ``wind``; returns whether one was drawn."""
    wind = traj.wind
    if wind is None or not np.any(wind):
        return False
    wind = np.asarray(wind, dtype=float)
    scale = wind_scale(wind, airframe)
    rec.log(
        WIND_ARROW,
        rr.Arrows3D.from_fields(colors=[_rgba8(WIND_RGBA)], radii=[ui_radius(2.0)]),
        static=True,
    )
    for rows in row_blocks(len(idx)):
        k = idx[rows]
        rec.send_columns(
            WIND_ARROW,
            indexes=[rr.TimeColumn(TIMELINE, duration=traj.time[k])],
            columns=rr.Arrows3D.columns(
                origins=traj.position[k].astype(np.float32), vectors=(scale * wind[k]).astype(np.float32)
            ),
        )
    return True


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
    idx = send_flown_path(rec, traj)
    if target_position is not None:
        log_target(rec, traj, np.asarray(target_position, dtype=float), idx)
    send_wind_arrow(rec, airframe, traj, idx)
    return send_thrust_arrows(rec, airframe, traj)
