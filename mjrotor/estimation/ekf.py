"""An error-state extended Kalman filter over IMU propagation (the formulation of Sola, "Quaternion
kinematics for the error-state Kalman filter", 2017, and of PX4's EKF2 in spirit).

Nominal state: position p and velocity v (world frame), attitude q (body -> world), accelerometer
bias b_a and gyro bias b_g (body frame). Error state (15): dp, dv, dtheta (a rotation in the body
frame, R = R_hat Exp(dtheta)), db_a, db_g.

Propagation, one IMU sample (f, w) in the body frame over T = 1 / rate:

    a = R (f - b_a) + g,   p += v T + a T^2 / 2,   v += a T,   q = q Exp((w - b_g) T)
    dv' = -R [f - b_a]x dtheta - R db_a,   dtheta' = -[w - b_g]x dtheta - db_g,   dp' = dv
    Q: velocity (N_a^2 T), angle (N_g^2 T), biases (K_a^2 T, K_g^2 T) from the IMU's noise figures;
    the scale-factor and misalignment errors, which are not states, as floors: the accelerometer's
    on the velocity, the gyro's on the angle ((k |w|)^2 tau T, k from the gyro's scale and misalignment).

Updates (each measurement against the nominal state at its truth time, ``stamp - latency``, kept in
a short history; the correction applies to the state now): motion-capture position and attitude,
GPS position and velocity, barometric height, magnetometer field direction. After each update the
error is injected into the nominal state and reset to zero.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..model.airframe import Airframe
from ..model.schema.sensors import SensorsSection
from ..sensors.suite import Sample
from ..util.constants import GRAVITY
from ..util.errors import InputError
from ..util.rotations import euler_to_matrix

GRAVITY_W = np.array([0.0, 0.0, -GRAVITY])
HISTORY_S = 0.5  # s of nominal states kept for delayed measurements
# s: the correlation time given to the angle error the gyro's scale and misalignment errors make (k |w|):
# about how long a manoeuvre's rate keeps its sign. On the h6 figure-eight with GPS, baro and mag (seeds 0-2)
# it takes the attitude RMSE from 1.10/1.31/- deg (none) to 0.83/0.91/0.80 deg (0.3 s; 1 s: 0.89/0.97/0.85)
RATE_ERROR_TIME = 0.3
COVARIANCE_PERIOD = 0.01  # s: the covariance is propagated at 100 Hz (PX4 EKF2's default prediction rate)
P, V, TH, BA, BG = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 15)


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product of two quaternions (w, x, y, z), one pair (the batched form is
    mjrotor.util.rotations.quat_multiply; this one is the filters' inner loop)."""
    aw, ax, ay, az = a.tolist()
    bw, bx, by, bz = b.tolist()
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def qmat(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of one unit quaternion (w, x, y, z)."""
    w, x, y, z = q.tolist()
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def exp_quat(theta: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation vector."""
    a = math.sqrt(float(theta @ theta))
    if a < 1e-12:
        return np.array([1.0, 0.5 * theta[0], 0.5 * theta[1], 0.5 * theta[2]])
    s = math.sin(0.5 * a) / a
    return np.array([math.cos(0.5 * a), s * theta[0], s * theta[1], s * theta[2]])


def log_quat(q: np.ndarray) -> np.ndarray:
    """The rotation vector of a unit quaternion (the short way round)."""
    if q[0] < 0:
        q = -q
    v = q[1:]
    n = math.sqrt(float(v @ v))
    if n < 1e-12:
        return 2.0 * v
    return 2.0 * math.atan2(n, q[0]) * v / n


@dataclass
class Estimate:
    """The estimator's state at one time (world frame, body rates from the bias-corrected gyro)."""

    time: float
    position: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    omega_body: np.ndarray


def mount_matrix(orientation_deg) -> np.ndarray:
    """Sensor frame -> body frame of a mounting orientation (roll, pitch, yaw in degrees)."""
    return euler_to_matrix(np.radians(np.asarray(orientation_deg, dtype=float)))


class ErrorStateEkf:
    """The 15-state error-state EKF of one vehicle, started at the given pose (velocity, biases 0)."""

    name = "ekf"

    def __init__(self, airframe: Airframe, position, quaternion, velocity=(0.0, 0.0, 0.0), time: float = 0.0) -> None:
        sensors = airframe.sensors
        if sensors is None or sensors.imu is None:
            raise InputError(f"{airframe.source}: the EKF needs an IMU: add 'sensors: {{imu: {{}}}}' (docs/sensors.md)")
        if not any(getattr(sensors, k) is not None for k in ("mocap", "gps")):
            raise InputError(f"{airframe.source}: the EKF needs motion capture or a GPS in 'sensors:' for its position")
        self.sensors: SensorsSection = sensors
        imu = sensors.imu
        self.imu_mount = mount_matrix(imu.orientation)
        self.T = 1.0 / imu.rate
        acc, gyr = imu.accelerometer, imu.gyroscope
        T = self.T
        self.q_diag = np.concatenate([
            np.zeros(3), np.full(3, (acc.noise_density**2) * T), np.full(3, (gyr.noise_density**2) * T),
            np.full(3, (acc.bias_random_walk**2) * T), np.full(3, (gyr.bias_random_walk**2) * T),
        ])
        # scale-factor and misalignment errors are not states: a floor on the accelerometer's noise covers them
        self.q_diag[V] += (0.5 * (acc.scale_factor + acc.misalignment) * GRAVITY) ** 2 * T * 0.01
        self.gyro_k = math.hypot(gyr.scale_factor, gyr.misalignment)
        self.p = np.array(position, dtype=float)
        self.v = np.array(velocity, dtype=float)
        self.q = np.array(quaternion, dtype=float) / np.linalg.norm(quaternion)
        self.ba = np.zeros(3)
        self.bg = np.zeros(3)
        ba0 = max(acc.bias_turn_on, 1e-3)
        bg0 = max(gyr.bias_turn_on, 1e-4)
        # the initial position is as uncertain as the position sensor (the first fixes pull it)
        if sensors.mocap is not None:
            p0 = np.full(3, max(sensors.mocap.position_noise, 1e-3))
        else:
            assert sensors.gps is not None
            p0 = np.maximum(np.hypot(np.asarray(sensors.gps.position_sigma), sensors.gps.position_noise), 0.01)
        self.P = np.diag(np.concatenate([p0**2, np.full(3, 0.05**2), np.full(3, math.radians(2.0) ** 2),
                                         np.full(3, ba0**2), np.full(3, bg0**2)]))
        self.time = float(time)
        self.omega = np.zeros(3)
        self._I3 = np.eye(3)
        self._F = np.eye(15)
        self._diag = np.diag_indices(15)
        self.cov_every = max(1, round(COVARIANCE_PERIOD * imu.rate))
        self._sum_f, self._sum_w, self._n = np.zeros(3), np.zeros(3), 0
        # the corrections injected so far (position, velocity, attitude), and the nominal states of the
        # last HISTORY_S seconds with the corrections at their time: a delayed measurement is compared
        # with the past state plus the corrections made since
        self.corr = np.zeros(9)
        self.history: deque[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = deque(
            maxlen=max(2, int(HISTORY_S / T) + 2)
        )
        self.history.append((self.time, self.p.copy(), self.v.copy(), self.q.copy(), self.corr.copy()))
        self.mag_field = None if sensors.magnetometer is None else np.asarray(sensors.magnetometer.field, dtype=float)
        self.mag_mount = np.eye(3) if sensors.magnetometer is None else mount_matrix(sensors.magnetometer.orientation)

    # --- propagation ---------------------------------------------------------------------------
    def predict(self, accel: np.ndarray, gyro: np.ndarray, stamp: float) -> None:
        """One IMU sample: the nominal state moves at the IMU's rate; the covariance every
        ``cov_every`` samples with the mean specific force and rate over them (as PX4's EKF2 runs
        its covariance on down-sampled delta angles and velocities)."""
        T = self.T
        f = self.imu_mount @ accel - self.ba
        w = self.imu_mount @ gyro - self.bg
        R = qmat(self.q)
        a = R @ f + GRAVITY_W
        self.p = self.p + self.v * T + 0.5 * T * T * a
        self.v = self.v + a * T
        q = qmul(self.q, exp_quat(w * T))
        self.q = q / math.sqrt(float(q @ q))
        self._sum_f += f
        self._sum_w += w
        self._n += 1
        if self._n >= self.cov_every:
            self._propagate_covariance()
        self.time = stamp
        self.omega = w
        self.history.append((stamp, self.p.copy(), self.v.copy(), self.q.copy(), self.corr.copy()))

    def _propagate_covariance(self) -> None:
        n = self._n
        if n == 0:
            return
        dt = n * self.T
        f, w = self._sum_f / n, self._sum_w / n
        R = qmat(self.q)
        F = self._F
        F[P, V] = self._I3 * dt
        F[TH, BG] = -self._I3 * dt
        F[V, TH] = -(R @ skew(f)) * dt
        F[V, BA] = -R * dt
        F[TH, TH] = self._I3 - skew(w) * dt
        self.P = F @ self.P @ F.T
        self.P[self._diag] += self.q_diag * n
        # the gyro's scale-factor and misalignment errors are not states: an angle error growing with the
        # rate (k |w|, correlated over RATE_ERROR_TIME) covers them, as the accelerometer's floor does
        self.P[TH, TH] += self._I3 * (self.gyro_k**2 * float(w @ w) * RATE_ERROR_TIME * dt)
        self._sum_f, self._sum_w, self._n = np.zeros(3), np.zeros(3), 0

    def _past(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The nominal (p, v, q) at the history's sample nearest ``t``, moved by the corrections
        made since (the attitude's added as a small rotation)."""
        h = self.history
        back = int(round((self.time - t) / self.T))
        i = min(max(len(h) - 1 - back, 0), len(h) - 1)
        when, p, v, q, c = h[i]
        if i == len(h) - 1:
            return self.p, self.v, self.q
        d = self.corr - c
        return p + d[0:3], v + d[3:6], qmul(q, exp_quat(d[6:9]))

    # --- updates -------------------------------------------------------------------------------
    def _update(self, H: np.ndarray, residual: np.ndarray, noise_var: np.ndarray) -> None:
        self._propagate_covariance()  # the covariance up to now first
        PHt = self.P @ H.T
        S = H @ PHt + np.diag(noise_var)
        K = np.linalg.solve(S, PHt.T).T
        dx = K @ residual
        IKH = np.eye(15) - K @ H
        self.P = IKH @ self.P @ IKH.T + K @ np.diag(noise_var) @ K.T  # Joseph form
        self.P = 0.5 * (self.P + self.P.T)
        self.p = self.p + dx[P]
        self.v = self.v + dx[V]
        q = qmul(self.q, exp_quat(dx[TH]))
        self.q = q / math.sqrt(float(q @ q))
        self.ba = self.ba + dx[BA]
        self.bg = self.bg + dx[BG]
        self.corr = self.corr + dx[0:9]
        t, _, _, _, _ = self.history[-1]
        self.history[-1] = (t, self.p.copy(), self.v.copy(), self.q.copy(), self.corr.copy())

    def update_position(self, z: np.ndarray, lever: np.ndarray, sigma: np.ndarray, truth_time: float) -> None:
        p, _, q = self._past(truth_time)
        R = qmat(q)
        H = np.zeros((3, 15))
        H[:, P] = np.eye(3)
        H[:, TH] = -R @ skew(lever)
        self._update(H, z - (p + R @ lever), np.broadcast_to(np.asarray(sigma) ** 2, (3,)).copy())

    def update_pose(
        self, z: np.ndarray, q_meas: np.ndarray, lever: np.ndarray, sigma_p: float, sigma_th: float, truth_time: float
    ) -> None:
        """Motion capture: position of the marker frame and attitude, in one update."""
        p, _, q = self._past(truth_time)
        R = qmat(q)
        H = np.zeros((6, 15))
        H[0:3, P] = np.eye(3)
        H[0:3, TH] = -R @ skew(lever)
        H[3:6, TH] = np.eye(3)
        r = np.concatenate([z - (p + R @ lever), log_quat(qmul(_conj(q), q_meas))])
        self._update(H, r, np.concatenate([np.full(3, sigma_p**2), np.full(3, sigma_th**2)]))

    def update_velocity(self, z: np.ndarray, sigma: float, truth_time: float) -> None:
        _, v, _ = self._past(truth_time)
        H = np.zeros((3, 15))
        H[:, V] = np.eye(3)
        self._update(H, z - v, np.full(3, sigma**2))

    def update_height(self, z: float, lever: np.ndarray, sigma: float, truth_time: float) -> None:
        p, _, q = self._past(truth_time)
        R = qmat(q)
        H = np.zeros((1, 15))
        H[0, 2] = 1.0
        H[0, TH] = -(R @ skew(lever))[2]
        self._update(H, np.array([z - (p[2] + (R @ lever)[2])]), np.array([sigma**2]))

    def update_attitude(self, q_meas: np.ndarray, sigma: float, truth_time: float) -> None:
        _, _, q = self._past(truth_time)
        conj = np.array([q[0], -q[1], -q[2], -q[3]])
        r = log_quat(qmul(conj, q_meas))
        H = np.zeros((3, 15))
        H[:, TH] = np.eye(3)
        self._update(H, r, np.full(3, sigma**2))

    def update_field(self, z: np.ndarray, mount: np.ndarray, sigma: float, truth_time: float) -> None:
        assert self.mag_field is not None
        _, _, q = self._past(truth_time)
        R = qmat(q)
        b_body = R.T @ self.mag_field
        H = np.zeros((3, 15))
        H[:, TH] = mount.T @ skew(b_body)
        self._update(H, z - mount.T @ b_body, np.full(3, sigma**2))

    # --- the sensors' samples ------------------------------------------------------------------
    def process(self, samples: list[Sample]) -> None:
        s = self.sensors
        for x in samples:
            k, vals = x.kind, x.values
            if k == "imu":
                self.predict(vals["accel"], vals["gyro"], x.stamp)
            elif k == "mocap" and s.mocap is not None:
                m = s.mocap
                lever = np.asarray(m.position, dtype=float)
                q_body = qmul(vals["quaternion"], _conj(_quat_of(m.orientation)))
                self.update_pose(vals["position"], q_body, lever, max(m.position_noise, 1e-4),
                                 max(math.radians(m.attitude_noise), 1e-4), x.truth_time)
            elif k == "gps" and s.gps is not None:
                g = s.gps
                sig = np.sqrt(np.asarray(g.position_sigma) ** 2 + g.position_noise**2)
                lever = np.asarray(g.position, dtype=float)
                self.update_position(vals["position"], lever, np.maximum(sig, 0.01), x.truth_time)
                self.update_velocity(vals["velocity"], max(g.velocity_noise, 0.01), x.truth_time)
            elif k == "barometer" and s.barometer is not None:
                b = s.barometer
                sig = math.sqrt(b.noise**2 + b.bias_turn_on**2 + 0.05**2)
                self.update_height(float(vals["altitude"][0]), np.asarray(b.position, dtype=float), sig, x.truth_time)
            elif k == "magnetometer" and s.magnetometer is not None:
                mg = s.magnetometer
                self.update_field(vals["field"], self.mag_mount, max(mg.noise, 1e-7) * 3, x.truth_time)

    def estimate(self) -> Estimate:
        return Estimate(self.time, self.p.copy(), self.v.copy(), self.q.copy(), self.omega.copy())


def _quat_of(orientation_deg) -> np.ndarray:
    from ..util.rotations import euler_to_quat

    return euler_to_quat(np.radians(np.asarray(orientation_deg, dtype=float)))


def _conj(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])
