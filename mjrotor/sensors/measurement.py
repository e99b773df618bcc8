"""One measurement model per sensor kind: MuJoCo's exact reading in, mjrotor's noisy reading out.

Each model is built from its airframe section (mjrotor.model.schema.sensors), its sample rate and
its own random generator, and turns a block of exact readings (n samples, in time order) into
measurements; each sample takes its own row of normals (:class:`~mjrotor.sensors.noise.Normals`),
so a flight's measurements do not depend on how many samples each block holds. With
``enabled=False`` a model returns the exact readings (rangefinder: still
limited to its range). Every field a model returns is a float array with n rows.
"""

from __future__ import annotations

import numpy as np

from ..model.schema import sensors as S
from ..util.rotations import quat_multiply
from .noise import NORMAL_BLOCK, InertialErrors, Normals, gauss_markov, random_walk, saturate_quantise

NO_RETURN = -1.0  # a rangefinder with nothing within range (MuJoCo's own convention)


def small_rotation_quat(dtheta: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of rotation vectors (n, 3)."""
    angle = np.linalg.norm(dtheta, axis=-1, keepdims=True)
    half = 0.5 * angle
    k = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate([np.cos(half), k * dtheta], axis=-1)


class ImuModel:
    fields = ("accel", "gyro")

    def __init__(self, spec: S.ImuSection, rng: np.random.Generator, enabled: bool) -> None:
        self.accel = InertialErrors(spec.accelerometer, spec.rate, rng, enabled)
        self.gyro = InertialErrors(spec.gyroscope, spec.rate, rng, enabled)

    def measure(self, exact: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if exact["accel"].shape[0] == 1:  # one sample (a closed loop's tick): the short path
            return {"accel": self.accel.one(exact["accel"][0])[None], "gyro": self.gyro.one(exact["gyro"][0])[None]}
        # the accelerometer and the gyro draw from one generator, a block each when they run out: in pieces
        # that end where they do, so that each block is drawn when it would be sample by sample
        accel, gyro, n, at = [], [], exact["accel"].shape[0], 0
        while at < n:
            piece = min(n - at, self.accel.normals.left or NORMAL_BLOCK)
            accel.append(self.accel.apply(exact["accel"][at : at + piece]))
            gyro.append(self.gyro.apply(exact["gyro"][at : at + piece]))
            at += piece
        return {"accel": np.concatenate(accel), "gyro": np.concatenate(gyro)}


class MagnetometerModel:
    fields = ("field",)

    def __init__(self, spec: S.MagnetometerSection, rng: np.random.Generator, enabled: bool) -> None:
        self.spec, self.rng, self.enabled = spec, rng, enabled
        self.soft = np.asarray(spec.soft_iron, dtype=float).reshape(3, 3)
        self.hard = np.asarray(spec.hard_iron, dtype=float)
        self.normals = Normals(rng, 3)

    def measure(self, exact: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        b = exact["field"]
        if not self.enabled:
            return {"field": b.copy()}
        y = b @ self.soft.T + self.hard + self.normals.take(b.shape[0]) * self.spec.noise
        return {"field": saturate_quantise(y, 1.3e-3, self.spec.resolution)}


class BarometerModel:
    fields = ("altitude",)

    def __init__(self, spec: S.BarometerSection, rng: np.random.Generator, enabled: bool) -> None:
        self.spec, self.rng, self.enabled = spec, rng, enabled
        self.offset = float(rng.standard_normal() * spec.bias_turn_on) if enabled else 0.0
        self.walk = np.zeros(1)
        self.normals = Normals(rng, 2)  # per sample: the walk's step, the white noise

    def measure(self, exact: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        z = exact["altitude"]
        if not self.enabled:
            return {"altitude": z.copy()}
        w = self.normals.take(z.shape[0])
        walk = random_walk(w[:, :1], self.spec.drift, self.spec.rate, self.walk)
        self.walk = walk[-1].copy()
        return {"altitude": z + self.offset + walk + w[:, 1:] * self.spec.noise}


class GpsModel:
    fields = ("position", "velocity")

    def __init__(self, spec: S.GpsSection, rng: np.random.Generator, enabled: bool) -> None:
        self.spec, self.rng, self.enabled = spec, rng, enabled
        self.sigma = np.asarray(spec.position_sigma, dtype=float)
        self.error = rng.standard_normal(3) * self.sigma if enabled else np.zeros(3)  # stationary start
        self.normals = Normals(rng, 9)  # per sample: the correlated error's drive, the white noise, the velocity's

    def measure(self, exact: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        p, v = exact["position"], exact["velocity"]
        if not self.enabled:
            return {"position": p.copy(), "velocity": v.copy()}
        s = self.spec
        z = self.normals.take(p.shape[0])
        err = gauss_markov(z[:, 0:3], self.sigma, s.correlation_time, s.rate, self.error)
        self.error = err[-1].copy()
        white = z[:, 3:6] * s.position_noise
        return {"position": p + err + white, "velocity": v + z[:, 6:9] * s.velocity_noise}


class MocapModel:
    fields = ("position", "quaternion")

    def __init__(self, spec: S.MocapSection, rng: np.random.Generator, enabled: bool) -> None:
        self.spec, self.rng, self.enabled = spec, rng, enabled
        self.normals = Normals(rng, 6)  # per sample: the attitude's, the position's

    def measure(self, exact: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        p, q = exact["position"], exact["quaternion"]
        if not self.enabled:
            return {"position": p.copy(), "quaternion": q.copy()}
        z = self.normals.take(p.shape[0])
        dtheta = z[:, :3] * np.radians(self.spec.attitude_noise)
        q_noisy = quat_multiply(q, small_rotation_quat(dtheta))
        return {"position": p + z[:, 3:] * self.spec.position_noise, "quaternion": q_noisy}


class RangefinderModel:
    fields = ("distance",)

    def __init__(self, spec: S.RangefinderSection, rng: np.random.Generator, enabled: bool) -> None:
        self.spec, self.rng, self.enabled = spec, rng, enabled
        self.normals = Normals(rng, 1)

    def measure(self, exact: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        d = exact["distance"]
        s = self.spec
        y = d + self.normals.take(d.shape[0]).reshape(d.shape) * s.noise if self.enabled else d.copy()
        valid = (d >= 0) & (y >= s.min_range) & (y <= s.max_range)
        return {"distance": np.where(valid, y, NO_RETURN)}


FIELDS = {
    "imu": ImuModel.fields, "magnetometer": MagnetometerModel.fields, "barometer": BarometerModel.fields,
    "gps": GpsModel.fields, "mocap": MocapModel.fields, "rangefinder": RangefinderModel.fields,
}
MODELS = {
    "imu": ImuModel,
    "magnetometer": MagnetometerModel,
    "barometer": BarometerModel,
    "gps": GpsModel,
    "mocap": MocapModel,
    "rangefinder": RangefinderModel,
}
