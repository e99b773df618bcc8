"""The airframe's ``sensors`` and ``camera`` sections in its MjSpec: a site per sensor at its
mounting pose, MuJoCo's own sensors on those sites, the onboard camera, the world's magnetic
field (the magnetometer's) and an offscreen buffer large enough for the camera.

mjrotor.sensors reads the MuJoCo sensors by the names in :data:`MJ_SENSORS` (a vehicle attached
into a world has them under its prefix). MuJoCo's ``noise`` attribute is metadata only: the
noise is mjrotor's. An airframe without ``sensors`` and ``camera`` gets nothing from here: its
free-flight model is the one it always was (tests/test_world_spec.py).
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..util.rotations import euler_to_matrix
from .airframe import Airframe

SENSOR_SITE = {k: f"sensor_{k}" for k in ("imu", "magnetometer", "barometer", "gps", "mocap", "rangefinder")}
_S = mujoco.mjtSensor
MJ_SENSORS = {  # kind -> ((MuJoCo sensor type, name), ...)
    "imu": ((_S.mjSENS_ACCELEROMETER, "imu_accel"), (_S.mjSENS_GYRO, "imu_gyro")),
    "magnetometer": ((_S.mjSENS_MAGNETOMETER, "mag_field"),),
    "barometer": ((_S.mjSENS_FRAMEPOS, "baro_pos"),),
    "gps": ((_S.mjSENS_FRAMEPOS, "gps_pos"), (_S.mjSENS_FRAMELINVEL, "gps_vel")),
    "mocap": ((_S.mjSENS_FRAMEPOS, "mocap_pos"), (_S.mjSENS_FRAMEQUAT, "mocap_quat")),
    "rangefinder": ((_S.mjSENS_RANGEFINDER, "range"),),
}
RANGEFINDER_DATA = [1, 0, 0]  # what it outputs: the distance only (MJCF's default, data="dist")
SENSOR_SITE_SIZE = 0.004
SENSOR_SITE_GROUP = 3
CAMERA_NAME = "onboard"
# a camera that looks forward (optical axis body +x, image up body +z) in MuJoCo's camera frame
# (looking along -z, image up +y): its x, y, z axes are body -y, +z, -x
FORWARD_CAMERA = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
OFFSCREEN = (1280, 720)  # the offscreen buffer every model has (the recording's and the envs' renderer)


def mount_quat(orientation_deg, base: np.ndarray | None = None) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a mounting ``orientation`` (roll, pitch, yaw, deg; R = Rz Ry Rx
    from the sensor frame to the body), times ``base`` (the camera's forward frame)."""
    R = euler_to_matrix(np.radians(np.asarray(orientation_deg, dtype=float)))
    if base is not None:
        R = R @ base
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q


def offscreen_size(airframe: Airframe) -> tuple[int, int]:
    """The offscreen buffer (width, height): the default, or the camera's frame where it is larger."""
    cam = airframe.camera
    if cam is None:
        return OFFSCREEN
    return max(OFFSCREEN[0], cam.width), max(OFFSCREEN[1], cam.height)


def add_onboard(spec: mujoco.MjSpec, body, airframe: Airframe) -> tuple[list, list]:
    """Put the airframe's sensors and camera into ``spec`` on ``body`` (the vehicle); the sites
    and cameras added, in order (for the MJCF writer: :class:`mjrotor.model.xmlwriter.Children`)."""
    sensors = airframe.sensors
    sites, cameras = [], []
    kinds = sensors.kinds() if sensors is not None else ()
    for kind in kinds:
        sec = getattr(sensors, kind)
        site = body.add_site(name=SENSOR_SITE[kind], pos=np.asarray(sec.position, dtype=float))
        site.quat = mount_quat(sec.orientation)
        site.size = [SENSOR_SITE_SIZE] * 3
        site.group = SENSOR_SITE_GROUP
        sites.append(site)
    cam = airframe.camera
    if cam is not None:
        camera = body.add_camera(name=CAMERA_NAME, pos=np.asarray(cam.position, dtype=float))
        camera.quat = mount_quat(cam.orientation, FORWARD_CAMERA)
        camera.fovy = float(cam.fovy)
        cameras.append(camera)
    spec.visual.global_.offwidth, spec.visual.global_.offheight = offscreen_size(airframe)
    if sensors is not None and sensors.magnetometer is not None:
        spec.option.magnetic = np.asarray(sensors.magnetometer.field, dtype=float)
    for kind in kinds:
        for sensor_type, name in MJ_SENSORS[kind]:
            sensor = spec.add_sensor(name=name, type=sensor_type, objtype=mujoco.mjtObj.mjOBJ_SITE,
                                     objname=SENSOR_SITE[kind])
            if sensor_type == _S.mjSENS_RANGEFINDER:
                sensor.intprm = RANGEFINDER_DATA
    return sites, cameras
