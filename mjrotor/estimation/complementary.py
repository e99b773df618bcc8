"""A complementary attitude filter (Mahony's explicit complementary filter on SO(3)), with position
and velocity from motion capture or GPS blended with the accelerometer (the light option).

Attitude: q' = q (x) [0, (w - b_g + k_p e) / 2], b_g' = -k_i e, the error e the sum of
acc x R^T e_z (gravity direction; the accelerometer of a multirotor sees mostly thrust, so its gain
is low), the magnetometer's horizontal field error, and the motion capture's attitude error.
Position and velocity: p' = v + k_1 (z - p), v' = R f + g + k_2 (z - p), z from mocap or GPS;
a GPS velocity pulls v with k_3.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.airframe import Airframe
from ..sensors.suite import Sample
from ..util.errors import InputError
from .ekf import GRAVITY_W, Estimate, _conj, _quat_of, exp_quat, log_quat, mount_matrix, qmat, qmul

K_ACC, K_MAG, K_MOCAP, K_I = 0.2, 0.5, 5.0, 0.02  # 1/s
K_POS, K_VEL, K_GPS_VEL = 4.0, 4.0, 2.0  # 1/s, 1/s^2, 1/s


class ComplementaryFilter:
    name = "complementary"

    def __init__(self, airframe: Airframe, position, quaternion, velocity=(0.0, 0.0, 0.0), time: float = 0.0) -> None:
        s = airframe.sensors
        if s is None or s.imu is None or (s.mocap is None and s.gps is None):
            raise InputError(f"{airframe.source}: the complementary filter needs an IMU and motion capture or a GPS "
                             "in 'sensors:' (docs/sensors.md)")
        self.sensors = s
        self.imu_mount = mount_matrix(s.imu.orientation)
        self.T = 1.0 / s.imu.rate
        self.p = np.array(position, dtype=float)
        self.v = np.array(velocity, dtype=float)
        self.q = np.array(quaternion, dtype=float) / np.linalg.norm(quaternion)
        self.bg = np.zeros(3)
        self.omega = np.zeros(3)
        self.time = float(time)
        self.err = np.zeros(3)  # attitude error from the aiding sensors since the last IMU sample
        self.pos_err = np.zeros(3)
        self.vel_err = np.zeros(3)
        self.mag_field = None if s.magnetometer is None else np.asarray(s.magnetometer.field, dtype=float)

    def _imu(self, accel: np.ndarray, gyro: np.ndarray, stamp: float) -> None:
        T = self.T
        f = self.imu_mount @ accel
        w = self.imu_mount @ gyro
        R = qmat(self.q)
        n = math.sqrt(float(f @ f))
        e = self.err.copy()
        if n > 1e-6:
            e += K_ACC * np.cross(f / n, R[2])  # R^T e_z is the third row of R
        self.bg = self.bg - K_I * e * T
        rate = w - self.bg + e
        q = qmul(self.q, exp_quat(rate * T))
        self.q = q / math.sqrt(float(q @ q))
        a = R @ f + GRAVITY_W
        self.p = self.p + (self.v + K_POS * self.pos_err) * T
        self.v = self.v + (a + K_VEL * self.pos_err + K_GPS_VEL * self.vel_err) * T
        self.err[:] = 0.0
        self.time, self.omega = stamp, w - self.bg

    def process(self, samples: list[Sample]) -> None:
        s = self.sensors
        for x in samples:
            k, vals = x.kind, x.values
            if k == "imu":
                self._imu(vals["accel"], vals["gyro"], x.stamp)
            elif k == "mocap" and s.mocap is not None:
                q_body = qmul(vals["quaternion"], _conj(_quat_of(s.mocap.orientation)))
                self.err = self.err + K_MOCAP * log_quat(qmul(_conj(self.q), q_body))
                self.pos_err = vals["position"] - qmat(self.q) @ np.asarray(s.mocap.position) - self.p
            elif k == "gps" and s.gps is not None:
                self.pos_err = vals["position"] - self.p
                self.vel_err = vals["velocity"] - self.v
            elif k == "magnetometer" and self.mag_field is not None and s.magnetometer is not None:
                R = qmat(self.q)
                m = mount_matrix(s.magnetometer.orientation) @ vals["field"]
                m_world = R @ m
                m_world[2] = 0.0
                ref = self.mag_field.copy()
                ref[2] = 0.0
                nm, nr = np.linalg.norm(m_world), np.linalg.norm(ref)
                if nm > 0 and nr > 0:
                    self.err = self.err + K_MAG * (R.T @ np.cross(m_world / nm, ref / nr))

    def estimate(self) -> Estimate:
        return Estimate(self.time, self.p.copy(), self.v.copy(), self.q.copy(), self.omega.copy())
