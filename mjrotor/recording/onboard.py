"""What the vehicle measured and believed, in the recording: sensor streams, the estimate beside
the truth, the estimation error, the onboard camera's frames.

Each sensor stream and the estimate are logged at their own times (a sensor sample at its
stamp, the estimate at each control tick) from ``trajectory.streams``; the estimation error is
the estimate against the truth at the same time (:func:`mjrotor.estimation.errors.truth_at`).
Camera frames are ``Image`` (RGB) and ``DepthImage`` (metres) entities at their stamps, shown in
two views of the blueprint.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from ..estimation.errors import truth_at
from ..types.trajectory import Trajectory
from ..util.rotations import quat_to_euler, rotation_angle_between
from .framing import plot_layout
from .series import FLOWN_WIDTH, TARGET_ALPHA, TARGET_WIDTH, XYZ_COLORS, XYZ_KEY, Plot, Series

ONBOARD = "timeseries/onboard"
ESTIMATE = "timeseries/estimate"
CAMERA = "camera"
CAMERA_RGB = "camera/colour"
CAMERA_DEPTH = "camera/depth"

# kind -> ((field, title, component names, unit, scale), ...): what is plotted of each sensor
SENSOR_PLOTS = {
    "imu": (("accel", "accelerometer (sensor frame)", ("ax", "ay", "az"), "m/s²", 1.0),
            ("gyro", "gyro (sensor frame)", ("p", "q", "r"), "rad/s", 1.0)),
    "magnetometer": (("field", "magnetometer (sensor frame)", ("Bx", "By", "Bz"), "µT", 1e6),),
    "barometer": (("altitude", "barometric altitude", ("h",), "m", 1.0),),
    "gps": (("position", "GPS position (E)", ("x", "y", "z"), "m", 1.0),
            ("velocity", "GPS velocity (E)", ("vx", "vy", "vz"), "m/s", 1.0)),
    "mocap": (("position", "motion capture position (E)", ("x", "y", "z"), "m", 1.0),),
    "rangefinder": (("distance", "rangefinder distance", ("d",), "m", 1.0),),
}


def _layout(plot: Plot, time: np.ndarray, values: np.ndarray, min_span: float) -> Plot:
    plot.layout = plot_layout(time, values, sum(len(s.names) for s in plot.series), min_span=min_span,
                              make_room=True)
    return plot


def _colors(n: int) -> list[tuple[int, ...]]:
    return list(XYZ_COLORS[:n]) if n <= 3 else [XYZ_COLORS[i % 3] for i in range(n)]


def sensor_plots(traj: Trajectory) -> list[Plot]:
    """One plot per measured quantity of every sensor in ``traj.streams``."""
    s = traj.streams
    plots = []
    for kind, quantities in SENSOR_PLOTS.items():
        if f"{kind}.time" not in s or len(s[f"{kind}.time"]) == 0:
            continue
        t = s[f"{kind}.time"]
        for field, title, names, unit, scale in quantities:
            values = np.asarray(s[f"{kind}.{field}"], dtype=float).reshape(len(t), -1) * scale
            entity = f"{ONBOARD}/{kind}/{field}"
            series = Series(entity, values, [f"{n} [{unit}]" for n in names], _colors(len(names)),
                            [FLOWN_WIDTH] * len(names), time=t)
            key = XYZ_KEY.format(*names) if len(names) == 3 else ""
            plots.append(_layout(Plot(entity, f"{kind}: {title}", [series], key), t, values, 1e-3))
    return plots


def estimate_plots(traj: Trajectory) -> list[Plot]:
    """The estimate beside the truth (position, attitude) and the estimation error, when flown on one."""
    s = traj.streams
    if "estimate.time" not in s or len(s["estimate.time"]) == 0:
        return []
    t = s["estimate.time"]
    i = truth_at(traj, t)
    plots = []
    halo = [(*c, TARGET_ALPHA) for c in XYZ_COLORS]
    for field, title, names, unit, est, truth in (
        ("position", "estimate vs truth: position (E)", ("x", "y", "z"), "m", s["estimate.position"], traj.position),
        ("euler", "estimate vs truth: attitude", ("φ", "θ", "ψ"), "rad", quat_to_euler(s["estimate.quaternion"]),
         traj.euler),
    ):
        entity = f"{ESTIMATE}/{field}"
        series = [
            Series(f"{entity}/truth", truth, [f"{n} true [{unit}]" for n in names], halo, [TARGET_WIDTH] * 3,
                   time=traj.time),
            Series(f"{entity}/estimate", est, [f"{n} estimated [{unit}]" for n in names], list(XYZ_COLORS),
                   [FLOWN_WIDTH] * 3, time=t),
        ]
        key = XYZ_KEY.format(*names) + "; truth wide and pale"
        plots.append(_layout(Plot(entity, title, series, key), t, est, 0.02))
    dp = s["estimate.position"] - traj.position[i]
    entity = f"{ESTIMATE}/position_error"
    series = [Series(entity, dp, ["x [m]", "y [m]", "z [m]"], list(XYZ_COLORS), [FLOWN_WIDTH] * 3, time=t)]
    plots.append(_layout(Plot(entity, "estimation error: position (E)", series, XYZ_KEY.format("x", "y", "z")),
                         t, dp, 1e-3))
    ang = np.degrees(rotation_angle_between(s["estimate.quaternion"], traj.quaternion[i]))
    entity = f"{ESTIMATE}/attitude_error"
    series = [Series(entity, ang[:, None], ["attitude error [deg]"], [(0, 150, 150)], [FLOWN_WIDTH], time=t)]
    plots.append(_layout(Plot(entity, "estimation error: attitude", series), t, ang, 0.01))
    return plots


def has_camera(traj: Trajectory) -> bool:
    return "camera.time" in traj.streams and len(traj.streams["camera.time"]) > 0


def camera_views(traj: Trajectory) -> tuple[tuple[str, str], ...]:
    """(entity, view name) of the camera's frames: colour, and depth when it was rendered."""
    views = [(CAMERA_RGB, "onboard camera")]
    if "camera.depth" in traj.streams:
        views.append((CAMERA_DEPTH, "onboard depth [m]"))
    return tuple(views)


def send_camera(rec: rr.RecordingStream, traj: Trajectory, timeline: str) -> None:
    """Every camera frame as an Image (and a DepthImage, metres) at its stamp."""
    s = traj.streams
    depth = s.get("camera.depth")
    for n, t in enumerate(s["camera.time"]):
        rec.set_time(timeline, duration=float(t))
        rec.log(CAMERA_RGB, rr.Image(s["camera.rgb"][n]))
        if depth is not None:
            rec.log(CAMERA_DEPTH, rr.DepthImage(depth[n], meter=1.0))
    rec.reset_time()
