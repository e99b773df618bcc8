"""The control allocation scheme (CAS) matrix Gamma_B and what it implies.

Gamma_B (eq. 16) maps the squared rotor speeds Omega = [w_1^2 ... w_N^2] to the body-frame
control vector u_B = [Fx Fy Fz T_phi T_theta T_psi] (eq. 11). Column i is
``[b_i a_i ; b_i xi_Ri x a_i + P_i d_i a_i]`` (eqs. 13-14, a_i = e3 for a flat rotor). A flat
frame's matrix has rank <= 4 whatever N: it controls Fz and the three torques only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .airframe import Airframe
from .gamma import (  # noqa: F401  (re-exported: the CAS names live here for the callers)
    PRIORITY,
    RANK_RTOL,
    ROW_LABELS,
    ROW_NAMES,
    Allocation,
    allocate,
    cas_columns,
    independent_rows,
    matrix_rank,
)


def cas_matrix(airframe: Airframe) -> np.ndarray:
    """Gamma_B (6 x N), rows Fx Fy Fz Tphi Ttheta Tpsi in the body frame (eq. 16)."""
    return cas_columns(airframe.positions, airframe.axes, airframe.spins, airframe.b, airframe.d)



@dataclass(frozen=True)
class Authority:
    """Largest |value| of each control reachable with 0 <= w_i <= w_max,i (other axes free)."""

    max_thrust_n: float  # max Fz, all rotors at w_max
    max_roll_torque_nm: float
    max_pitch_torque_nm: float
    max_yaw_torque_nm: float
    max_force_n: np.ndarray  # (6,) for every row of Gamma_B


def control_authority(airframe: Airframe, gamma: np.ndarray | None = None) -> Authority:
    """Control authority from Gamma_B and w_max: each row's extreme over the box of commands."""
    g = cas_matrix(airframe) if gamma is None else gamma
    omega2_max = airframe.omega_max**2
    pos = np.clip(g, 0, None) @ omega2_max
    neg = -np.clip(g, None, 0) @ omega2_max
    extreme = np.maximum(pos, neg)
    return Authority(float(pos[2]), float(extreme[3]), float(extreme[4]), float(extreme[5]), extreme)


@dataclass(frozen=True)
class CasSummary:
    gamma: np.ndarray
    rank: int
    controls: tuple[str, ...]  # independent rows by name
    missing: tuple[str, ...]  # of Fz/Tphi/Ttheta/Tpsi, those the airframe cannot set independently
    authority: Authority

    def describe(self) -> str:
        lines = [
            f"CAS matrix Gamma_B: 6 x {self.gamma.shape[1]}, rank {self.rank}; "
            f"independent controls: {', '.join(self.controls) or 'none'}"
        ]
        if self.missing:
            lines.append("cannot control independently: " + ", ".join(ROW_LABELS[m] for m in self.missing))
        a = self.authority
        lines.append(
            f"authority: max thrust {a.max_thrust_n:.3f} N, |Tphi| {a.max_roll_torque_nm:.4f} N m, "
            f"|Ttheta| {a.max_pitch_torque_nm:.4f} N m, |Tpsi| {a.max_yaw_torque_nm:.4f} N m"
        )
        return "\n".join(lines)


def summarize(airframe: Airframe) -> CasSummary:
    gamma = cas_matrix(airframe)
    rows = independent_rows(gamma)
    controls = tuple(ROW_NAMES[r] for r in rows)
    missing = tuple(n for n in ("Fz", "Tphi", "Ttheta", "Tpsi") if n not in controls)
    return CasSummary(gamma, matrix_rank(gamma), controls, missing, control_authority(airframe, gamma))


def hover_allocation(airframe: Airframe, gamma: np.ndarray | None = None) -> Allocation:
    """The command that balances gravity at rest: Gamma^+ [0, 0, m g, 0, 0, 0]."""
    g = cas_matrix(airframe) if gamma is None else gamma
    u = np.array([0.0, 0.0, airframe.weight, 0.0, 0.0, 0.0])
    return allocate(g, u)
