"""A flown trajectory as numpy arrays, saved and loaded as ``.npz``.

Sample k is the state at time[k]; the command and disturbance of sample k are those applied
over the step that starts there. Rotor speeds are w (rad/s); body force and torque are
u_B = Gamma_B Omega of the actual (lagged) rotor speeds (eq. 11); ``wind`` is the air's E-frame
velocity at the vehicle's reference height at time[k].

One vehicle's arrays are (T, ...); a batch's carry a leading vehicle axis (B, T, ...), and
:meth:`Trajectory.vehicle` gives one of them as a one-vehicle trajectory. ``time`` is (T,).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..util.atomic import atomic_path
from ..util.constants import MOTOR_OFF
from ..util.jsonable import jsonable
from ..util.rotations import quat_to_euler, quat_to_matrix

ARRAY_FIELDS = (
    "time",
    "position",
    "quaternion",
    "euler",
    "velocity",
    "velocity_body",
    "omega_body",
    "omega_cmd",
    "omega",
    "force_body",
    "torque_body",
    "disturbance",
    "wind",
)
STREAM_PREFIX = "stream:"


@dataclass
class Trajectory:
    time: np.ndarray  # (T,) s
    position: np.ndarray  # (T, 3) xi, m, E-frame
    quaternion: np.ndarray  # (T, 4) w x y z
    euler: np.ndarray  # (T, 3) eta = [phi theta psi], rad
    velocity: np.ndarray  # (T, 3) E-frame, m/s
    velocity_body: np.ndarray  # (T, 3) v^B, m/s
    omega_body: np.ndarray  # (T, 3) omega^B, rad/s
    omega_cmd: np.ndarray  # (T, N) commanded rotor speed, rad/s (-1, MOTOR_OFF: the motor switched off)
    omega: np.ndarray  # (T, N) actual rotor speed, rad/s
    force_body: np.ndarray  # (T, 3) N
    torque_body: np.ndarray  # (T, 3) N m
    disturbance: np.ndarray  # (T, 6) [F (E-frame) N, T (B-frame) N m]
    wind: np.ndarray  # (T, 3) m/s, E-frame
    meta: dict = field(default_factory=dict)
    # sensor samples and the estimate, by name (mjrotor.sensors, mjrotor.estimation): "<kind>.time" (stamps),
    # "<kind>.truth_time", "<kind>.<field>", "estimate.<field>"; each its own length, not T
    streams: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return int(self.time.shape[0])

    @property
    def omega2_cmd(self) -> np.ndarray:
        """The commands Omega = w^2 as flown (``MOTOR_OFF`` where a motor was switched off)."""
        return np.where(self.omega_cmd < 0.0, MOTOR_OFF, self.omega_cmd**2)

    @property
    def n_vehicles(self) -> int | None:
        """B of a batch's trajectory, None for one vehicle's."""
        return int(self.position.shape[0]) if self.position.ndim == 3 else None

    def vehicle(self, i: int) -> Trajectory:
        """Vehicle i's trajectory (a one-vehicle trajectory as a single run returns it)."""
        if self.n_vehicles is None:
            if i != 0:
                raise IndexError(f"a one-vehicle trajectory has only vehicle 0, not {i}")
            return self
        values = {name: getattr(self, name)[i] for name in ARRAY_FIELDS if name != "time"}
        meta = dict(self.meta)
        meta["vehicle"] = i
        return Trajectory(time=self.time, **values, meta=meta)

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0]) if self.n_samples else 0.0

    @classmethod
    def from_arrays(
        cls,
        gamma: np.ndarray,
        time: np.ndarray,
        position: np.ndarray,
        quaternion: np.ndarray,
        velocity: np.ndarray,
        omega_body: np.ndarray,
        omega2: np.ndarray,
        omega2_cmd: np.ndarray,
        disturbance: np.ndarray,
        meta: dict | None = None,
        wind: np.ndarray | None = None,
    ) -> Trajectory:
        """``gamma`` is Gamma_B (6, N), or one per vehicle (B, 6, N) for a batch."""
        R = quat_to_matrix(quaternion)
        u = np.einsum("...kn,...tn->...tk", gamma, np.clip(omega2, 0.0, None))
        position = np.asarray(position, dtype=float)
        return cls(
            time=np.asarray(time, dtype=float),
            position=position,
            quaternion=np.asarray(quaternion, dtype=float),
            euler=quat_to_euler(quaternion),
            velocity=np.asarray(velocity, dtype=float),
            velocity_body=np.einsum("...ji,...j->...i", R, velocity),
            omega_body=np.asarray(omega_body, dtype=float),
            omega_cmd=np.where(omega2_cmd < 0.0, MOTOR_OFF, np.sqrt(np.clip(omega2_cmd, 0.0, None))),
            omega=np.sqrt(np.clip(omega2, 0.0, None)),
            force_body=u[..., :3],
            torque_body=u[..., 3:],
            disturbance=np.asarray(disturbance, dtype=float),
            wind=np.zeros(position.shape) if wind is None else np.asarray(wind, dtype=float),
            meta=dict(meta or {}),
        )

    def save(self, path: str | Path) -> Path:
        """Write ``.npz`` atomically (arrays plus the metadata as JSON)."""
        path = Path(path)
        arrays = {name: getattr(self, name) for name in ARRAY_FIELDS}
        arrays.update({STREAM_PREFIX + k: np.asarray(v) for k, v in self.streams.items()})
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, meta=np.array(json.dumps(jsonable(self.meta), default=str, allow_nan=False)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in ARRAY_FIELDS if name in npz}
            arrays.setdefault("wind", np.zeros(arrays["position"].shape))
            meta = json.loads(str(npz["meta"]))
            streams = {k[len(STREAM_PREFIX):]: npz[k] for k in npz.files if k.startswith(STREAM_PREFIX)}
        return cls(**arrays, meta=meta, streams=streams)

    def equals(self, other: Trajectory) -> bool:
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name))
            for f in fields(self)
            if f.name not in ("meta", "streams")
        )
