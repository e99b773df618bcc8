"""A flown trajectory as numpy arrays, saved and loaded as ``.npz``.

Sample k is the state at time[k]; the command and disturbance of sample k are those applied
over the step that starts there. Rotor speeds are w (rad/s); body force and torque are
u_B = Gamma_B Omega of the actual (lagged) rotor speeds (eq. 11).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..util.atomic import atomic_path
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
)


@dataclass
class Trajectory:
    time: np.ndarray  # (T,) s
    position: np.ndarray  # (T, 3) xi, m, E-frame
    quaternion: np.ndarray  # (T, 4) w x y z
    euler: np.ndarray  # (T, 3) eta = [phi theta psi], rad
    velocity: np.ndarray  # (T, 3) E-frame, m/s
    velocity_body: np.ndarray  # (T, 3) v^B, m/s
    omega_body: np.ndarray  # (T, 3) omega^B, rad/s
    omega_cmd: np.ndarray  # (T, N) commanded rotor speed, rad/s
    omega: np.ndarray  # (T, N) actual rotor speed, rad/s
    force_body: np.ndarray  # (T, 3) N
    torque_body: np.ndarray  # (T, 3) N m
    disturbance: np.ndarray  # (T, 6) [F (E-frame) N, T (B-frame) N m]
    meta: dict = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return int(self.time.shape[0])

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
    ) -> Trajectory:
        R = quat_to_matrix(quaternion)
        u = np.clip(omega2, 0.0, None) @ gamma.T
        return cls(
            time=np.asarray(time, dtype=float),
            position=np.asarray(position, dtype=float),
            quaternion=np.asarray(quaternion, dtype=float),
            euler=quat_to_euler(quaternion),
            velocity=np.asarray(velocity, dtype=float),
            velocity_body=np.einsum("tji,tj->ti", R, velocity),
            omega_body=np.asarray(omega_body, dtype=float),
            omega_cmd=np.sqrt(np.clip(omega2_cmd, 0.0, None)),
            omega=np.sqrt(np.clip(omega2, 0.0, None)),
            force_body=u[:, :3],
            torque_body=u[:, 3:],
            disturbance=np.asarray(disturbance, dtype=float),
            meta=dict(meta or {}),
        )

    def save(self, path: str | Path) -> Path:
        """Write ``.npz`` atomically (arrays plus the metadata as JSON)."""
        path = Path(path)
        arrays = {name: getattr(self, name) for name in ARRAY_FIELDS}
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, meta=np.array(json.dumps(self.meta, default=str)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in ARRAY_FIELDS}
            meta = json.loads(str(npz["meta"]))
        return cls(**arrays, meta=meta)

    def equals(self, other: Trajectory) -> bool:
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self) if f.name != "meta"
        )
