"""Gamma_B from rotor arrays, and the linear algebra of the controls it sets (no airframe needed).

Gamma_B (eq. 16) maps the squared rotor speeds Omega = [w_1^2 ... w_N^2] to the body-frame
control vector u_B = [Fx Fy Fz T_phi T_theta T_psi] (eq. 11). :mod:`mjrotor.model.cas` builds it
from an :class:`~mjrotor.model.airframe.Airframe`; the functions here work on plain arrays, so
that the airframe's own checks (:mod:`mjrotor.model.feasibility`) can use them while it loads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ROW_NAMES = ("Fx", "Fy", "Fz", "Tphi", "Ttheta", "Tpsi")
ROW_LABELS = {
    "Fx": "forward force Fx",
    "Fy": "lateral force Fy",
    "Fz": "collective thrust Fz",
    "Tphi": "roll torque Tphi",
    "Ttheta": "pitch torque Ttheta",
    "Tpsi": "yaw torque Tpsi",
}
# order in which rows are taken as independent controls: thrust, roll, pitch, yaw, then Fx, Fy
PRIORITY = (2, 3, 4, 5, 0, 1)
RANK_RTOL = 1e-9


def cas_columns(positions: np.ndarray, axes: np.ndarray, spins: np.ndarray, b: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Gamma_B from rotor arrays (eq. 16). Leading batch dimensions broadcast: (..., N, 3) -> (..., 6, N)."""
    b = np.asarray(b, dtype=float)[..., None]
    d = np.asarray(d, dtype=float)[..., None]
    spins = np.asarray(spins, dtype=float)[..., None]
    force = b * axes  # eq. (13)
    torque = b * np.cross(positions, axes) + spins * d * axes  # eq. (14)
    return np.swapaxes(np.concatenate([force, torque], axis=-1), -1, -2)


def matrix_rank(gamma: np.ndarray) -> int:
    s = np.linalg.svd(gamma, compute_uv=False)
    if s.size == 0 or s[0] == 0:
        return 0
    return int(np.sum(s > RANK_RTOL * s[0]))


def _scaled(gamma: np.ndarray) -> np.ndarray:
    """Rows scaled to unit norm so force and torque rows weigh alike in rank decisions."""
    norms = np.linalg.norm(gamma, axis=1, keepdims=True)
    return np.divide(gamma, norms, out=np.zeros_like(gamma), where=norms > 0)


def independent_rows(gamma: np.ndarray) -> tuple[int, ...]:
    """Rows taken greedily in PRIORITY order while each adds to the rank: the controls the
    airframe sets independently. For a flat frame of full rank: (Fz, Tphi, Ttheta, Tpsi)."""
    scaled = _scaled(gamma)
    chosen: list[int] = []
    for row in PRIORITY:
        if np.linalg.norm(scaled[row]) <= RANK_RTOL:
            continue
        trial = chosen + [row]
        if matrix_rank(scaled[trial]) == len(trial):
            chosen.append(row)
    return tuple(sorted(chosen))


@dataclass(frozen=True)
class Allocation:
    omega2: np.ndarray  # (N,) squared rotor speeds, rad^2/s^2
    achieved: np.ndarray  # (6,) Gamma_B omega2
    rows: tuple[int, ...]  # the rows that were allocated

    @property
    def omega(self) -> np.ndarray:
        return np.sqrt(np.clip(self.omega2, 0, None))


def allocate(gamma: np.ndarray, u: np.ndarray, rows: tuple[int, ...] | None = None) -> Allocation:
    """Omega = Gamma^+ u (eq. 20), restricted to the rows the airframe can control.

    Unbounded (no saturation): the closed-loop allocator handles limits. Components of u in
    rows outside ``rows`` (Fx, Fy on a flat frame) cannot be produced and are ignored; the
    ``achieved`` vector shows what the command really gives.
    """
    rows = independent_rows(gamma) if rows is None else rows
    sub = gamma[list(rows)]
    target = np.asarray(u, dtype=float)[list(rows)]
    pinv = np.linalg.pinv(sub)
    omega2 = pinv @ target
    # one step of iterative refinement, residual in extended precision: symmetric frames then
    # get exactly equal speeds and a residual at the rounding level of u itself
    residual = target.astype(np.longdouble) - sub.astype(np.longdouble) @ omega2.astype(np.longdouble)
    omega2 = omega2 + pinv @ residual.astype(float)
    return Allocation(omega2, gamma @ omega2, tuple(rows))
