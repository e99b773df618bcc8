"""Vehicle state as named arrays, the same for one vehicle or a batch (leading dimensions).

This is what a controller sees: nothing of MuJoCo. Positions and velocities in the E-frame
(Z up), body rates in the B-frame (FLU), quaternion w, x, y, z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..util.rotations import euler_to_quat, quat_to_euler, quat_to_matrix


@dataclass
class VehicleState:
    position: np.ndarray  # (..., 3) xi, m, E-frame
    quaternion: np.ndarray  # (..., 4) w x y z, body -> E-frame
    velocity: np.ndarray  # (..., 3) xi_dot, m/s, E-frame
    omega_body: np.ndarray  # (..., 3) omega^B, rad/s
    rotor_omega2: np.ndarray  # (..., N) actual (lagged) squared rotor speeds Omega
    time: float = 0.0

    @property
    def rotation(self) -> np.ndarray:
        return quat_to_matrix(self.quaternion)

    @property
    def euler(self) -> np.ndarray:
        return quat_to_euler(self.quaternion)

    @property
    def velocity_body(self) -> np.ndarray:
        """v^B = R^T xi_dot."""
        return np.einsum("...ji,...j->...i", self.rotation, self.velocity)

    @property
    def rotor_omega(self) -> np.ndarray:
        return np.sqrt(np.clip(self.rotor_omega2, 0.0, None))

    @classmethod
    def at_rest(
        cls,
        n_rotors: int,
        position=(0.0, 0.0, 1.0),
        euler=(0.0, 0.0, 0.0),
        velocity=(0.0, 0.0, 0.0),
        omega_body=(0.0, 0.0, 0.0),
        rotor_omega2=None,
    ) -> VehicleState:
        r2 = (
            np.zeros(n_rotors)
            if rotor_omega2 is None
            else np.broadcast_to(np.asarray(rotor_omega2, float), (n_rotors,))
        )
        return cls(
            np.array(position, dtype=float),
            euler_to_quat(np.array(euler, dtype=float)),
            np.array(velocity, dtype=float),
            np.array(omega_body, dtype=float),
            np.array(r2, dtype=float),
        )

    @property
    def n_vehicles(self) -> int | None:
        """B of a batched state, None for one vehicle."""
        shape = np.shape(self.position)
        return int(shape[0]) if len(shape) == 2 else None

    def __getitem__(self, index) -> VehicleState:
        """Vehicle ``index`` of a batched state (an int), or the vehicles ``index`` selects."""
        if self.n_vehicles is None:
            raise TypeError("a one-vehicle state has no vehicles to index")
        return VehicleState(
            self.position[index],
            self.quaternion[index],
            self.velocity[index],
            self.omega_body[index],
            self.rotor_omega2[index],
            self.time,
        )

    def batched(self, n_vehicles: int) -> VehicleState:
        """This state (one vehicle, or already B) broadcast to ``n_vehicles``."""
        n = self.rotor_omega2.shape[-1]
        b = lambda x, k: np.array(np.broadcast_to(np.asarray(x, dtype=float), (n_vehicles, k)))  # noqa: E731
        return VehicleState(
            b(self.position, 3), b(self.quaternion, 4), b(self.velocity, 3), b(self.omega_body, 3),
            b(self.rotor_omega2, n), self.time,
        )

    def copy(self) -> VehicleState:
        return VehicleState(
            self.position.copy(),
            self.quaternion.copy(),
            self.velocity.copy(),
            self.omega_body.copy(),
            self.rotor_omega2.copy(),
            self.time,
        )
